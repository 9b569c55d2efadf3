//! An environment light: an equirectangular (latitude-longitude) image of the sky around the scene,
//! looked up by direction and importance sampled by its luminance.

use crate::image_io::Image;
use crate::math::{Color, Vec3};
use crate::sampler::Cdf;
use std::f32::consts::PI;

/// The sky as an image: `u` is the angle around `up` (0 to 1 from the -z direction turning toward
/// +x), `v` the angle from `up` (0 at the zenith to 1 at the nadir).
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    image: Image,
    /// Multiplies the image's radiance.
    pub scale: f32,
    /// Rotation about the y axis, radians.
    pub rotation: f32,
    /// Cumulative distribution over the rows (the marginal of `v`), and within each row over its
    /// pixels (the conditional of `u`), of luminance times `sin(theta)`.
    rows: Cdf,
    cols: Vec<Cdf>,
    /// The piecewise-constant density of each pixel in `(u, v)`.
    pdf: Vec<f32>,
}

impl Environment {
    /// The same radiance `c` from every direction (a sky of one colour, sampled as a light).
    pub fn constant(c: Color) -> Environment {
        let image = Image {
            width: 1,
            height: 1,
            pixels: vec![c.to_array()],
        };
        Environment::new(image, 1.0, 0.0)
    }

    /// The sky from an equirectangular image, scaled by `scale` and turned about +y. Values that
    /// no light has (negative, NaN, infinite) are taken as black, and an image without pixels
    /// as one black pixel.
    pub fn new(mut image: Image, scale: f32, rotation_degrees: f32) -> Environment {
        if image.width == 0
            || image.height == 0
            || image.pixels.len() != image.width as usize * image.height as usize
        {
            image = Image {
                width: 1,
                height: 1,
                pixels: vec![[0.0; 3]],
            };
        }
        for p in &mut image.pixels {
            *p = p.map(|v| if v > 0.0 && v.is_finite() { v } else { 0.0 });
        }
        let (w, h) = (image.width as usize, image.height as usize);
        let mut weights = vec![0.0f32; w * h];
        for y in 0..h {
            let sin_t = ((y as f32 + 0.5) / h as f32 * PI).sin();
            for x in 0..w {
                let p = image.pixels[y * w + x];
                let l = crate::math::luminance(Color::from(p)).max(0.0);
                weights[y * w + x] = (l + 1e-6) * sin_t;
            }
        }
        let total: f32 = weights.iter().sum();
        let row_sums: Vec<f32> = weights.chunks(w).map(|r| r.iter().sum()).collect();
        let rows = Cdf::new(&row_sums);
        let cols = weights.chunks(w).map(Cdf::new).collect();
        // density in (u, v) space: weight / total * (w h)
        let pdf = weights.iter().map(|v| v / total * (w * h) as f32).collect();
        Environment {
            image,
            scale,
            rotation: rotation_degrees.to_radians(),
            rows,
            cols,
            pdf,
        }
    }

    /// The image, as it is looked up (values no light has already taken as black).
    pub fn image(&self) -> &Image {
        &self.image
    }

    fn to_uv(&self, d: Vec3) -> (f32, f32) {
        let phi = d.x.atan2(-d.z) - self.rotation;
        let u = (phi / (2.0 * PI)).rem_euclid(1.0);
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        (u, v)
    }

    fn direction_at(&self, u: f32, v: f32) -> Vec3 {
        let phi = u * 2.0 * PI + self.rotation;
        let theta = v * PI;
        Vec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            -theta.sin() * phi.cos(),
        )
    }

    fn pixel(&self, u: f32, v: f32) -> (usize, usize) {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        (
            ((u * w as f32) as usize).min(w - 1),
            ((v * h as f32) as usize).min(h - 1),
        )
    }

    /// Radiance arriving from direction `d` (unit): the pixel it falls in. (Piecewise constant,
    /// like the sampling density, so that a bright sun is as sharp in both and MIS weights them
    /// consistently; bilinear filtering spread the sun beyond its pixels and made fireflies.)
    pub fn eval(&self, d: Vec3) -> Color {
        let (u, v) = self.to_uv(d);
        let (x, y) = self.pixel(u, v);
        Color::from(self.image.get(x as u32, y as u32)) * self.scale
    }

    /// The density (solid angle) of `sample` drawing direction `d`: the `(u, v)` density over the
    /// Jacobian `2 pi^2 sin(theta)` of the map from `(u, v)` to the sphere.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let (u, v) = self.to_uv(d);
        let sin_t = (v * PI).sin();
        if sin_t <= 0.0 {
            return 0.0;
        }
        let (x, y) = self.pixel(u, v);
        self.pdf[y * self.image.width as usize + x] / (2.0 * PI * PI * sin_t)
    }

    /// A direction drawn in proportion to luminance times `sin(theta)`, with its pdf (solid angle).
    pub fn sample(&self, (u1, u2): (f32, f32)) -> (Vec3, f32) {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let (y, fy) = self.rows.sample(u1);
        let (x, fx) = self.cols[y].sample(u2);
        let (u, v) = ((x as f32 + fx) / w as f32, (y as f32 + fy) / h as f32);
        let d = self.direction_at(u, v);
        (d, self.pdf(d))
    }

    /// The sky as next-event estimation sees it from any point: a direction drawn as `sample`
    /// draws it, its radiance, and its pdf times `p_choose` (the probability with which the
    /// caller chose the sky among the lights); `None` where the density is 0.
    pub fn sample_li(&self, u: (f32, f32), p_choose: f32) -> Option<super::LightSample> {
        let (wi, pdf) = self.sample(u);
        self.li_from(wi, pdf * p_choose)
    }

    /// The sky's light from the direction `wi` drawn with density `pdf` (solid angle, any
    /// choice included): the second half of [`Environment::sample_li`].
    pub fn li_from(&self, wi: Vec3, pdf: f32) -> Option<super::LightSample> {
        if !(pdf > 0.0) {
            return None;
        }
        Some(super::LightSample {
            wi,
            dist: f32::INFINITY,
            dist2: f32::INFINITY,
            li: self.eval(wi),
            pdf,
            delta: false,
            point: Vec3::ZERO,
            cos_light: 1.0,
            normal: Vec3::ZERO,
        })
    }

    /// Mean radiance over the sphere (for choosing it against other lights).
    pub fn power(&self) -> f32 {
        let m = self.image.mean();
        crate::math::luminance(Color::new(m[0] as f32, m[1] as f32, m[2] as f32)) * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sky() -> Environment {
        // a dim sky with one bright pixel
        let (w, h) = (32u32, 16u32);
        let mut pixels = vec![[0.1f32; 3]; (w * h) as usize];
        pixels[(5 * w + 20) as usize] = [50.0, 40.0, 30.0];
        Environment::new(
            Image {
                width: w,
                height: h,
                pixels,
            },
            1.0,
            30.0,
        )
    }

    #[test]
    fn directions_and_uv_round_trip() {
        let e = sky();
        for &(u, v) in &[(0.1f32, 0.3f32), (0.7, 0.9), (0.5, 0.5)] {
            let d = e.direction_at(u, v);
            let (u2, v2) = e.to_uv(d);
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5);
        }
    }

    #[test]
    fn sampling_matches_its_pdf_and_integrates_to_one() {
        let e = sky();
        // the pdf integrates to 1 over the sphere
        let (nt, np) = (320, 640); // whole quadrature cells per pixel
        let mut total = 0.0f64;
        for i in 0..nt {
            let theta = (i as f32 + 0.5) / nt as f32 * PI;
            for j in 0..np {
                let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                let d = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                total +=
                    (e.pdf(d) * theta.sin() * (PI / nt as f32) * (2.0 * PI / np as f32)) as f64;
            }
        }
        assert!((total - 1.0).abs() < 0.01, "{total}");
        // samples report the pdf that pdf() gives; the bright pixel draws most of them
        let mut bright = 0;
        for k in 0..2000u32 {
            let u = (
                crate::sampler::uniform(1, k, 0, 0, 0),
                crate::sampler::uniform(1, k, 0, 0, 1),
            );
            let (d, p) = e.sample(u);
            assert!((p - e.pdf(d)).abs() <= 1e-3 * p.max(1e-3));
            if e.eval(d).x > 10.0 {
                bright += 1;
            }
        }
        assert!(bright > 1000, "{bright}");
    }
}
