//! Pixel reconstruction filters, used by importance sampling: each camera sample's position in the
//! pixel is drawn from the filter's own distribution (pbrt-v4's approach), and weighted by
//! `f / pdf` (1 for a positive filter; the sign for Mitchell's negative lobes). A pixel is the
//! weighted mean of its samples. Samples stray up to the filter's radius beyond the pixel, across
//! tile borders too, and every pixel stays a pure function of its own samples.
//!
//! Light that arrives anywhere on the image (a light path joined to the camera) goes to a
//! [`SplatFilm`], which sums in fixed point so that the order of the additions cannot change a
//! bit.

use crate::sampler::Cdf;

/// A [`SplatFilm`]'s unit: a splat is kept as the nearest integer multiple of `2^-32`.
pub const SPLAT_SCALE: f64 = 4_294_967_296.0;

/// Light splatted onto an image from anywhere (light paths), each pixel's sum kept in fixed
/// point (`i64` multiples of `1 / SPLAT_SCALE`, saturating). Integer addition is associative,
/// so the sums do not depend on the order of the splats: not on the threads' timing, nor on the
/// batches the paths were traced in, nor on how the work was split into parts, which merge
/// exactly ([`SplatFilm::merge`]) wherever they were rendered. (Floating-point sums would
/// differ in the last bits with the order; the resolution here, `2.3e-10`, is far below any
/// light a pixel can show, and the range, `2^31`, above any it can hold.)
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplatFilm {
    width: u32,
    height: u32,
    sums: Vec<[i64; 3]>,
}

impl SplatFilm {
    /// An empty film of `width x height` pixels; an error where the memory cannot be had.
    pub fn new(width: u32, height: u32) -> Result<SplatFilm, crate::Error> {
        let n = width as usize * height as usize;
        let mut sums = Vec::new();
        sums.try_reserve_exact(n).map_err(|_| {
            crate::Error::Options(format!(
                "resolution {width}x{height}: not enough memory for the image"
            ))
        })?;
        sums.resize(n, [0; 3]);
        Ok(SplatFilm {
            width,
            height,
            sums,
        })
    }

    /// The film's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Adds `c` to pixel `index` (row-major). A value beyond the fixed-point range saturates.
    #[inline]
    pub fn add(&mut self, index: usize, c: [f32; 3]) {
        let p = &mut self.sums[index];
        for k in 0..3 {
            // (`as` saturates, and takes NaN to 0)
            let v = (c[k] as f64 * SPLAT_SCALE).round() as i64;
            p[k] = p[k].saturating_add(v);
        }
    }

    /// Adds another part's splats (the same size): the result is the same bits as if one film
    /// had received both parts' splats, in any order.
    pub fn merge(&mut self, other: &SplatFilm) -> Result<(), crate::Error> {
        if other.size() != self.size() {
            return Err(crate::Error::Options(format!(
                "cannot merge a {}x{} film into a {}x{} one",
                other.width, other.height, self.width, self.height
            )));
        }
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            for k in 0..3 {
                a[k] = a[k].saturating_add(b[k]);
            }
        }
        Ok(())
    }

    /// The image: each pixel's sum over `spp`, negative sums (a filter's negative lobes) as 0.
    pub fn image(&self, spp: u32) -> Vec<[f32; 3]> {
        let inv = 1.0 / (SPLAT_SCALE * spp.max(1) as f64);
        self.sums
            .iter()
            .map(|p| p.map(|v| (v.max(0) as f64 * inv) as f32))
            .collect()
    }
}

/// The filter kinds, each separable `f(x, y) = f(x) f(y)`, `x, y` in pixels from the centre.
#[derive(Clone, Debug, PartialEq)]
pub enum Filter {
    /// 1 inside the radius.
    Box {
        /// Half the width, in pixels.
        radius: f32,
    },
    /// `max(0, 1 - |x| / radius)`.
    Tent {
        /// Where it reaches 0, in pixels.
        radius: f32,
    },
    /// `exp(-x^2 / (2 sigma^2)) - exp(-r^2 / (2 sigma^2))`, clipped at the radius.
    Gaussian {
        /// Where it is clipped, in pixels.
        radius: f32,
        /// Standard deviation, in pixels.
        sigma: f32,
    },
    /// Mitchell and Netravali's cubic with parameters `b` and `c` (1/3, 1/3 is their choice).
    Mitchell {
        /// Where it reaches 0, in pixels (the cubic's 2).
        radius: f32,
        /// Mitchell and Netravali's `B`.
        b: f32,
        /// Mitchell and Netravali's `C`.
        c: f32,
    },
    /// Lanczos' windowed sinc, `sinc(x) sinc(x / tau)` inside the radius, with
    /// `sinc(x) = sin(pi x) / (pi x)` (pbrt-v4's `sinc` filter; Mitsuba's `lanczos` with
    /// `radius = tau = lobes`). Negative between its lobes, as Mitchell's is.
    Lanczos {
        /// Where it is cut off, in pixels.
        radius: f32,
        /// The window's width: `tau` lobes of the sinc are kept at full height.
        tau: f32,
    },
}

/// How samples become pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterMode {
    /// Each sample adds its filter-weighted radiance to every pixel within the filter's radius
    /// (Mitsuba 3, pbrt-v3): less noise, since each pixel draws on its neighbours' samples too.
    #[default]
    Splat,
    /// Each sample's offset is drawn from the filter and counts for its own pixel only (pbrt-v4).
    Importance,
}

crate::names::named!(FilterMode, "filter mode" {
    Splat = "splat",
    Importance = "importance",
});

impl Default for Filter {
    fn default() -> Filter {
        Filter::Box { radius: 0.5 }
    }
}

impl Filter {
    /// The filter's reach from the pixel centre, in pixels.
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box { radius } | Filter::Tent { radius } => radius,
            Filter::Gaussian { radius, .. }
            | Filter::Mitchell { radius, .. }
            | Filter::Lanczos { radius, .. } => radius,
        }
    }

    /// The 1D profile `f(x)`.
    pub fn eval(&self, x: f32) -> f32 {
        let r = self.radius();
        if x.abs() > r {
            return 0.0;
        }
        match *self {
            Filter::Box { .. } => 1.0,
            Filter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0),
            Filter::Gaussian { radius, sigma } => {
                let g = |v: f32| (-v * v / (2.0 * sigma * sigma)).exp();
                (g(x) - g(radius)).max(0.0)
            }
            Filter::Mitchell { radius, b, c } => {
                // the cubic is defined on [-2, 2]: scale the radius onto it
                let x = (2.0 * x / radius).abs();
                if x < 1.0 {
                    ((12.0 - 9.0 * b - 6.0 * c) * x * x * x
                        + (-18.0 + 12.0 * b + 6.0 * c) * x * x
                        + (6.0 - 2.0 * b))
                        / 6.0
                } else if x < 2.0 {
                    ((-b - 6.0 * c) * x * x * x
                        + (6.0 * b + 30.0 * c) * x * x
                        + (-12.0 * b - 48.0 * c) * x
                        + (8.0 * b + 24.0 * c))
                        / 6.0
                } else {
                    0.0
                }
            }
            Filter::Lanczos { tau, .. } => {
                let sinc = |v: f32| {
                    let pv = std::f32::consts::PI * v;
                    if pv.abs() < 1e-5 {
                        1.0 - pv * pv / 6.0
                    } else {
                        pv.sin() / pv
                    }
                };
                sinc(x) * sinc(x / tau)
            }
        }
    }

    /// A table to sample the filter from.
    pub fn sampler(&self) -> FilterSampler {
        FilterSampler::new(self)
    }
}

/// Samples the 1D profile `|f|` by a piecewise-constant table (256 bins over `[-r, r]`).
#[derive(Clone, Debug, PartialEq)]
pub struct FilterSampler {
    filter: Filter,
    radius: f32,
    /// The bins, in proportion to `|f|`.
    cdf: Cdf,
    /// `|f|` of each bin divided by its integral: the pdf in the bin.
    pdf: Vec<f32>,
    is_box: bool,
}

const BINS: usize = 256;

impl FilterSampler {
    fn new(filter: &Filter) -> FilterSampler {
        let r = filter.radius();
        let dx = 2.0 * r / BINS as f32;
        let vals: Vec<f32> = (0..BINS)
            .map(|i| filter.eval(-r + (i as f32 + 0.5) * dx).abs())
            .collect();
        let total: f32 = vals.iter().sum::<f32>() * dx;
        FilterSampler {
            filter: filter.clone(),
            radius: r,
            cdf: Cdf::new(&vals),
            pdf: vals.iter().map(|v| v / total).collect(),
            is_box: matches!(filter, Filter::Box { .. }),
        }
    }

    /// A 1D offset from the pixel centre for `u` in `[0, 1)`, and its weight `f / pdf`.
    fn sample1(&self, u: f32) -> (f32, f32) {
        if self.is_box {
            return ((2.0 * u - 1.0) * self.radius, 1.0);
        }
        let (i, frac) = self.cdf.sample(u);
        let dx = 2.0 * self.radius / BINS as f32;
        let x = -self.radius + (i as f32 + frac) * dx;
        let pdf = self.pdf[i];
        let w = if pdf > 0.0 {
            self.filter.eval(x) / pdf
        } else {
            0.0
        };
        (x, w)
    }

    /// An offset `(dx, dy)` in pixels from the pixel centre and the sample's weight.
    pub fn sample(&self, u: f32, v: f32) -> (f32, f32, f32) {
        let (x, wx) = self.sample1(u);
        let (y, wy) = self.sample1(v);
        (x, y, wx * wy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_offsets_follow_the_filter() {
        // E[w g(x)] / E[w] over the sampled x equals the filter-weighted mean of g
        for f in [
            Filter::Box { radius: 0.5 },
            Filter::Tent { radius: 1.0 },
            Filter::Gaussian {
                radius: 1.5,
                sigma: 0.5,
            },
            Filter::Mitchell {
                radius: 2.0,
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            Filter::Lanczos {
                radius: 3.0,
                tau: 3.0,
            },
        ] {
            let s = f.sampler();
            let g = |x: f32| x * x;
            let n = 20000;
            let (mut num, mut den) = (0.0f64, 0.0f64);
            for i in 0..n {
                let (x, w) = s.sample1((i as f32 + 0.5) / n as f32);
                assert!(x.abs() <= f.radius() + 1e-5);
                num += (w * g(x)) as f64;
                den += w as f64;
            }
            // the same by quadrature
            let m = 100_000;
            let r = f.radius();
            let (mut qn, mut qd, mut qa) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..m {
                let x = -r + (i as f32 + 0.5) * 2.0 * r / m as f32;
                qn += (f.eval(x) * g(x)) as f64;
                qd += f.eval(x) as f64;
                qa += (f.eval(x).abs() * g(x)) as f64;
            }
            // (relative to the mean of |f| g: a filter with negative lobes can weigh g to
            // nearly 0, as Lanczos weighs x^2)
            let (a, b) = (num / den, qn / qd);
            assert!(
                (a - b).abs() < 2e-3 * (qa / qd).max(0.01),
                "{f:?}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn lanczos_is_the_windowed_sinc() {
        let f = Filter::Lanczos {
            radius: 3.0,
            tau: 3.0,
        };
        // sinc(0.5) sinc(1/6) = (2 / pi) (sin(pi / 6) / (pi / 6))
        let want = 2.0 / std::f32::consts::PI * (0.5 / (std::f32::consts::PI / 6.0));
        assert!((f.eval(0.5) - want).abs() < 1e-5, "{}", f.eval(0.5));
        assert!((f.eval(0.0) - 1.0).abs() < 1e-6);
        // zero at the integers, negative in the first side lobe, nothing past the radius
        assert!(f.eval(1.0).abs() < 1e-6 && f.eval(2.0).abs() < 1e-6);
        assert!(f.eval(1.5) < 0.0 && f.eval(-1.5) < 0.0);
        assert_eq!(f.eval(3.1), 0.0);
    }

    #[test]
    fn mitchell_has_negative_lobes_and_unit_centre_shape() {
        let f = Filter::Mitchell {
            radius: 2.0,
            b: 1.0 / 3.0,
            c: 1.0 / 3.0,
        };
        assert!(f.eval(1.5) < 0.0);
        assert!(f.eval(0.0) > f.eval(0.5));
        assert_eq!(f.eval(2.1), 0.0);
    }
}

#[cfg(test)]
mod splat_tests {
    use super::SplatFilm;

    #[test]
    fn splats_sum_to_the_same_bits_in_any_order() {
        // values whose floating-point sum depends on the order (1e8 + 1 - 1e8)
        let vals = [1e8f32, 1.0, -1e8, 0.3, 7e-6, 2.5e3];
        let mut a = SplatFilm::new(2, 1).unwrap();
        let mut b = SplatFilm::new(2, 1).unwrap();
        for v in vals {
            a.add(1, [v, 0.5 * v, 0.0]);
        }
        for v in vals.iter().rev() {
            b.add(1, [*v, 0.5 * v, 0.0]);
        }
        assert_eq!(a, b);
        let img = a.image(2);
        assert_eq!(img[0], [0.0; 3]);
        let want = (2.5e3 + 0.3 + 1.0 + 7e-6) / 2.0;
        assert!((img[1][0] - want).abs() < 1e-6 * want, "{:?}", img[1]);
        // NaN adds nothing; a huge value saturates instead of wrapping
        a.add(0, [f32::NAN, 3e38, 1.0]);
        a.add(0, [0.0, 3e38, 0.0]);
        let img = a.image(1);
        assert_eq!(img[0][0], 0.0);
        assert!(img[0][1] > 2e9 && img[0][1].is_finite());
    }
}
