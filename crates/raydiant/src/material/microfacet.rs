//! What the microfacet BSDFs share: a shading frame, and the distributions of microfacet normals
//! with Smith's masking: Trowbridge-Reitz (GGX), drawn by Heitz's sampling of the visible
//! normals, and Beckmann (Mitsuba's default), drawn by Heitz and d'Eon's visible normals too.

use crate::math::{orthonormal_basis, Vec3};
use std::f32::consts::PI;

/// An orthonormal frame around the shading normal `n`: directions go to local coordinates with
/// `z` along `n`, where the BSDFs are written.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Tangent.
    pub t: Vec3,
    /// Bitangent.
    pub b: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit normal `n`.
    pub fn new(n: Vec3) -> Frame {
        let (t, b) = orthonormal_basis(n);
        Frame { t, b, n }
    }

    /// A frame around `n` whose tangent is `t` made perpendicular to `n` (Gram-Schmidt): an
    /// anisotropic BSDF's axes follow the surface's `dp/du`. A `t` along `n`, or zero, gives
    /// [`Frame::new`]'s.
    pub fn with_tangent(n: Vec3, t: Vec3) -> Frame {
        let t = (t - n * n.dot(t)).normalize_or_zero();
        if t == Vec3::ZERO || !t.is_finite() {
            return Frame::new(n);
        }
        Frame {
            t,
            b: n.cross(t),
            n,
        }
    }

    /// `w` in the frame's coordinates (`z` along the normal).
    #[inline]
    pub fn local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.t), w.dot(self.b), w.dot(self.n))
    }

    /// `w` from the frame's coordinates back to the world.
    #[inline]
    pub fn world(&self, w: Vec3) -> Vec3 {
        self.t * w.x + self.b * w.y + self.n * w.z
    }
}

/// Below this `alpha` a surface is treated as perfectly smooth (a delta lobe).
pub const SMOOTH_ALPHA: f32 = 1e-3;

/// Which distribution of microfacet normals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Distribution {
    /// Trowbridge-Reitz (GGX): long tails, raydiant's default and glTF's and pbrt's.
    #[default]
    Ggx,
    /// Beckmann: Gaussian slopes, shorter tails (Mitsuba's default for its rough BSDFs).
    Beckmann,
}

crate::names::named!(Distribution, "microfacet distribution" {
    Ggx = "ggx",
    Beckmann = "beckmann",
});

/// A microfacet distribution of roughness `alpha` (the slope scale; `alpha = roughness^2`),
/// the same in every direction or, anisotropic, `alpha_x` along the frame's tangent and
/// `alpha_y` along its bitangent (brushed metal: the highlight stretched across the brushing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    /// `alpha` along the tangent (roughness squared).
    pub alpha_x: f32,
    /// `alpha` along the bitangent.
    pub alpha_y: f32,
    /// GGX or Beckmann.
    pub kind: Distribution,
}

impl Microfacet {
    /// The isotropic GGX distribution of `alpha`.
    pub fn new(alpha: f32) -> Microfacet {
        Microfacet::anisotropic(alpha, alpha)
    }

    /// The anisotropic GGX distribution of `alpha_x` along the tangent, `alpha_y` across it.
    pub fn anisotropic(alpha_x: f32, alpha_y: f32) -> Microfacet {
        Microfacet {
            alpha_x,
            alpha_y,
            kind: Distribution::Ggx,
        }
    }

    /// The same roughness in distribution `kind`.
    pub fn with_kind(self, kind: Distribution) -> Microfacet {
        Microfacet { kind, ..self }
    }

    /// True when both alphas are so small the surface is treated as smooth (a delta lobe).
    pub fn is_smooth(&self) -> bool {
        self.alpha_x.max(self.alpha_y) < SMOOTH_ALPHA
    }

    /// The density of microfacet normals for a local half vector (`z > 0`), with
    /// `s = tan^2 (cos^2 phi / a_x^2 + sin^2 phi / a_y^2)`: GGX's
    /// `D(h) = 1 / (pi a_x a_y cos^4 (1 + s)^2)` (with `a_x = a_y = a` the isotropic
    /// `1 / (pi a^2 cos^4 (1 + tan^2 / a^2)^2)`), Beckmann's
    /// `D(h) = exp(-s) / (pi a_x a_y cos^4)`, slopes that are Gaussian of deviation `a / sqrt 2`.
    pub fn d(&self, h: Vec3) -> f32 {
        let c2 = h.z * h.z;
        if c2 <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        // tan^2 (cos^2 phi / a_x^2 + sin^2 phi / a_y^2) = (x^2 / a_x^2 + y^2 / a_y^2) / z^2
        let s = (h.x * h.x / (ax * ax) + h.y * h.y / (ay * ay)) / c2;
        match self.kind {
            Distribution::Ggx => {
                let e = 1.0 + s;
                1.0 / (PI * ax * ay * c2 * c2 * e * e)
            }
            Distribution::Beckmann => (-s).exp() / (PI * ax * ay * c2 * c2),
        }
    }

    /// Smith's masking of one direction, either side, `G1 = 1 / (1 + Lambda)`, with
    /// `a^2 = cos^2 phi a_x^2 + sin^2 phi a_y^2` the roughness in the direction's azimuth. GGX:
    /// `Lambda = (sqrt(1 + a^2 tan^2) - 1) / 2`. Beckmann: `Lambda` holds an error function of
    /// `b = 1 / (a tan)`; Walter et al.'s rational fit (2007) stands for it, as in Mitsuba,
    /// `G1 = (3.535 b + 2.181 b^2) / (1 + 2.276 b + 2.577 b^2)` below `b = 1.6`, 1 above.
    pub fn g1(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        if c2 <= 0.0 {
            return 0.0;
        }
        // a^2 tan^2 = (a_x^2 x^2 + a_y^2 y^2) / z^2
        let a2t2 = (self.alpha_x * self.alpha_x * w.x * w.x
            + self.alpha_y * self.alpha_y * w.y * w.y)
            / c2;
        match self.kind {
            Distribution::Ggx => {
                let lambda = ((1.0 + a2t2).sqrt() - 1.0) * 0.5;
                1.0 / (1.0 + lambda)
            }
            Distribution::Beckmann => {
                if a2t2 <= 0.0 {
                    return 1.0;
                }
                let b = 1.0 / a2t2.sqrt();
                if b >= 1.6 {
                    1.0
                } else {
                    (3.535 * b + 2.181 * b * b) / (1.0 + 2.276 * b + 2.577 * b * b)
                }
            }
        }
    }

    /// The separable masking-shadowing `G = G1(o) G1(i)`.
    pub fn g(&self, o: Vec3, i: Vec3) -> f32 {
        self.g1(o) * self.g1(i)
    }

    /// The density of the visible normals seen from `o` (`o.z > 0`), per solid angle of `h`,
    /// that [`Microfacet::sample_normal`] draws: `D_o(h) = G1(o) max(0, o.h) D(h) / o.z`. For
    /// Beckmann the `G1` here is the exact Smith term ([`beckmann_g1_exact`]), the one the
    /// visible normals follow, so the estimate stays unbiased beside the fitted `G1` of the
    /// BSDF's value.
    pub fn pdf_normal(&self, o: Vec3, h: Vec3) -> f32 {
        let oh = o.dot(h);
        if oh <= 0.0 || o.z <= 0.0 {
            return 0.0;
        }
        let g1 = match self.kind {
            Distribution::Ggx => self.g1(o),
            Distribution::Beckmann => beckmann_g1_exact(self.a_tan(o)),
        };
        g1 * oh * self.d(h) / o.z
    }

    /// `a tan(theta)` of direction `w`, the roughness in its azimuth times its slope.
    fn a_tan(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        ((self.alpha_x * self.alpha_x * w.x * w.x + self.alpha_y * self.alpha_y * w.y * w.y)
            / c2.max(1e-20))
        .sqrt()
    }

    /// A visible microfacet normal for light leaving toward `o`, of density
    /// [`Microfacet::pdf_normal`].
    pub fn sample_normal(&self, o: Vec3, u: (f32, f32)) -> Vec3 {
        match self.kind {
            Distribution::Ggx => self.sample_visible(o, u),
            Distribution::Beckmann => self.sample_visible_beckmann(o, u),
        }
    }

    /// Beckmann's visible normals (Heitz and d'Eon 2014): stretch `o` to unit roughness, draw
    /// the slope of a visible microfacet there ([`beckmann_slope_11`]), turn it to `o`'s
    /// azimuth, unstretch, and make the slope a normal `(-x, -y, 1)`.
    fn sample_visible_beckmann(&self, o: Vec3, u: (f32, f32)) -> Vec3 {
        let s = Vec3::new(self.alpha_x * o.x, self.alpha_y * o.y, o.z).normalize();
        let (sx, sy) = beckmann_slope_11(s.z.clamp(-1.0, 1.0), u);
        let r = (s.x * s.x + s.y * s.y).sqrt();
        let (cos_phi, sin_phi) = if r > 0.0 {
            (s.x / r, s.y / r)
        } else {
            (1.0, 0.0)
        };
        let (x, y) = (cos_phi * sx - sin_phi * sy, sin_phi * sx + cos_phi * sy);
        Vec3::new(-self.alpha_x * x, -self.alpha_y * y, 1.0).normalize()
    }

    /// Heitz's visible-normal sampling of GGX: stretch the view direction to the unit-roughness
    /// configuration, sample a point on the projected hemisphere, unstretch the normal.
    fn sample_visible(&self, o: Vec3, (u1, u2): (f32, f32)) -> Vec3 {
        let vh = Vec3::new(self.alpha_x * o.x, self.alpha_y * o.y, o.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 {
            Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
        } else {
            Vec3::X
        };
        let t2 = vh.cross(t1);
        let r = u1.sqrt();
        let phi = 2.0 * PI * u2;
        let p1 = r * phi.cos();
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        Vec3::new(self.alpha_x * nh.x, self.alpha_y * nh.y, nh.z.max(1e-6)).normalize()
    }
}

/// Smith's exact masking for Beckmann slopes: `G1 = 1 / (1 + Lambda)`,
/// `Lambda = (erf(b) - 1) / 2 + exp(-b^2) / (2 b sqrt(pi))`, `b = 1 / (a tan)`.
pub fn beckmann_g1_exact(a_tan: f32) -> f32 {
    if a_tan <= 0.0 {
        return 1.0;
    }
    let b = 1.0 / a_tan;
    let lambda = 0.5 * (erf(b) - 1.0) + (-b * b).exp() / (2.0 * b * PI.sqrt());
    1.0 / (1.0 + lambda)
}

/// The slope `(x, y)` of a visible microfacet of the unit-roughness Beckmann distribution seen
/// at cosine `cos_i` from the `+x` side. `x` inverts the marginal's CDF
/// `C(x) = k (1 + erf(x) + tan_i exp(-x^2) / sqrt(pi))` (`k` making `C(inf) = 1`) by Newton's
/// method kept inside a bisection bracket, in the `erf` domain `e = erf(x)` where it is smooth;
/// `y` is an independent Gaussian, `erfinv(2 u2 - 1)`.
fn beckmann_slope_11(cos_i: f32, (u1, u2): (f32, f32)) -> (f32, f32) {
    if cos_i > 0.9999 {
        // straight on, the visible normals are the normals: a Gaussian of slopes
        let r = (-(1.0 - u1).max(1e-12).ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        return (r * c, r * s);
    }
    let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
    let tan_i = sin_i / cos_i;
    let cot_i = 1.0 / tan_i;
    let inv_sqrt_pi = 1.0 / PI.sqrt();
    // the bracket [-1, erf(cot_i)]: slopes steeper than cot_i face away
    let (mut lo, mut hi) = (-1.0f32, erf(cot_i));
    let target = u1.max(1e-6);
    let k = 1.0 / (1.0 + hi + inv_sqrt_pi * tan_i * (-cot_i * cot_i).exp());
    // a first guess close to the answer (a fit of the inverse in theta_i)
    let theta = cos_i.acos();
    let fit = 1.0 + theta * (-0.876 + theta * (0.4265 - 0.0594 * theta));
    let mut e = hi - (1.0 + hi) * (1.0 - target).powf(fit);
    for _ in 0..10 {
        if !(e >= lo && e <= hi) {
            e = 0.5 * (lo + hi);
        }
        let x = erfinv(e);
        let value = k * (1.0 + e + inv_sqrt_pi * tan_i * (-x * x).exp()) - target;
        if value.abs() < 1e-5 {
            break;
        }
        if value > 0.0 {
            hi = e;
        } else {
            lo = e;
        }
        // dC/de = k (1 - x tan_i)
        let derivative = k * (1.0 - x * tan_i);
        e -= value / derivative;
    }
    (erfinv(e), erfinv(2.0 * u2.max(1e-6) - 1.0))
}

/// The error function, by Abramowitz and Stegun's 7.1.26 (error below 1.5e-7).
pub fn erf(x: f32) -> f32 {
    let s = x.signum();
    let x = x.abs() as f64;
    let t = 1.0 / (1.0 + 0.3275911 * x);
    let poly = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    s * (1.0 - poly * (-x * x).exp()) as f32
}

/// The inverse error function on (-1, 1), by Giles' single-precision polynomials (2010).
pub fn erfinv(x: f32) -> f32 {
    let x = x.clamp(-1.0 + 1e-7, 1.0 - 1e-7);
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_4e-8;
        for c in [
            3.432_739_4e-7,
            -3.523_387_7e-6,
            -4.391_506_5e-6,
            2.185_808_7e-4,
            -1.253_725e-3,
            -4.177_681_6e-3,
            2.466_407_3e-1,
            1.501_409_4,
        ] {
            p = c + p * w;
        }
        p
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -2.002_142_6e-4;
        for c in [
            1.009_505_6e-4,
            1.349_343_2e-3,
            -3.673_428_4e-3,
            5.739_507_7e-3,
            -7.622_461e-3,
            9.438_870_5e-3,
            1.001_674,
            2.832_976_8,
        ] {
            p = c + p * w;
        }
        p
    };
    p * x
}

/// The microfacet reflection lobe `f = D(h) G(o, i) F / (4 o.z i.z)` without its Fresnel factor,
/// and the pdf of drawing `i` by reflecting `o` about a normal drawn by
/// [`Microfacet::sample_normal`]: `pdf_normal(h) / (4 o.h)` (the Jacobian of the reflection).
/// `None` unless both directions are above the surface.
pub fn reflection(ggx: &Microfacet, o: Vec3, i: Vec3) -> Option<(f32, f32, Vec3)> {
    if o.z <= 0.0 || i.z <= 0.0 {
        return None;
    }
    let h = (o + i).normalize_or_zero();
    if h == Vec3::ZERO || h.z <= 0.0 {
        return None;
    }
    let oh = o.dot(h);
    if oh <= 0.0 {
        return None;
    }
    let f = ggx.d(h) * ggx.g(o, i) / (4.0 * o.z * i.z);
    let pdf = ggx.pdf_normal(o, h) / (4.0 * oh);
    Some((f, pdf, h))
}

/// Reflects local `o` about `h`.
#[inline]
pub fn reflect_local(o: Vec3, h: Vec3) -> Vec3 {
    h * (2.0 * o.dot(h)) - o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `int f(h) dw` over the upper hemisphere by the midpoint rule on an `nt x np` grid of
    /// theta and phi.
    fn over_hemisphere(nt: u32, np: u32, f: impl Fn(Vec3) -> f32) -> f64 {
        let mut sum = 0.0f64;
        for a in 0..nt {
            let theta = (a as f32 + 0.5) / nt as f32 * PI / 2.0;
            for b in 0..np {
                let phi = (b as f32 + 0.5) / np as f32 * 2.0 * PI;
                let h = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let dw = theta.sin() * (PI / 2.0 / nt as f32) * (2.0 * PI / np as f32);
                sum += (f(h) * dw) as f64;
            }
        }
        sum
    }

    #[test]
    fn ggx_distribution_is_normalised() {
        // the projected distribution integrates to 1: int D(h) cos(theta_h) dw = 1
        for alpha in [0.05f32, 0.2, 0.6, 1.0] {
            let g = Microfacet::new(alpha);
            let nt = 4000;
            let mut sum = 0.0f64;
            for i in 0..nt {
                let theta = (i as f32 + 0.5) / nt as f32 * PI / 2.0;
                let h = Vec3::new(theta.sin(), 0.0, theta.cos());
                let dw = theta.sin() * (PI / 2.0 / nt as f32) * 2.0 * PI;
                sum += (g.d(h) * h.z * dw) as f64;
            }
            assert!((sum - 1.0).abs() < 0.01, "alpha {alpha}: {sum}");
        }
        // anisotropic: over theta and phi
        for (ax, ay) in [(0.1f32, 0.4f32), (0.5, 0.05)] {
            let g = Microfacet::anisotropic(ax, ay);
            let sum = over_hemisphere(1000, 400, |h| g.d(h) * h.z);
            assert!((sum - 1.0).abs() < 0.01, "alpha {ax} {ay}: {sum}");
        }
    }

    #[test]
    fn visible_normals_integrate_to_one() {
        // int D_o(h) dw_h = 1 for any o: the projected area of the visible microfacets is o.z
        for g in [
            Microfacet::new(0.1),
            Microfacet::new(0.5),
            Microfacet::anisotropic(0.1, 0.5),
            Microfacet::anisotropic(0.6, 0.2),
        ] {
            let o = Vec3::new(0.6, 0.0, 0.8);
            let sum = over_hemisphere(400, 200, |h| g.pdf_normal(o, h));
            assert!((sum - 1.0).abs() < 0.01, "{g:?}: {sum}");
        }
    }

    #[test]
    fn beckmann_is_normalised_and_drawn_as_its_pdf_says() {
        for (ax, ay) in [(0.1f32, 0.1f32), (0.5, 0.5), (0.2, 0.6)] {
            let b = Microfacet::anisotropic(ax, ay).with_kind(Distribution::Beckmann);
            let sum = over_hemisphere(2000, 400, |h| b.d(h) * h.z);
            assert!((sum - 1.0).abs() < 0.01, "alpha {ax} {ay}: {sum}");
            // the draws' histogram over four bins of theta and four of phi against the pdf's
            // integral over each bin
            let o = Vec3::new(0.3, 0.2, 0.9).normalize();
            let n = 200_000;
            let mut hist = [[0u32; 4]; 4];
            let bins = |h: Vec3| {
                let t = ((h.z.acos() / (PI / 2.0)).powf(0.5) * 4.0).min(3.999) as usize;
                let p = ((h.y.atan2(h.x) + PI) / (2.0 * PI) * 4.0).min(3.999) as usize;
                (t, p)
            };
            for k in 0..n {
                let k = k as u32;
                let u = |d| crate::sampler::uniform(7, k, 0, 0, d);
                let h = b.sample_normal(o, (u(0), u(1)));
                let (t, p) = bins(h);
                hist[t][p] += 1;
            }
            let mut want = [[0f64; 4]; 4];
            let (nt, np) = (800u32, 400u32);
            for a in 0..nt {
                let theta = (a as f32 + 0.5) / nt as f32 * PI / 2.0;
                for c in 0..np {
                    let phi = (c as f32 + 0.5) / np as f32 * 2.0 * PI - PI;
                    let h = Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    );
                    let dw = theta.sin() * (PI / 2.0 / nt as f32) * (2.0 * PI / np as f32);
                    let (t, p) = bins(h);
                    want[t][p] += (b.pdf_normal(o, h) * dw) as f64;
                }
            }
            for t in 0..4 {
                for p in 0..4 {
                    let got = hist[t][p] as f64 / n as f64;
                    let w = want[t][p];
                    // four standard deviations of a binomial count, and the grid's error
                    let tol = 4.0 * (w * (1.0 - w) / n as f64).sqrt() + 2e-3;
                    assert!((got - w).abs() < tol, "{ax} {ay} bin {t} {p}: {got} vs {w}");
                }
            }
        }
    }

    #[test]
    fn erf_and_its_inverse_give_known_values() {
        for (x, e) in [
            (0.0f32, 0.0f32),
            (0.5, 0.520_499_9),
            (1.0, 0.842_700_8),
            (2.0, 0.995_322_3),
        ] {
            assert!((erf(x) - e).abs() < 2e-6, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + e).abs() < 2e-6);
            if x > 0.0 {
                assert!(
                    (erfinv(e) - x).abs() < 2e-3 * x,
                    "erfinv({e}) = {}",
                    erfinv(e)
                );
            }
        }
        // Smith's exact Beckmann G1 beside Walter's fit, within the fit's accuracy
        let b = Microfacet::new(0.4).with_kind(Distribution::Beckmann);
        for t in [0.3f32, 1.0, 2.0, 4.0] {
            let w = Vec3::new(t, 0.0, 1.0).normalize();
            let exact = beckmann_g1_exact(b.a_tan(w));
            assert!((exact - b.g1(w)).abs() < 5e-3, "{t}: {exact} {}", b.g1(w));
        }
    }

    #[test]
    fn beckmann_masking_follows_walters_fit() {
        let b = Microfacet::new(0.5).with_kind(Distribution::Beckmann);
        // straight up nothing is masked; b = 1 / (a tan) = 1.6 is where the fit reaches 1
        assert_eq!(b.g1(Vec3::Z), 1.0);
        let tan = 1.0 / (1.6 * 0.5);
        let w = Vec3::new(tan, 0.0, 1.0).normalize();
        assert!((b.g1(w) - 1.0).abs() < 2e-3, "{}", b.g1(w));
        // at b = 0.5: (3.535 * 0.5 + 2.181 * 0.25) / (1 + 2.276 * 0.5 + 2.577 * 0.25)
        let w = Vec3::new(4.0, 0.0, 1.0).normalize();
        let want = (3.535 * 0.5 + 2.181 * 0.25) / (1.0 + 2.276 * 0.5 + 2.577 * 0.25);
        assert!((b.g1(w) - want).abs() < 1e-5);
    }
}
