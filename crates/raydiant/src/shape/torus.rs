//! Torus: a circle of radius `r` (the tube) swept around an axis at distance `R` (the major
//! radius), the lecture's implicit-surface method with a quartic instead of a quadratic.
//!
//! In the torus's frame (centre at the origin, the axis along z), a point is on the surface when
//! its distance from the circle of radius `R` in the xy-plane is `r`:
//! `(sqrt(x^2 + y^2) - R)^2 + z^2 = r^2`. Squaring away the root gives the implicit form
//! `F(x, y, z) = (x^2 + y^2 + z^2 + R^2 - r^2)^2 - 4 R^2 (x^2 + y^2) = 0`. Put the ray `S + c t`
//! in for `(x, y, z)`, and with `m = c.c`, `n = S.c`, `k = S.S + R^2 - r^2` the first term is
//! `(m t^2 + 2 n t + k)^2`, the second `4 R^2` times a quadratic in `t`: `F` along the ray is
//! a quartic in `t`, whose smallest positive root is the hit ("now it's just root finding":
//! [`crate::math::poly::roots_in`]).

use super::{Candidate, LocalHit};
use crate::math::poly;
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};
use std::f32::consts::PI;

/// A torus about an axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Torus {
    /// Centre.
    pub center: Vec3,
    /// The axis the tube turns about (unit).
    pub axis: Vec3,
    /// Distance from the centre to the middle of the tube, `R`.
    pub major_radius: f32,
    /// The tube's radius, `r` (less than `R`).
    pub minor_radius: f32,
    ex: Vec3,
    ey: Vec3,
}

impl Torus {
    /// The torus about `axis` (normalised here) through `center`.
    pub fn new(center: Vec3, axis: Vec3, major_radius: f32, minor_radius: f32) -> Torus {
        let axis = axis.normalize();
        let (ex, ey) = orthonormal_basis(axis);
        Torus {
            center,
            axis,
            major_radius,
            minor_radius,
            ex,
            ey,
        }
    }

    /// The ray in the torus's frame, in `f64`.
    fn local(&self, ray: &Ray) -> ([f64; 3], [f64; 3]) {
        let q = ray.o - self.center;
        let o = [q.dot(self.ex), q.dot(self.ey), q.dot(self.axis)].map(|v| v as f64);
        let d = [ray.d.dot(self.ex), ray.d.dot(self.ey), ray.d.dot(self.axis)].map(|v| v as f64);
        (o, d)
    }

    /// The quartic's coefficients (`c[i]` of `t^i`), the ray first moved to start where it
    /// enters the bounding sphere (`t0`), so that the coefficients stay small and the roots
    /// near zero, where `f64` is densest: `F(S + c (t0 + s))` in `s`.
    ///
    /// Expanding `(m s^2 + 2 n s + k)^2 - 4 R^2 ((dx^2 + dy^2) s^2 + 2 (ox dx + oy dy) s +
    /// (ox^2 + oy^2))`: `c4 = m^2`, `c3 = 4 m n`, `c2 = 4 n^2 + 2 m k - 4 R^2 (dx^2 + dy^2)`,
    /// `c1 = 4 n k - 8 R^2 (ox dx + oy dy)`, `c0 = k^2 - 4 R^2 (ox^2 + oy^2)`.
    fn quartic(&self, o: [f64; 3], d: [f64; 3]) -> [f64; 5] {
        let (rr, r) = (self.major_radius as f64, self.minor_radius as f64);
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let (m, n) = (dot(d, d), dot(o, d));
        let k = dot(o, o) + rr * rr - r * r;
        let r4 = 4.0 * rr * rr;
        [
            k * k - r4 * (o[0] * o[0] + o[1] * o[1]),
            4.0 * n * k - 2.0 * r4 * (o[0] * d[0] + o[1] * d[1]),
            4.0 * n * n + 2.0 * m * k - r4 * (d[0] * d[0] + d[1] * d[1]),
            4.0 * m * n,
            m * m,
        ]
    }

    /// The nearest root in `(0, t_max)`: the roots of the quartic where the ray is inside the
    /// bounding sphere of radius `R + r`, from the ray's entry to it.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let (o, d) = self.local(ray);
        let m = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let n = o[0] * d[0] + o[1] * d[1] + o[2] * d[2];
        let big = (self.major_radius + self.minor_radius) as f64 * (1.0 + 1e-6);
        // the bounding sphere |S + c t| = R + r: t = (-n +- sqrt(n^2 - m (S.S - big^2))) / m
        let disc = n * n - m * (o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - big * big);
        if !(disc >= 0.0) || !(m > 0.0) {
            return None;
        }
        let h = disc.sqrt();
        let (enter, leave) = ((-n - h) / m, (-n + h) / m);
        let lo = enter.max(0.0);
        let hi = leave.min(t_max as f64);
        if !(lo < hi) {
            return None;
        }
        let s0 = [o[0] + lo * d[0], o[1] + lo * d[1], o[2] + lo * d[2]];
        let c = self.quartic(s0, d);
        let roots = poly::roots_in(&c, 0.0, hi - lo);
        let t = roots
            .as_slice()
            .iter()
            .map(|&s| (lo + s) as f32)
            .find(|&t| t > 0.0 && t < t_max)?;
        Some(Candidate::at(t))
    }

    /// The normal points from the tube's middle circle to the hit, `(p - R (x, y, 0) /
    /// sqrt(x^2 + y^2)) / r` in the torus's frame (the gradient of `F`, normalised, but without
    /// its cancellation); `u` goes around the axis and `v` around the tube, from the outside.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let q = p - self.center;
        let (x, y, z) = (q.dot(self.ex), q.dot(self.ey), q.dot(self.axis));
        let rho = (x * x + y * y).sqrt();
        let radial = if rho > 0.0 {
            (self.ex * x + self.ey * y) / rho
        } else {
            self.ex
        };
        let ring = self.center + radial * self.major_radius;
        let n = (p - ring).normalize_or(self.axis);
        let u = 0.5 + y.atan2(x) / (2.0 * PI);
        let v = 0.5 + z.atan2(rho - self.major_radius) / (2.0 * PI);
        // u grows along the axis cross the radial direction
        LocalHit::flat(c.t, p, n, Vec2::new(u, v)).with_dpdu(self.axis.cross(radial))
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the torus: the disk of radius `R + r` about the axis, thickened by `r`
    /// along it.
    pub fn bounds(&self) -> Aabb {
        let (rr, r) = (self.major_radius, self.minor_radius);
        // the disk's extent along each world axis: (R + r) sqrt(1 - axis_i^2), plus r |axis_i|
        let disk = (Vec3::ONE - self.axis * self.axis)
            .max(Vec3::ZERO)
            .powf(0.5)
            * (rr + r);
        let e = disk + self.axis.abs() * r;
        Aabb {
            min: self.center - e,
            max: self.center + e,
        }
    }

    /// The area, `4 pi^2 R r` (Pappus: the tube's circumference times the length of its path).
    pub fn area(&self) -> f32 {
        4.0 * PI * PI * self.major_radius * self.minor_radius
    }

    /// The point at angles `phi` (about the axis) and `theta` (about the tube, 0 outermost),
    /// and its outward normal.
    pub fn point(&self, phi: f32, theta: f32) -> (Vec3, Vec3) {
        let radial = self.ex * phi.cos() + self.ey * phi.sin();
        let n = radial * theta.cos() + self.axis * theta.sin();
        (
            self.center + radial * self.major_radius + n * self.minor_radius,
            n,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    fn ring() -> Torus {
        Torus::new(Vec3::ZERO, Vec3::Y, 2.0, 0.5)
    }

    /// The first `t` where `F` changes sign, by a dense march along the ray (and bisection).
    fn brute_force(t: &Torus, ray: &Ray, t_max: f32) -> Option<f32> {
        let f = |s: f64| {
            let (o, d) = t.local(ray);
            let p = [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
            let (rr, r) = (t.major_radius as f64, t.minor_radius as f64);
            let q = ((p[0] * p[0] + p[1] * p[1]).sqrt() - rr).powi(2) + p[2] * p[2];
            q - r * r
        };
        let steps = 200_000;
        let dt = t_max as f64 / steps as f64;
        let mut prev = f(1e-9);
        for i in 1..=steps {
            let s = i as f64 * dt;
            let v = f(s);
            if (v < 0.0) != (prev < 0.0) {
                let (mut a, mut b) = (s - dt, s);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if (f(m) < 0.0) == (prev < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                return Some(a as f32);
            }
            prev = v;
        }
        None
    }

    #[test]
    fn straight_through_the_hole_and_through_the_tube() {
        let t = ring();
        // down the axis: through the hole, no hit
        assert!(t
            .intersect(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none());
        // along x in the plane of the ring: the outer side at x = -2.5 first
        let r = ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let h = t.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!(
            (h.t - 2.5).abs() < 1e-5 && close(h.ng, -Vec3::X, 1e-5),
            "{h:?}"
        );
        // from inside the tube: the inner wall at x = -1.5, normal toward the hole
        let r = ray([-2.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let h = t.intersect(&r, f32::INFINITY).unwrap();
        assert!(
            (h.t - 0.5).abs() < 1e-5 && close(h.ng, Vec3::X, 1e-5),
            "{h:?}"
        );
        // t_max before the surface: no hit
        assert!(t
            .intersect(&ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 2.4)
            .is_none());
    }

    #[test]
    fn random_rays_agree_with_a_dense_search_along_the_ray() {
        let t = Torus::new(
            Vec3::new(0.3, -0.2, 0.1),
            Vec3::new(1.0, 2.0, 0.5),
            1.5,
            0.4,
        );
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut u = || crate::shape::test_util::uniform(&mut s);
        let (mut hits, mut n) = (0, 0);
        while n < 300 {
            // from a point in a box about the torus toward another: many through the tube,
            // some from inside it, some grazing
            let o = Vec3::new(u(), u(), u()) * 8.0 - Vec3::splat(4.0);
            let to = Vec3::new(u(), u(), u()) * 4.0 - Vec3::splat(2.0);
            let r = Ray::new(o, (to - o).normalize());
            let want = brute_force(&t, &r, 12.0);
            let got = t.hit(&r, 12.0).map(|c| c.t);
            match (want, got) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() < 1e-4, "{r:?}: {b} against {a}");
                    let h = t.surface(&r, &Candidate::at(b));
                    check_hit(&r, &h);
                    hits += 1;
                }
                (None, None) => {}
                _ => panic!("{r:?}: {got:?} against {want:?}"),
            }
            n += 1;
        }
        assert!(hits > 100, "{hits}");
    }

    #[test]
    fn grazing_the_tube_hits_inside_its_silhouette_and_misses_outside() {
        // rays along x over the tube's top, at height r - eps and r + eps above the ring's
        // plane: the quartic's two nearest roots nearly meet there
        let t = Torus::new(Vec3::ZERO, Vec3::Z, 2.0, 0.5);
        for eps in [1e-2f32, 1e-3, 1e-4] {
            let inside = Ray::new(Vec3::new(-5.0, 2.0, 0.5 - eps), Vec3::X);
            let outside = Ray::new(Vec3::new(-5.0, 2.0, 0.5 + eps), Vec3::X);
            let h = t
                .intersect(&inside, f32::INFINITY)
                .expect("inside the silhouette");
            check_hit(&inside, &h);
            let ring = (h.p.x * h.p.x + h.p.y * h.p.y).sqrt() - 2.0;
            assert!((ring * ring + h.p.z * h.p.z - 0.25).abs() < 1e-4, "{h:?}");
            assert!(h.p.x < 0.0 && h.p.x > -0.7, "{h:?}");
            assert!(t.intersect(&outside, f32::INFINITY).is_none(), "eps {eps}");
        }
    }

    #[test]
    fn the_box_holds_the_torus_and_the_points_are_on_it() {
        let t = Torus::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 1.0, 1.0), 2.0, 0.5);
        let b = t.bounds();
        for i in 0..64 {
            for j in 0..16 {
                let (p, n) = t.point(i as f32 * 0.1, j as f32 * 0.4);
                assert!(
                    p.cmpge(b.min - Vec3::splat(1e-5)).all()
                        && p.cmple(b.max + Vec3::splat(1e-5)).all()
                );
                // on the surface, the normal outward: a ray from outside along -n hits at p
                let r = Ray::new(p + n * 0.25, -n);
                let h = t.intersect(&r, f32::INFINITY).unwrap();
                assert!(close(h.p, p, 1e-4) && close(h.ng, n, 1e-3), "{h:?} at {p}");
            }
        }
        assert!((t.area() - 4.0 * PI * PI).abs() < 1e-4);
    }
}
