//! Any implicit surface `F(x, y, z) = 0` typed as an expression, the lecture's general method:
//! put the ray `S + c t` in for `(x, y, z)`, and "now it's just root finding": the first `t`
//! where `F(S + c t)` crosses zero.
//!
//! The root finder must not miss a thin feature (a ray that crosses a shell a hair thick) nor
//! report a farther root before a nearer one, whatever `F` is. Sampling `F` along the ray
//! cannot promise either. Interval arithmetic can: evaluated over the box that a stretch
//! `[a, b]` of the ray sweeps, the expression gives an interval holding every value `F` takes
//! there ([`crate::expr::Interval`]); if it does not hold 0, no root is in `[a, b]`, guaranteed.
//! So the finder bisects `t`, nearer half first, throwing away each half whose enclosure
//! excludes 0, down to stretches shorter than a resolution (a millionth of the box's diagonal);
//! the first such stretch whose ends' values differ in sign holds the first crossing, where
//! the chord between them crosses zero. The normal is the gradient of `F`,
//! by automatic differentiation ([`crate::expr::Dual`]), not finite differences.

use super::{Candidate, LocalHit};
use crate::expr::{Dual, Expr, Interval};
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};
use std::collections::BTreeMap;
use std::sync::Arc;

/// An implicit surface `F(x, y, z) = 0` inside a box.
#[derive(Clone, Debug, PartialEq)]
pub struct Implicit {
    /// The expression of `F`, as written.
    pub source: String,
    /// The named constants it uses.
    pub params: BTreeMap<String, f64>,
    /// The box the surface is looked for in.
    pub min: Vec3,
    /// Its other corner.
    pub max: Vec3,
    /// For a signed distance function: the bound `L` on `|grad f|`, so that no surface is
    /// nearer than `f / L` and sphere tracing can step that far; `None`: interval bisection.
    pub lipschitz: Option<f64>,
    f: Arc<Expr>,
}

/// Most steps of sphere tracing one ray may take (a ray grazing a surface creeps along it).
pub const MAX_STEPS: u32 = 1024;

/// Most interval evaluations one ray may take: an expression that oscillates without end (a
/// `sin` of a huge frequency) stops there, a miss, rather than stalling the render.
pub const MAX_EVALUATIONS: u32 = 1 << 16;

impl Implicit {
    /// The surface of `source` (with `params`) in the box `[min, max]`; the expression's error,
    /// with its column, if it does not parse.
    pub fn new(
        source: &str,
        params: BTreeMap<String, f64>,
        min: Vec3,
        max: Vec3,
    ) -> Result<Implicit, crate::expr::ExprError> {
        let f = Expr::parse(source, &params)?;
        Ok(Implicit {
            source: source.to_string(),
            params,
            min,
            max,
            lipschitz: None,
            f: Arc::new(f),
        })
    }

    /// The same surface read as a signed distance function with `|grad f| <= lipschitz`, found
    /// by sphere tracing (Hart 1996): from the ray's entry to the box, step `t` forward by
    /// `|f| / L`, which no surface is nearer than, until `|f|` is within a hundred-thousandth of
    /// the box's diagonal. The bound is checked: `|grad f|` (by automatic differentiation) at
    /// 4096 points spread over the box must not exceed it, or sphere tracing could step through
    /// the surface; the error names the point and the gradient found.
    pub fn sphere_traced(mut self, lipschitz: f64) -> Result<Implicit, String> {
        if !(lipschitz > 0.0 && lipschitz.is_finite()) {
            return Err(format!("lipschitz {lipschitz}: must be above 0"));
        }
        // a jittered 16^3 grid over the box (the same points every time)
        let (lo, hi) = (self.min.to_array(), self.max.to_array());
        let mut worst = (0.0f64, [0.0f64; 3]);
        for i in 0..4096u32 {
            let jitter = |k: u32| {
                let v = (i.wrapping_mul(0x9e37_79b9) ^ k.wrapping_mul(0x85eb_ca6b))
                    .rotate_left(k * 7 + 3);
                ((v >> 8) as f64 + 0.5) / (1u32 << 24) as f64
            };
            let c = [0usize, 1, 2].map(|k| {
                let u = ((i >> (4 * k)) & 15) as f64 + jitter(k as u32 + 1);
                lo[k] as f64 + (hi[k] - lo[k]) as f64 * (u / 16.0).min(1.0)
            });
            let g = self
                .f
                .eval(Dual::var(c[0], 0), Dual::var(c[1], 1), Dual::var(c[2], 2))
                .d;
            let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            if n.is_finite() && n > worst.0 {
                worst = (n, c);
            }
        }
        if worst.0 > lipschitz * (1.0 + 1e-6) {
            return Err(format!(
                "f is not a distance bound of lipschitz {lipschitz}: its gradient is {:.4} at {:?}, so sphere tracing could step through the surface (give lipschitz {:.4} or more, or use [[implicit]])",
                worst.0,
                worst.1.map(|v| (v * 1e4).round() / 1e4),
                worst.0 * 1.001
            ));
        }
        self.lipschitz = Some(lipschitz);
        Ok(self)
    }

    /// `F` at a point.
    pub fn value(&self, p: [f64; 3]) -> f64 {
        self.f.eval(p[0], p[1], p[2])
    }

    /// The first `t` in `(0, t_max)` where `F(S + c t)` changes sign.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let o = ray.o.to_array().map(|v| v as f64);
        let d = ray.d.to_array().map(|v| v as f64);
        let (lo, hi) = (self.min.to_array(), self.max.to_array());
        // the stretch of the ray inside the box (slabs)
        let (mut t0, mut t1) = (0.0f64, t_max as f64);
        for k in 0..3 {
            if d[k] == 0.0 {
                if o[k] < lo[k] as f64 || o[k] > hi[k] as f64 {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo[k] as f64 - o[k]) / d[k], (hi[k] as f64 - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if !(t0 < t1) {
            return None;
        }
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let at = |t: f64| {
            self.f
                .eval(o[0] + d[0] * t, o[1] + d[1] * t, o[2] + d[2] * t)
        };
        if let Some(lip) = self.lipschitz {
            return self.sphere_trace(&at, t0, t1, lip * len, t_max);
        }
        let resolution = 1e-6 * (self.max - self.min).length() as f64 / len;
        // the box a stretch [a, b] of the ray sweeps, one interval a coordinate
        let swept = |a: f64, b: f64, k: usize| {
            let (p, q) = (o[k] + d[k] * a, o[k] + d[k] * b);
            Interval::new(p.min(q).next_down(), p.max(q).next_up())
        };
        let mut stack = [(0.0f64, 0.0f64); 96];
        stack[0] = (t0, t1);
        let mut n = 1;
        let mut evaluations = 0u32;
        while n > 0 {
            n -= 1;
            let (a, b) = stack[n];
            evaluations += 1;
            if evaluations > MAX_EVALUATIONS {
                return None;
            }
            if !self
                .f
                .eval(swept(a, b, 0), swept(a, b, 1), swept(a, b, 2))
                .contains_zero()
            {
                continue;
            }
            if b - a <= resolution || n + 2 > stack.len() {
                // a crossing here (a touch without one, a double root, is not a hit)
                let (fa, fb) = (at(a), at(b));
                if (fa < 0.0) != (fb < 0.0) && fa.is_finite() && fb.is_finite() {
                    // (the stretch is a millionth of the box: the chord's zero is as good as
                    // the root, well inside the offset a ray leaving the surface starts at)
                    let t = (a + (b - a) * (fa / (fa - fb)).clamp(0.0, 1.0)) as f32;
                    if t > 0.0 && t < t_max {
                        return Some(Candidate::at(t));
                    }
                }
                continue;
            }
            let m = 0.5 * (a + b);
            // the nearer half on top
            stack[n] = (m, b);
            stack[n + 1] = (a, m);
            n += 2;
        }
        None
    }

    /// Sphere tracing from `t0` to `t1`: `f` along the ray is `at`, and changes by at most
    /// `speed` a unit of `t`. On the side the ray starts on, each step of `|f| / speed` cannot
    /// reach the surface; within the tolerance of it, the ray has arrived.
    fn sphere_trace(
        &self,
        at: &impl Fn(f64) -> f64,
        t0: f64,
        t1: f64,
        speed: f64,
        t_max: f32,
    ) -> Option<Candidate> {
        let eps = 1e-5 * (self.max - self.min).length() as f64;
        let mut t = t0;
        let side = if at(t) < 0.0 { -1.0 } else { 1.0 };
        for _ in 0..MAX_STEPS {
            let v = side * at(t);
            if !v.is_finite() {
                return None;
            }
            if v < eps {
                let t = t as f32;
                return (t > 0.0 && t < t_max).then(|| Candidate::at(t));
            }
            t += v / speed;
            if t > t1 {
                return None;
            }
        }
        None
    }

    /// The normal is `grad F / |grad F|` (toward growing `F`: out of the solid `F < 0`), by
    /// automatic differentiation; uv are the hit's `x` and `z` across the box.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let q = p.to_array().map(|v| v as f64);
        let g = self
            .f
            .eval(Dual::var(q[0], 0), Dual::var(q[1], 1), Dual::var(q[2], 2))
            .d;
        let n = Vec3::new(g[0] as f32, g[1] as f32, g[2] as f32);
        let n = if n.length_squared() > 0.0 && n.is_finite() {
            n.normalize()
        } else {
            -ray.d.normalize()
        };
        let e = (self.max - self.min).max(Vec3::splat(f32::MIN_POSITIVE));
        let uv = Vec2::new((p.x - self.min.x) / e.x, (p.z - self.min.z) / e.z);
        LocalHit::flat(c.t, p, n, uv).with_dpdu(orthonormal_basis(n).0)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// The box.
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::{Plane, Sphere};

    fn implicit(src: &str, r: f32) -> Implicit {
        Implicit::new(src, BTreeMap::new(), Vec3::splat(-r), Vec3::splat(r)).unwrap()
    }

    use crate::shape::test_util::uniform as rng;

    fn random_ray(s: &mut u64) -> Ray {
        let o = Vec3::new(rng(s), rng(s), rng(s)) * 6.0 - Vec3::splat(3.0);
        let to = Vec3::new(rng(s), rng(s), rng(s)) * 2.0 - Vec3::splat(1.0);
        Ray::new(o, (to - o).normalize())
    }

    #[test]
    fn the_implicit_sphere_and_plane_are_the_analytic_ones() {
        let cases: [(Implicit, crate::shape::Shape); 2] = [
            (
                implicit("x^2 + y^2 + z^2 - 1", 2.0),
                crate::shape::Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)),
            ),
            (
                implicit("0.3*x + 0.5*y - 0.2*z - 0.1", 4.0),
                crate::shape::Shape::Plane(Plane::new(
                    Vec3::new(0.0, 0.2, 0.0),
                    Vec3::new(0.3, 0.5, -0.2).normalize(),
                )),
            ),
        ];
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for (imp, shape) in &cases {
            let mut hits = 0;
            for _ in 0..2000 {
                let r = random_ray(&mut s);
                let a = shape.intersect(&r, f32::INFINITY);
                let b = imp.intersect(&r, f32::INFINITY);
                match (a, b) {
                    (Some(a), Some(b)) => {
                        assert!((a.t - b.t).abs() < 1e-4, "{r:?}: {} vs {}", b.t, a.t);
                        // the plane's normal may face either way: the gradient's is +grad
                        assert!(a.ng.dot(b.ng).abs() > 0.99999, "{:?} vs {:?}", b.ng, a.ng);
                        hits += 1;
                    }
                    (None, None) => {}
                    // the plane leaves the implicit one's box: hits outside it are not its
                    (Some(a), None) if !(a.p.cmpge(imp.min).all() && a.p.cmple(imp.max).all()) => {}
                    (a, b) => panic!("{r:?}: {b:?} vs {a:?}"),
                }
            }
            assert!(hits > 300, "{hits}");
        }
    }

    #[test]
    fn a_thin_shell_is_never_missed() {
        // the shell |x^2 + y^2 + z^2 - 1| < 1e-3 (about 5e-4 thick): every ray that crosses the
        // unit sphere meets the shell's outer face first, within its thickness of the sphere
        let shell = implicit("abs(x^2 + y^2 + z^2 - 1) - 1e-3", 2.0);
        let sphere = Sphere::new(Vec3::ZERO, 1.0);
        let mut s = 0x5151_5151_1234_5678u64;
        let mut crossed = 0;
        for _ in 0..3000 {
            let r = random_ray(&mut s);
            let Some(h) = sphere.intersect(&r, f32::INFINITY) else {
                continue;
            };
            let got = shell
                .intersect(&r, f32::INFINITY)
                .unwrap_or_else(|| panic!("missed the shell: {r:?}"));
            assert!(
                got.t <= h.t + 1e-5 && got.t > h.t - 0.05,
                "{r:?}: {} against the sphere's {}",
                got.t,
                h.t
            );
            crossed += 1;
        }
        assert!(crossed > 500, "{crossed}");
    }

    #[test]
    fn sphere_tracing_a_distance_finds_the_analytic_sphere_and_the_bound_is_checked() {
        let sdf = |src: &str, l: f64| implicit(src, 2.0).sphere_traced(l);
        let ball = sdf("length(x, y, z) - 1", 1.0).unwrap();
        let sphere = Sphere::new(Vec3::ZERO, 1.0);
        let mut s = 0x7777_1234_abcd_0001u64;
        let mut hits = 0;
        for _ in 0..2000 {
            let r = random_ray(&mut s);
            match (
                sphere.intersect(&r, f32::INFINITY),
                ball.intersect(&r, f32::INFINITY),
            ) {
                (Some(a), Some(b)) => {
                    // it stops before the surface, within a hundred-thousandth of the box's
                    // diagonal (7e-5) of it
                    assert!(b.t <= a.t + 1e-5, "{r:?}: {} vs {}", b.t, a.t);
                    assert!((b.p.length() - 1.0).abs() < 1e-4, "{r:?}: {b:?}");
                    assert!(a.ng.dot(b.ng) > 0.999, "{:?} vs {:?}", b.ng, a.ng);
                    hits += 1;
                }
                (None, None) => {}
                // grazing rays: sphere tracing stops within its tolerance of a surface it
                // passes
                (None, Some(b)) => {
                    assert!((b.p.length() - 1.0).abs() < 1e-3, "{r:?}: {b:?}");
                }
                (a, b) => panic!("{r:?}: {b:?} vs {a:?}"),
            }
        }
        assert!(hits > 300, "{hits}");
        // a smooth union of two balls: between them, the seam is filled in
        let pair = sdf(
            "smin(length(x - 0.6, y, z) - 0.5, length(x + 0.6, y, z) - 0.5, 0.5)",
            1.0,
        )
        .unwrap();
        let down = Ray::new(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y);
        let h = pair.intersect(&down, f32::INFINITY).unwrap();
        assert!(h.p.y > 0.05 && h.p.y < 0.5, "{h:?}");
        // twice a distance is not a distance bound of 1: an error naming the gradient found
        let e = sdf("2*(length(x, y, z) - 1)", 1.0).unwrap_err();
        assert!(e.contains("its gradient is 2.0000"), "{e}");
        assert!(sdf("2*(length(x, y, z) - 1)", 2.0).is_ok());
    }

    #[test]
    fn the_named_distances_sphere_traced_are_the_analytic_box_torus_and_cylinder() {
        use crate::shape::{Cuboid, Cylinder, Shape, Torus};
        let cases = [
            (
                "sdbox(x - 0.1, y, z, 0.8, 0.5, 0.6)",
                Shape::Cuboid(Cuboid::new(
                    Vec3::new(-0.7, -0.5, -0.6),
                    Vec3::new(0.9, 0.5, 0.6),
                )),
            ),
            (
                "sdtorus(x, y, z, 1, 0.4)",
                Shape::Torus(Torus::new(Vec3::ZERO, Vec3::Y, 1.0, 0.4)),
            ),
            (
                "sdcylinder(x, y, z, 0.7, 0.9)",
                Shape::Cylinder(Cylinder::new(
                    Vec3::new(0.0, -0.9, 0.0),
                    Vec3::new(0.0, 0.9, 0.0),
                    0.7,
                    true,
                )),
            ),
        ];
        let mut s = 0x2468_ace0_1357_9bdfu64;
        for (src, shape) in &cases {
            // exact distances: the bound of 1 holds (checked when made)
            let sdf = implicit(src, 2.0).sphere_traced(1.0).unwrap();
            let mut hits = 0;
            for _ in 0..1500 {
                let r = random_ray(&mut s);
                match (
                    shape.intersect(&r, f32::INFINITY),
                    sdf.intersect(&r, f32::INFINITY),
                ) {
                    (Some(a), Some(b)) => {
                        // it stops short, within its tolerance (7e-5) of the surface: as far
                        // before the hit as that over the cosine of incidence
                        let short = (a.t - b.t) * r.d.dot(a.ng).abs();
                        assert!(
                            b.t <= a.t + 1e-5 && short < 1e-4,
                            "{src} {r:?}: {} vs {}",
                            b.t,
                            a.t
                        );
                        // the same normal, but where an edge is within the tolerance
                        let edge = a.ng.dot(b.ng) < 0.999;
                        assert!(!edge || (a.t - b.t).abs() < 2e-3, "{src} {r:?}: {b:?}");
                        hits += 1;
                    }
                    (None, None) => {}
                    // grazing an edge or the silhouette: stops within its tolerance of it
                    (None, Some(b)) => {
                        assert!(
                            sdf.value(b.p.to_array().map(|v| v as f64)).abs() < 1e-3,
                            "{src} {r:?}"
                        );
                    }
                    (a, b) => panic!("{src} {r:?}: {b:?} vs {a:?}"),
                }
            }
            assert!(hits > 300, "{src}: {hits}");
        }
    }

    #[test]
    fn the_first_root_of_several_and_none_outside_the_box() {
        // two spheres along x: the nearer is found though the farther is larger
        let two = implicit(
            "min((x + 1)^2 + y^2 + z^2 - 0.25, (x - 1.5)^2 + y^2 + z^2 - 0.8)",
            3.0,
        );
        let r = Ray::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X);
        let h = two.intersect(&r, f32::INFINITY).unwrap();
        assert!((h.t - 1.5).abs() < 1e-5, "{}", h.t);
        assert!((h.ng - -Vec3::X).length() < 1e-5);
        // t_max short of it: none; a box that leaves it out: none
        assert!(two.intersect(&r, 1.4).is_none());
        let clipped = Implicit::new(
            "x^2 + y^2 + z^2 - 1",
            BTreeMap::new(),
            Vec3::splat(2.0),
            Vec3::splat(3.0),
        )
        .unwrap();
        assert!(clipped.intersect(&r, f32::INFINITY).is_none());
    }
}
