//! An environment light: an equirectangular (latitude-longitude) image of the sky around the scene,
//! looked up by direction and importance sampled by its luminance.
//!
//! Two lookups, each with the sampling density that matches it. *Nearest*: the texel a direction
//! falls in, a piecewise-constant density over the texels (pbrt-v4's image light). *Bilinear*: the
//! image as a grid of values at the texels' centres, interpolated between the four around a
//! direction (Mitsuba's `envmap`), and a density that is the same bilinear interpolation of
//! luminance times `sin(theta)`: each grid cell chosen by its integral, then a point inside it by
//! inverting the bilinear patch's marginal and conditional, which are linear (see
//! [`sample_linear`]).

use crate::image_io::Image;
use crate::math::{Color, Mat3A, Vec3};
use crate::sampler::Cdf;
use std::f32::consts::PI;

/// How the sky's image is read between its texels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EnvFilter {
    /// The texel a direction falls in (sharp texels; a density constant over each).
    #[default]
    Nearest,
    /// Bilinear between texel centres; above the first row's centres and below the last's the
    /// row's own value.
    Bilinear,
    /// Bilinear, the first row at the zenith and the last at the nadir (`v = j / (h - 1)`), as
    /// Mitsuba's `envmap` places them; columns at their centres as in `Bilinear`.
    BilinearPoles,
}

impl EnvFilter {
    /// The scene file's name of it.
    pub fn name(self) -> &'static str {
        match self {
            EnvFilter::Nearest => "nearest",
            EnvFilter::Bilinear => "bilinear",
            EnvFilter::BilinearPoles => "bilinear_poles",
        }
    }

    /// The filter a scene file names, if any.
    pub fn from_name(s: &str) -> Option<EnvFilter> {
        [
            EnvFilter::Nearest,
            EnvFilter::Bilinear,
            EnvFilter::BilinearPoles,
        ]
        .into_iter()
        .find(|f| f.name() == s)
    }
}

/// How an environment is placed and read: [`Environment::build`]'s options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvOptions {
    /// Multiplies the image's radiance.
    pub scale: f32,
    /// Degrees about +y, turned before `to_world`.
    pub rotation_degrees: f32,
    /// A rotation from the sky's own frame to the world's (after `rotation_degrees`).
    pub to_world: Option<Mat3A>,
    /// How the image is read between texels.
    pub filter: EnvFilter,
}

impl Default for EnvOptions {
    fn default() -> Self {
        EnvOptions {
            scale: 1.0,
            rotation_degrees: 0.0,
            to_world: None,
            filter: EnvFilter::Nearest,
        }
    }
}

/// The sky as an image: `u` is the angle around `up` (0 to 1 from the -z direction turning toward
/// +x), `v` the angle from `up` (0 at the zenith to 1 at the nadir).
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    image: Image,
    /// Multiplies the image's radiance.
    pub scale: f32,
    /// Rotation about the y axis, radians.
    pub rotation: f32,
    /// The sky's frame in the world's (a rotation), and its inverse (the transpose).
    to_world: Option<(Mat3A, Mat3A)>,
    filter: EnvFilter,
    density: Density,
}

/// The sampling density that matches the lookup.
#[derive(Clone, Debug, PartialEq)]
enum Density {
    /// Cumulative distributions over the rows (the marginal of `v`), and within each row over
    /// its pixels (the conditional of `u`), of luminance times `sin(theta)`, and each pixel's
    /// piecewise-constant density in `(u, v)`.
    Nearest {
        rows: Cdf,
        cols: Vec<Cdf>,
        pdf: Vec<f32>,
    },
    /// A grid of weights (luminance times `sin(theta)` at each grid point), `w + 1` columns a
    /// row (the first again at the end, the map being periodic), and the distributions of its
    /// cells' integrals: over the bands between rows, and over the cells of each band.
    Bilinear {
        grid: Grid,
        weights: Vec<f32>,
        bands: Cdf,
        cells: Vec<Cdf>,
        /// The integral of the interpolated weights over `(u, v)`.
        total: f32,
    },
}

/// Draws `t` in `[0, 1]` with density proportional to `(1 - t) a + t b` (`a, b >= 0`, not both
/// 0) from a uniform `u`. The CDF is `(a t + (b - a) t^2 / 2) / ((a + b) / 2)`; solving its
/// quadratic for `t` and rationalising gives `t = u (a + b) / (a + sqrt((1 - u) a^2 + u b^2))`,
/// which has no cancellation when `a` and `b` are nearly equal (pbrt-v4's `SampleLinear`).
pub fn sample_linear(u: f32, a: f32, b: f32) -> f32 {
    if u == 0.0 && a == 0.0 {
        return 0.0;
    }
    let t = u * (a + b) / (a + ((1.0 - u) * a * a + u * b * b).sqrt());
    t.clamp(0.0, 1.0)
}

/// `Ok` where `m` is a rotation (within 1e-3 of orthonormal, no mirror), the frame a sky can
/// have; otherwise why not, for a message.
pub fn check_rotation(m: Mat3A) -> Result<(), String> {
    let off = (m.transpose() * m - Mat3A::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0f32, |a, x| a.max(x.abs()));
    if off > 1e-3 || !(m.determinant() > 0.0) {
        return Err(format!(
            "must be a rotation (a sky is turned, not scaled, sheared or mirrored): its columns are {off} from orthonormal, its determinant {}",
            m.determinant()
        ));
    }
    Ok(())
}

/// The floor of weight a texel's luminance gets, so that every direction with light can be drawn.
const LUMINANCE_FLOOR: f32 = 1e-6;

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

    /// The sky from an equirectangular image, scaled by `scale` and turned about +y, read
    /// texel by texel ([`EnvFilter::Nearest`]).
    pub fn new(image: Image, scale: f32, rotation_degrees: f32) -> Environment {
        Environment::build(
            image,
            &EnvOptions {
                scale,
                rotation_degrees,
                ..EnvOptions::default()
            },
        )
    }

    /// The sky from an equirectangular image, placed and read as `options` say. Values that no
    /// light has (negative, NaN, infinite) are taken as black, and an image without pixels as
    /// one black pixel. `options.to_world` is taken as the rotation it should be (the caller
    /// checks); its transpose is its inverse.
    pub fn build(mut image: Image, options: &EnvOptions) -> Environment {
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
        let lum = |x: usize, y: usize| {
            crate::math::luminance(Color::from(image.pixels[y * w + x])).max(0.0) + LUMINANCE_FLOOR
        };
        // a pole grid needs a row strictly between the poles
        let filter = match options.filter {
            EnvFilter::BilinearPoles if h < 3 => EnvFilter::Bilinear,
            f => f,
        };
        let density = match filter {
            EnvFilter::Nearest => {
                let mut weights = vec![0.0f32; w * h];
                for y in 0..h {
                    let sin_t = ((y as f32 + 0.5) / h as f32 * PI).sin();
                    for x in 0..w {
                        weights[y * w + x] = lum(x, y) * sin_t;
                    }
                }
                let total: f32 = weights.iter().sum();
                let row_sums: Vec<f32> = weights.chunks(w).map(|r| r.iter().sum()).collect();
                let rows = Cdf::new(&row_sums);
                let cols = weights.chunks(w).map(Cdf::new).collect();
                // density in (u, v) space: weight / total * (w h)
                let pdf = weights.iter().map(|v| v / total * (w * h) as f32).collect();
                Density::Nearest { rows, cols, pdf }
            }
            EnvFilter::Bilinear | EnvFilter::BilinearPoles => {
                let grid = Grid::new(w, h, filter);
                let nx = w + 1;
                let mut weights = vec![0.0f32; grid.rows * nx];
                for j in 0..grid.rows {
                    let sin_t = (grid.row_v(j) * PI).sin().max(0.0);
                    let y = grid.image_row(j);
                    for k in 0..nx {
                        weights[j * nx + k] = lum(k % w, y) * sin_t;
                    }
                }
                // a cell's integral: the mean of its corners times its area (1 / w by the
                // band's height); a band's, the sum of its cells'
                let mut cells = Vec::with_capacity(grid.rows - 1);
                let mut band_sums = Vec::with_capacity(grid.rows - 1);
                for j in 0..grid.rows - 1 {
                    let (r0, r1) = (&weights[j * nx..][..nx], &weights[(j + 1) * nx..][..nx]);
                    let c: Vec<f32> = (0..w)
                        .map(|k| 0.25 * (r0[k] + r0[k + 1] + r1[k] + r1[k + 1]))
                        .collect();
                    let dv = grid.row_v(j + 1) - grid.row_v(j);
                    band_sums.push(c.iter().map(|&x| x as f64).sum::<f64>() as f32 * dv / w as f32);
                    cells.push(Cdf::new(&c));
                }
                let total = band_sums.iter().map(|&x| x as f64).sum::<f64>() as f32;
                Density::Bilinear {
                    grid,
                    weights,
                    bands: Cdf::new(&band_sums),
                    cells,
                    total,
                }
            }
        };
        Environment {
            image,
            scale: options.scale,
            rotation: options.rotation_degrees.to_radians(),
            to_world: options.to_world.map(|m| (m, m.transpose())),
            filter,
            density,
        }
    }

    /// The image, as it is looked up (values no light has already taken as black).
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// How the image is read between texels.
    pub fn filter(&self) -> EnvFilter {
        self.filter
    }

    /// The rotation from the sky's frame to the world's, if it has one besides `rotation`.
    pub fn to_world(&self) -> Option<Mat3A> {
        self.to_world.map(|(m, _)| m)
    }

    fn to_uv(&self, d: Vec3) -> (f32, f32) {
        let d = match &self.to_world {
            Some((_, to_local)) => *to_local * d,
            None => d,
        };
        let phi = d.x.atan2(-d.z) - self.rotation;
        let u = (phi / (2.0 * PI)).rem_euclid(1.0);
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        (u, v)
    }

    fn direction_at(&self, u: f32, v: f32) -> Vec3 {
        let phi = u * 2.0 * PI + self.rotation;
        let theta = v * PI;
        let d = Vec3::new(
            theta.sin() * phi.sin(),
            theta.cos(),
            -theta.sin() * phi.cos(),
        );
        match &self.to_world {
            Some((m, _)) => *m * d,
            None => d,
        }
    }

    fn pixel(&self, u: f32, v: f32) -> (usize, usize) {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        (
            ((u * w as f32) as usize).min(w - 1),
            ((v * h as f32) as usize).min(h - 1),
        )
    }

    /// Radiance arriving from direction `d` (unit). Nearest: the pixel it falls in, piecewise
    /// constant like its density, so that a bright sun is as sharp in both and MIS weights them
    /// consistently. Bilinear: the four grid values around it, weighted by the bilinear
    /// interpolation's `(1 - s)(1 - t)`, `s (1 - t)`, `(1 - s) t` and `s t`.
    pub fn eval(&self, d: Vec3) -> Color {
        let (u, v) = self.to_uv(d);
        let Density::Bilinear { grid: g, .. } = &self.density else {
            let (x, y) = self.pixel(u, v);
            return Color::from(self.image.get(x as u32, y as u32)) * self.scale;
        };
        let at = g.at(u, v);
        let w = self.image.width as usize;
        let texel = |k: usize, j: usize| Color::from(self.image.pixels[g.image_row(j) * w + k % w]);
        at.mix(
            texel(at.k, at.j),
            texel(at.k + 1, at.j),
            texel(at.k, at.j + 1),
            texel(at.k + 1, at.j + 1),
        ) * self.scale
    }

    /// The density (solid angle) of `sample` drawing direction `d`: the `(u, v)` density over the
    /// Jacobian `2 pi^2 sin(theta)` of the map from `(u, v)` to the sphere.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let (u, v) = self.to_uv(d);
        let sin_t = (v * PI).sin();
        if sin_t <= 0.0 {
            return 0.0;
        }
        self.pdf_uv(u, v) / (2.0 * PI * PI * sin_t)
    }

    fn pdf_uv(&self, u: f32, v: f32) -> f32 {
        match &self.density {
            Density::Nearest { pdf, .. } => {
                let (x, y) = self.pixel(u, v);
                pdf[y * self.image.width as usize + x]
            }
            Density::Bilinear {
                grid,
                weights,
                total,
                ..
            } => {
                let at = grid.at(u, v);
                let nx = self.image.width as usize + 1;
                let wt = |k: usize, j: usize| weights[j * nx + k];
                at.mix(
                    wt(at.k, at.j),
                    wt(at.k + 1, at.j),
                    wt(at.k, at.j + 1),
                    wt(at.k + 1, at.j + 1),
                ) / total
            }
        }
    }

    /// A direction drawn in proportion to luminance times `sin(theta)` (as the lookup
    /// interpolates it), with its pdf (solid angle).
    pub fn sample(&self, (u1, u2): (f32, f32)) -> (Vec3, f32) {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let (u, v) = match &self.density {
            Density::Nearest { rows, cols, .. } => {
                let (y, fy) = rows.sample(u1);
                let (x, fx) = cols[y].sample(u2);
                ((x as f32 + fx) / w as f32, (y as f32 + fy) / h as f32)
            }
            Density::Bilinear {
                grid: g,
                weights,
                bands,
                cells,
                ..
            } => {
                let nx = w + 1;
                let (j, fy) = bands.sample(u1);
                let (k, fx) = cells[j].sample(u2);
                let wt = |k: usize, j: usize| weights[j * nx + k];
                let (w00, w10, w01, w11) = (wt(k, j), wt(k + 1, j), wt(k, j + 1), wt(k + 1, j + 1));
                // the patch's marginal in t is linear, from w00 + w10 to w01 + w11; given t,
                // its conditional in s is linear from w00..w01 to w10..w11 at t
                let t = sample_linear(fy, w00 + w10, w01 + w11);
                let s = sample_linear(fx, w00 + (w01 - w00) * t, w10 + (w11 - w10) * t);
                let v = g.row_v(j) + t * (g.row_v(j + 1) - g.row_v(j));
                // grid column k sits at the centre of texel k
                let u = ((k as f32 + s + 0.5) / w as f32).rem_euclid(1.0);
                (u, v.clamp(0.0, 1.0))
            }
        };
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

/// Where the bilinear lookup's grid points lie: columns at the texels' centres around the
/// sphere (`u = (k + 1/2) / w`, the first again after the last), rows either at the texels'
/// centres with the first and last rows repeated at the poles (`rows = h + 2`), or at
/// `v = j / (h - 1)` from pole to pole (`rows = h`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Grid {
    w: usize,
    h: usize,
    poles: bool,
    rows: usize,
}

/// A point of the grid: the cell whose lower corner is column `k`, row `j`, and the point's
/// place in it, `s` across and `t` down, each in `[0, 1]`.
#[derive(Clone, Copy, Debug)]
struct GridAt {
    k: usize,
    j: usize,
    s: f32,
    t: f32,
}

impl GridAt {
    /// The bilinear interpolation of a cell's corner values (`a` at `(k, j)`, `b` at
    /// `(k + 1, j)`, `c` at `(k, j + 1)`, `d` at `(k + 1, j + 1)`).
    fn mix<T>(&self, a: T, b: T, c: T, d: T) -> T
    where
        T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
    {
        let (s, t) = (self.s, self.t);
        (a * (1.0 - s) + b * s) * (1.0 - t) + (c * (1.0 - s) + d * s) * t
    }
}

impl Grid {
    fn new(w: usize, h: usize, filter: EnvFilter) -> Grid {
        let poles = filter == EnvFilter::BilinearPoles && h >= 3;
        Grid {
            w,
            h,
            poles,
            rows: if poles { h } else { h + 2 },
        }
    }

    /// The image row grid row `j` holds.
    fn image_row(&self, j: usize) -> usize {
        if self.poles {
            j
        } else {
            j.saturating_sub(1).min(self.h - 1)
        }
    }

    /// The `v` of grid row `j`.
    fn row_v(&self, j: usize) -> f32 {
        if self.poles {
            j as f32 / (self.h - 1) as f32
        } else if j == 0 {
            0.0
        } else if j > self.h {
            1.0
        } else {
            (j as f32 - 0.5) / self.h as f32
        }
    }

    /// The cell and the place in it of `(u, v)`, `u` in `[0, 1)`, `v` in `[0, 1]`.
    fn at(&self, u: f32, v: f32) -> GridAt {
        let x = (u * self.w as f32 - 0.5).rem_euclid(self.w as f32);
        let k = (x as usize).min(self.w - 1);
        let s = (x - k as f32).clamp(0.0, 1.0);
        let (j, t) = if self.poles {
            let y = v * (self.h - 1) as f32;
            let j = (y as usize).min(self.h - 2);
            (j, y - j as f32)
        } else {
            let hf = self.h as f32;
            let y = v * hf + 0.5;
            if y < 1.0 {
                (0, 2.0 * v * hf)
            } else if y >= hf {
                (self.h, (y - hf) * 2.0)
            } else {
                let j = (y as usize).clamp(1, self.h - 1);
                (j, y - j as f32)
            }
        };
        GridAt {
            k,
            j,
            s,
            t: t.clamp(0.0, 1.0),
        }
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

    /// A small sky of varied texels (a bright one among them), read `filter`-wise and placed by
    /// a rotation about a tilted axis as well as about +y.
    fn bilinear_sky(filter: EnvFilter) -> Environment {
        let (w, h) = (7u32, 5u32);
        let pixels = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                if i == 2 * w + 3 {
                    [40.0, 30.0, 20.0]
                } else {
                    [0.2 + 0.1 * x, 0.1 + 0.2 * y, 0.3]
                }
            })
            .collect();
        Environment::build(
            Image {
                width: w,
                height: h,
                pixels,
            },
            &EnvOptions {
                scale: 2.0,
                rotation_degrees: 25.0,
                to_world: Some(Mat3A::from_axis_angle(
                    glam::Vec3::new(1.0, 2.0, 0.5).normalize(),
                    0.7,
                )),
                filter,
            },
        )
    }

    /// `f` integrated over the sphere by the midpoint rule in `(theta, phi)`.
    fn over_sphere(f: impl Fn(Vec3) -> f64) -> f64 {
        let (nt, np) = (400, 800);
        let mut total = 0.0f64;
        for i in 0..nt {
            let theta = (i as f64 + 0.5) / nt as f64 * std::f64::consts::PI;
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                let d = Vec3::new(
                    (theta.sin() * phi.cos()) as f32,
                    theta.cos() as f32,
                    (theta.sin() * phi.sin()) as f32,
                );
                total += f(d)
                    * theta.sin()
                    * (std::f64::consts::PI / nt as f64)
                    * (2.0 * std::f64::consts::PI / np as f64);
            }
        }
        total
    }

    #[test]
    fn bilinear_lookup_meets_the_texels_at_their_centres_and_is_continuous() {
        for filter in [EnvFilter::Bilinear, EnvFilter::BilinearPoles] {
            let e = bilinear_sky(filter);
            let (w, h) = (7usize, 5usize);
            let v_of = |y: usize| match filter {
                EnvFilter::BilinearPoles => y as f32 / (h - 1) as f32,
                _ => (y as f32 + 0.5) / h as f32,
            };
            // (a pole row's grid points are one direction: the rows between them)
            let rows = match filter {
                EnvFilter::BilinearPoles => 1..h - 1,
                _ => 0..h,
            };
            for y in rows {
                for x in 0..w {
                    let (u, v) = ((x as f32 + 0.5) / w as f32, v_of(y));
                    let got = e.eval(e.direction_at(u, v));
                    let want = Color::from(e.image.get(x as u32, y as u32)) * 2.0;
                    assert!(
                        (got - want).abs().max_element() < 1e-3 * want.max_element(),
                        "{filter:?} {x} {y}: {got} {want}"
                    );
                    // halfway to the next column (across the seam for the last): the mean
                    let got = e.eval(e.direction_at((u + 0.5 / w as f32).rem_euclid(1.0), v));
                    let next = Color::from(e.image.get(((x + 1) % w) as u32, y as u32)) * 2.0;
                    let mean = (want + next) * 0.5;
                    assert!(
                        (got - mean).abs().max_element() < 1e-3 * mean.max_element(),
                        "{filter:?} {x} {y}"
                    );
                }
            }
            // no jump anywhere: neighbouring directions 1e-3 apart differ by a little
            for i in 0..2000u32 {
                let (u, v) = (
                    crate::sampler::uniform(3, i, 0, 0, 0),
                    0.002 + 0.996 * crate::sampler::uniform(3, i, 0, 0, 1),
                );
                let (a, b) = (
                    e.eval(e.direction_at(u, v)),
                    e.eval(e.direction_at(u + 1e-4, v + 1e-4)),
                );
                assert!((a - b).abs().max_element() < 0.05 * 2.0 * 40.0, "{u} {v}");
            }
        }
    }

    #[test]
    fn bilinear_sampling_draws_its_pdf_which_integrates_to_one() {
        for filter in [EnvFilter::Bilinear, EnvFilter::BilinearPoles] {
            let e = bilinear_sky(filter);
            let total = over_sphere(|d| e.pdf(d) as f64);
            assert!((total - 1.0).abs() < 2e-3, "{filter:?}: {total}");
            // the samples report the pdf of where they land, and fall in bands of v as the
            // pdf integrated over each band says (a chi-square over 20 bands and 4 quarters
            // of u, in the sky's frame)
            let n = 200_000u32;
            let (nb, nq) = (20usize, 4usize);
            let mut counts = vec![0u32; nb * nq];
            for k in 0..n {
                let u = (
                    crate::sampler::uniform(7, k, 0, 0, 0),
                    crate::sampler::uniform(7, k, 0, 0, 1),
                );
                let (d, p) = e.sample(u);
                assert!((d.length() - 1.0).abs() < 1e-4);
                assert!(
                    (p - e.pdf(d)).abs() <= 1e-4 * p.max(1e-3),
                    "{p} {}",
                    e.pdf(d)
                );
                let (su, sv) = e.to_uv(d);
                let bin = ((sv * nb as f32) as usize).min(nb - 1) * nq
                    + ((su * nq as f32) as usize).min(nq - 1);
                counts[bin] += 1;
            }
            let mut chi2 = 0.0;
            for (b, &count) in counts.iter().enumerate() {
                let (j, q) = (b / nq, b % nq);
                let expected = over_sphere(|d| {
                    let (su, sv) = e.to_uv(d);
                    let inside = ((sv * nb as f32) as usize).min(nb - 1) == j
                        && ((su * nq as f32) as usize).min(nq - 1) == q;
                    if inside {
                        e.pdf(d) as f64
                    } else {
                        0.0
                    }
                }) * n as f64;
                chi2 += (count as f64 - expected).powi(2) / expected;
            }
            // 79 degrees of freedom: the 0.1% point is 124
            assert!(chi2 < 124.0, "{filter:?}: chi2 {chi2}");
        }
    }

    #[test]
    fn bilinear_importance_sampling_estimates_the_sky_integral() {
        for filter in [EnvFilter::Bilinear, EnvFilter::BilinearPoles] {
            let e = bilinear_sky(filter);
            let exact = over_sphere(|d| e.eval(d).y as f64);
            let n = 100_000u32;
            let mut sum = 0.0f64;
            for k in 0..n {
                let u = (
                    crate::sampler::uniform(9, k, 0, 0, 0),
                    crate::sampler::uniform(9, k, 0, 0, 1),
                );
                let (d, p) = e.sample(u);
                sum += (e.eval(d).y / p) as f64;
            }
            let est = sum / n as f64;
            assert!(
                (est / exact - 1.0).abs() < 0.01,
                "{filter:?}: {est} {exact}"
            );
        }
    }

    #[test]
    fn sample_linear_inverts_the_linear_cdf() {
        for &(a, b) in &[(1.0f32, 1.0f32), (0.0, 2.0), (3.0, 0.0), (0.2, 5.0)] {
            for i in 0..=10 {
                let u = i as f32 / 10.0;
                let t = sample_linear(u, a, b);
                let cdf = (a * t + (b - a) * t * t / 2.0) / ((a + b) / 2.0);
                assert!((cdf - u).abs() < 1e-5, "{a} {b} {u}: {t} {cdf}");
            }
        }
    }
}
