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

/// The unit of a film's fixed-point sums ([`Film`], [`SplatFilm`]): a value is kept as the
/// nearest integer multiple of `2^-32`.
pub const FIXED_SCALE: f64 = 4_294_967_296.0;

/// A fixed-point sum: a count of `1 / FIXED_SCALE`. 128 bits give a resolution of `2.3e-10`
/// and a range of `4e28`: a sun of radiance `1e9` seen by a pixel for `1e7` samples fits 10^11
/// times over (64 bits held `2e9` at this resolution, which such a pixel overflows).
pub type Fixed = i128;

/// The largest magnitude one value takes, `2^92` units (radiance `1.2e18`): the sums a pixel
/// gathers, at most `2^24` samples from each of the `33^2` pixels the widest filter reaches,
/// stay within `i128`, so the adds that gather them need no saturation.
const FIXED_MAX: f64 = 4_951_760_157_141_521_099_596_496_896.0;

/// `v` in units of `1 / FIXED_SCALE`, truncated toward zero (any rule that is the same
/// everywhere does: a truncation is one instruction, where rounding calls the C library on the
/// baseline x86-64; its bias, half a unit, is 1e-10 of radiance a sample). Through 64 bits
/// where the value fits them, the usual case; NaN is 0.
#[inline]
pub(crate) fn fixed(v: f32) -> Fixed {
    let x = v as f64 * FIXED_SCALE;
    if x.abs() < 9.0e18 {
        x as i64 as Fixed
    } else {
        x.clamp(-FIXED_MAX, FIXED_MAX) as Fixed
    }
}

/// `v` as a float: through 64 bits where it fits them (one instruction, where a 128-bit
/// conversion calls a library routine).
#[inline]
fn to_f64(v: Fixed) -> f64 {
    let low = v as i64;
    if v == low as Fixed {
        // (the same value as `v as f64`, which LLVM, seeing that, folded this branch into:
        // a call to the 128-bit conversion, 45 instructions, 3% of a 1 spp render; the
        // black box keeps the one instruction of a 64-bit conversion)
        std::hint::black_box(low) as f64
    } else {
        v as f64
    }
}

/// Light splatted onto an image from anywhere (light paths), each pixel's sum kept in fixed
/// point ([`Fixed`] multiples of `1 / FIXED_SCALE`, saturating). Integer addition is associative,
/// so the sums do not depend on the order of the splats: not on the threads' timing, nor on the
/// batches the paths were traced in, nor on how the work was split into parts, which merge
/// exactly ([`SplatFilm::merge`]) wherever they were rendered. (Floating-point sums would
/// differ in the last bits with the order; the resolution here, `2.3e-10`, is far below any
/// light a pixel can show, and the range, `4e28`, above any sum of its samples.)
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplatFilm {
    width: u32,
    height: u32,
    sums: Vec<[Fixed; 3]>,
}

/// `n` zeroed sums; an error naming the resolution where the memory cannot be had.
fn zeroed<T: Clone + Default>(width: u32, height: u32) -> Result<Vec<T>, crate::Error> {
    let n = width as usize * height as usize;
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        crate::Error::Options(format!(
            "resolution {width}x{height}: not enough memory for the image"
        ))
    })?;
    v.resize(n, T::default());
    Ok(v)
}

/// The error of merging a film of another size.
fn other_size(a: (u32, u32), b: (u32, u32)) -> crate::Error {
    crate::Error::Options(format!(
        "cannot merge a {}x{} film into a {}x{} one",
        b.0, b.1, a.0, a.1
    ))
}

impl SplatFilm {
    /// An empty film of `width x height` pixels; an error where the memory cannot be had.
    pub fn new(width: u32, height: u32) -> Result<SplatFilm, crate::Error> {
        Ok(SplatFilm {
            width,
            height,
            sums: zeroed(width, height)?,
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
            p[k] = p[k].saturating_add(fixed(c[k]));
        }
    }

    /// Adds another part's splats (the same size): the result is the same bits as if one film
    /// had received both parts' splats, in any order.
    pub fn merge(&mut self, other: &SplatFilm) -> Result<(), crate::Error> {
        if other.size() != self.size() {
            return Err(other_size(self.size(), other.size()));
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
        let inv = 1.0 / (FIXED_SCALE * spp.max(1) as f64);
        self.sums
            .iter()
            .map(|p| p.map(|v| (to_f64(v.max(0)) * inv) as f32))
            .collect()
    }

    /// The raw sums, row by row (for a part's file).
    pub fn sums(&self) -> &[[Fixed; 3]] {
        &self.sums
    }

    /// A film of the given sums (read from a part's file); an error where their count is not
    /// `width * height`.
    pub fn from_sums(
        width: u32,
        height: u32,
        sums: Vec<[Fixed; 3]>,
    ) -> Result<SplatFilm, crate::Error> {
        if sums.len() != width as usize * height as usize {
            return Err(crate::Error::Options(format!(
                "{} splat sums for a {width}x{height} film",
                sums.len()
            )));
        }
        Ok(SplatFilm {
            width,
            height,
            sums,
        })
    }
}

/// What a share of a render's samples adds up to: per pixel, the filter-weighted sums of the
/// camera samples' radiance and of their filter weights (`[r, g, b, w]`), and the light that
/// light paths splatted onto the image ([`SplatFilm`]). Every sum is kept in fixed point, so
/// that any split of the work (tiles, threads, crops, ranges of sample indices, machines)
/// merges into the same bits: this is the film contract that parts of a render and a farm
/// rely on. A pixel is `sum / w` of its camera samples plus its splats over the samples per
/// pixel ([`Film::image`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Film {
    width: u32,
    height: u32,
    pixels: Vec<[Fixed; 4]>,
    splats: Option<SplatFilm>,
    moments: Option<Vec<Moments>>,
}

/// A pixel's own camera samples' moments, for its variance, and for adaptive sampling: the
/// sums of their radiance and of its square per channel (in fixed point, so that they merge
/// exactly as the film does), and their count (dropped samples included: the count is the
/// samples the pixel took).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Moments {
    /// The sum of the samples' radiance, per channel.
    pub sum: [Fixed; 3],
    /// The sum of its square, per channel.
    pub sum_sq: [Fixed; 3],
    /// The samples taken.
    pub n: u64,
    /// Adaptive sampling: the pixel's error at the first check ([`Moments::error`] of its
    /// first samples, as `f32` bits; 0 before it), which its neighbours are judged by later
    /// ([`Moments::first_error`]).
    pub first: u32,
}

impl Moments {
    /// Counts one sample of radiance `c` (`None`: a sample dropped as NaN or infinite).
    #[inline]
    pub fn add(&mut self, c: Option<[f32; 3]>) {
        self.n += 1;
        if let Some(c) = c {
            for (k, v) in c.into_iter().enumerate() {
                self.sum[k] = self.sum[k].saturating_add(fixed(v));
                self.sum_sq[k] = self.sum_sq[k].saturating_add(fixed(v * v));
            }
        }
    }

    /// Adds another part's moments of the same pixel.
    pub fn merge(&mut self, o: &Moments) {
        for k in 0..3 {
            self.sum[k] = self.sum[k].saturating_add(o.sum[k]);
            self.sum_sq[k] = self.sum_sq[k].saturating_add(o.sum_sq[k]);
        }
        self.n += o.n;
        // (a part that rendered the pixel's first samples for its neighbours' sake holds the
        // same error as the part the pixel is in; a later round holds none: the larger is it)
        self.first = self.first.max(o.first);
    }

    /// The error recorded at adaptive sampling's first check (0 before it).
    pub fn first_error(&self) -> f64 {
        f32::from_bits(self.first) as f64
    }

    /// Records `error` (at least 0) as the error at the first check.
    pub fn set_first_error(&mut self, error: f64) {
        // (the bits of floats at least 0 order as the floats do, so merging by the larger
        // bits keeps the larger error)
        self.first = (error.max(0.0) as f32).to_bits();
    }

    /// The samples taken.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The mean radiance of the samples, per channel.
    pub fn mean(&self) -> [f64; 3] {
        let n = self.n.max(1) as f64;
        self.sum.map(|v| to_f64(v) / FIXED_SCALE / n)
    }

    /// The variance of the mean, `s^2 / n` per channel: `s^2 = (sum c^2 - (sum c)^2 / n) /
    /// (n - 1)`, the unbiased sample variance (0 with fewer than two samples).
    pub fn variance_of_mean(&self) -> [f32; 3] {
        if self.n < 2 {
            return [0.0; 3];
        }
        let n = self.n as f64;
        std::array::from_fn(|k| {
            let s = to_f64(self.sum[k]) / FIXED_SCALE;
            let q = to_f64(self.sum_sq[k]) / FIXED_SCALE;
            let var = ((q - s * s / n) / (n - 1.0)).max(0.0);
            (var / n) as f32
        })
    }

    /// The estimated error of the pixel's value relative to `white`, the luminance the display
    /// shows as white (`2^-exposure`): the standard error of the mean luminance of its samples
    /// over `white`, `sqrt(s^2 / n) / white`. Luminance by Rec. 709's weights, the variance of
    /// `Y = sum w_k c_k` taken as `sum w_k^2 var_k` (the channels' covariance left out).
    ///
    /// Why white and not the pixel's own value: an image's error is the sum of its pixels'
    /// squared errors, and a threshold on each pixel's error relative to its own value sends
    /// the samples into the dark corners, where that sum hardly changes. On the Cornell box a
    /// relative threshold made the image's RMSE 0.78x uniform sampling's at equal time; this
    /// one lowers it (`docs/farm.md`, "Adaptive sampling", gives the figures).
    pub fn error(&self, white: f64) -> f64 {
        let w = crate::math::LUMINANCE_WEIGHTS;
        let v = self.variance_of_mean();
        let var: f64 = (0..3).map(|k| w[k] * w[k] * v[k] as f64).sum();
        var.sqrt() / white
    }
}

impl Film {
    /// An empty film of `width x height` pixels; an error where the memory cannot be had.
    pub fn new(width: u32, height: u32) -> Result<Film, crate::Error> {
        Ok(Film {
            width,
            height,
            pixels: zeroed(width, height)?,
            splats: None,
            moments: None,
        })
    }

    /// The film's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Adds a camera sample's filter-weighted sums `[w r, w g, w b, w]` to pixel `index`.
    #[inline]
    pub fn add(&mut self, index: usize, sums: [Fixed; 4]) {
        let p = &mut self.pixels[index];
        for k in 0..4 {
            p[k] = p[k].saturating_add(sums[k]);
        }
    }

    /// The light splatted onto the film (allocated when first asked for).
    pub fn splats_mut(&mut self) -> Result<&mut SplatFilm, crate::Error> {
        if self.splats.is_none() {
            self.splats = Some(SplatFilm::new(self.width, self.height)?);
        }
        Ok(self.splats.as_mut().expect("just made"))
    }

    /// The splats, if any were made.
    pub fn splats(&self) -> Option<&SplatFilm> {
        self.splats.as_ref()
    }

    /// Each pixel's own samples' moments (allocated when first asked for).
    pub fn moments_mut(&mut self) -> Result<&mut [Moments], crate::Error> {
        if self.moments.is_none() {
            self.moments = Some(zeroed(self.width, self.height)?);
        }
        Ok(self.moments.as_mut().expect("just made"))
    }

    /// The moments, if they were kept (for the variance and samples AOVs, and adaptive
    /// sampling).
    pub fn moments(&self) -> Option<&[Moments]> {
        self.moments.as_deref()
    }

    /// The moments to add to, if they are kept.
    pub fn moments_if_kept_mut(&mut self) -> Option<&mut [Moments]> {
        self.moments.as_deref_mut()
    }

    /// This film with the given moments (read from a part's file).
    pub fn with_moments(mut self, moments: Vec<Moments>) -> Result<Film, crate::Error> {
        if moments.len() != self.pixels.len() {
            return Err(crate::Error::Options(format!(
                "{} pixel moments for a {}x{} film",
                moments.len(),
                self.width,
                self.height
            )));
        }
        self.moments = Some(moments);
        Ok(self)
    }

    /// The camera samples' sums `[w r, w g, w b, w]`, row by row (for a part's file).
    pub fn sums(&self) -> &[[Fixed; 4]] {
        &self.pixels
    }

    /// A film of the given sums (read from a part's file).
    pub fn from_sums(
        width: u32,
        height: u32,
        pixels: Vec<[Fixed; 4]>,
        splats: Option<SplatFilm>,
    ) -> Result<Film, crate::Error> {
        if pixels.len() != width as usize * height as usize
            || splats.as_ref().is_some_and(|s| s.size() != (width, height))
        {
            return Err(crate::Error::Options(format!(
                "{} pixel sums for a {width}x{height} film",
                pixels.len()
            )));
        }
        Ok(Film {
            width,
            height,
            pixels,
            splats,
            moments: None,
        })
    }

    /// Adds another part's film (the same size): the same bits as one film given both
    /// parts' samples, in any order.
    pub fn merge(&mut self, other: &Film) -> Result<(), crate::Error> {
        if other.size() != self.size() {
            return Err(other_size(self.size(), other.size()));
        }
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            for k in 0..4 {
                a[k] = a[k].saturating_add(b[k]);
            }
        }
        if let Some(o) = &other.splats {
            self.splats_mut()?.merge(o)?;
        }
        if let Some(o) = &other.moments {
            for (a, b) in self.moments_mut()?.iter_mut().zip(o) {
                a.merge(b);
            }
        }
        Ok(())
    }

    /// The image: each pixel its camera samples' `sum / w` (none where the weights sum to 0 or
    /// less, as a filter with negative lobes can make them) plus its splats over `spp`; every
    /// pixel finite and not negative.
    pub fn image(&self, spp: u32) -> Vec<[f32; 3]> {
        self.image_adding(spp, None)
    }

    /// The image of an adaptive render of `passes` passes whose samples were splatted through
    /// `filter`: as [`Film::image`], but each pixel `q` that stopped after `n_q` samples
    /// counts for its neighbours as though it had taken every pass, its missing `passes -
    /// n_q` samples each adding the filter's mean weight over the pixel, `w(p - q)`, times
    /// its mean radiance. Without this a pixel beside ones that stopped early would weigh its
    /// neighbours' samples by their counts rather than by the filter (a ceiling pixel beside
    /// the Cornell box's light, whose pixels stop at the first check, came out 4% dark). A
    /// pixel that took every pass adds nothing, so the image of a render where none stopped
    /// is [`Film::image`]'s.
    pub fn adaptive_image(&self, passes: u32, filter: &Filter) -> Vec<[f32; 3]> {
        let Some(moments) = &self.moments else {
            return self.image(passes);
        };
        let r = filter.radius();
        let m = (r - 0.5).ceil().max(0.0) as i64;
        // w(k): the filter's mean weight at a pixel k away from a sample uniform in its pixel,
        // integral over u in [0, 1) of f(k + 0.5 - u), by the midpoint rule
        const STEPS: usize = 256;
        let w1: Vec<f64> = (-m..=m)
            .map(|k| {
                (0..STEPS)
                    .map(|j| {
                        let u = (j as f32 + 0.5) / STEPS as f32;
                        filter.eval(k as f32 + 0.5 - u) as f64
                    })
                    .sum::<f64>()
                    / STEPS as f64
            })
            .collect();
        let (w, h) = (self.width as i64, self.height as i64);
        let mut extra = vec![[0.0f64; 4]; self.pixels.len()];
        for (q, mo) in moments.iter().enumerate() {
            if mo.n == 0 || mo.n >= passes as u64 {
                continue;
            }
            let missing = (passes as u64 - mo.n) as f64;
            let mean = mo.mean();
            let (qx, qy) = (q as i64 % w, q as i64 / w);
            for (j, wy) in w1.iter().enumerate() {
                let py = qy + j as i64 - m;
                if py < 0 || py >= h {
                    continue;
                }
                for (i, wx) in w1.iter().enumerate() {
                    let px = qx + i as i64 - m;
                    if px < 0 || px >= w {
                        continue;
                    }
                    let f = wx * wy * missing;
                    let e = &mut extra[(py * w + px) as usize];
                    for k in 0..3 {
                        e[k] += f * mean[k];
                    }
                    e[3] += f;
                }
            }
        }
        self.image_adding(passes, Some(&extra))
    }

    /// The image, with `extra` sums `[w r, w g, w b, w]` (in radiance, not fixed point) added to
    /// each pixel's camera samples'.
    ///
    /// Each pixel on its own, on the current rayon pool (the render's, where it runs in one):
    /// 0.12 s of a 2048x2048 render, which one thread would spend while the others wait.
    fn image_adding(&self, spp: u32, extra: Option<&[[f64; 4]]>) -> Vec<[f32; 3]> {
        use rayon::prelude::*;
        let splat = self.splats.as_ref().map(|s| s.image(spp));
        self.pixels
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .map(|(i, a)| {
                let mut px = [0.0f32; 3];
                let mut sums: [f64; 4] = a.map(|v| to_f64(v) / FIXED_SCALE);
                if let Some(e) = extra {
                    for k in 0..4 {
                        sums[k] += e[i][k];
                    }
                }
                if sums[3] > 0.0 {
                    let inv = 1.0 / sums[3];
                    for k in 0..3 {
                        px[k] = (sums[k] * inv) as f32;
                    }
                }
                if let Some(sp) = &splat {
                    for k in 0..3 {
                        px[k] += sp[i][k];
                    }
                }
                for v in &mut px {
                    if !(*v > 0.0 && v.is_finite()) {
                        *v = 0.0;
                    }
                }
                px
            })
            .collect()
    }
}

/// A camera sample's contribution `[f r, f g, f b, f]` to a pixel, in fixed point: its
/// radiance `c` weighted by the filter's `f`.
#[inline]
pub fn weighted(c: [f32; 3], f: f32) -> [Fixed; 4] {
    [fixed(f * c[0]), fixed(f * c[1]), fixed(f * c[2]), fixed(f)]
}

/// A share of a render's work: the samples with indices in `samples` of the pixels in
/// `crop`, `[x0, y0, x1, y1)` (their light may land beyond it: a filter's reach, light paths).
/// Parts whose crops and sample ranges cover the image's pixels and samples once merge into
/// the film of the whole render, bit for bit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    /// The pixels, `[x0, y0, x1, y1)`.
    pub crop: [u32; 4],
    /// The sample indices.
    pub samples: std::ops::Range<u32>,
}

impl Part {
    /// The whole render: every pixel of a `width x height` image, every sample of `spp`.
    pub fn whole(width: u32, height: u32, spp: u32) -> Part {
        Part {
            crop: [0, 0, width, height],
            samples: 0..spp,
        }
    }

    /// Whether this is the whole of a `width x height` render of `spp` samples.
    pub fn is_whole(&self, width: u32, height: u32, spp: u32) -> bool {
        *self == Part::whole(width, height, spp)
    }

    /// An error unless the part lies within a `width x height` image of `spp` samples and is
    /// not empty.
    pub fn check(&self, width: u32, height: u32, spp: u32) -> Result<(), crate::Error> {
        let [x0, y0, x1, y1] = self.crop;
        if !(x0 < x1 && y0 < y1 && x1 <= width && y1 <= height) {
            return Err(crate::Error::Options(format!(
                "crop {x0},{y0},{x1},{y1} is empty or outside the {width}x{height} image (x0,y0,x1,y1 with x0 < x1 <= {width} and y0 < y1 <= {height})"
            )));
        }
        let r = &self.samples;
        if !(r.start < r.end && r.end <= spp) {
            return Err(crate::Error::Options(format!(
                "samples {}..{} is empty or outside the {spp} samples of a pixel (A..B with A < B <= {spp})",
                r.start, r.end
            )));
        }
        Ok(())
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
