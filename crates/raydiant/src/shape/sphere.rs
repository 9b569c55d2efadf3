//! Sphere: the lecture's implicit surface `|p - p_c|^2 = r^2`.

use super::{nearest_root, solve_quadratic, Candidate, LocalHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};
use std::f32::consts::PI;

/// A sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius.
    pub radius: f32,
}

impl Sphere {
    /// The sphere of `radius` around `center`.
    pub fn new(center: Vec3, radius: f32) -> Sphere {
        Sphere { center, radius }
    }

    /// Substituting the ray `S + c t` gives the lecture's quadratic in `t`:
    /// `t^2 |c|^2 + 2 t c.(S - p_c) + (|S - p_c|^2 - r^2) = 0`, so with `f = S - p_c`,
    /// `a = c.c`, half-`b = c.f` and `cc = f.f - r^2`. Its discriminant `b^2 - a cc` is computed as
    /// `a (r^2 - |f - (b/a) c|^2)` (the same value, since `|f - (b/a) c|^2 = f.f - b^2/a`), which does
    /// not cancel catastrophically for a small sphere far away (Ray Tracing Gems, ch. 7).
    /// The stable solver then gives both roots accurately ([`Sphere::roots`]); the nearest
    /// positive one is the hit.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let t = nearest_root(self.roots(ray)?, t_max)?;
        Some(Candidate::at(t))
    }

    /// The lecture's quadratic's two roots `t0 <= t1` along the ray's whole line (where it
    /// enters and leaves the ball: a CSG node needs both), or `None` for a miss.
    #[inline]
    pub fn roots(&self, ray: &Ray) -> Option<(f32, f32)> {
        let f = ray.o - self.center;
        let a = ray.d.dot(ray.d);
        let b = ray.d.dot(f);
        let cc = f.dot(f) - self.radius * self.radius;
        let l = f - ray.d * (b / a);
        let disc = a * (self.radius * self.radius - l.dot(l));
        solve_quadratic(a, b, cc, disc)
    }

    /// The normal is `(p - p_c) / r`; uv are longitude and colatitude, with +y as the pole.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        self.surface_with(ray, c, true)
    }

    /// [`Sphere::surface`], with the uv zero unless `uv`.
    #[inline]
    pub fn surface_with(&self, ray: &Ray, c: &Candidate, uv: bool) -> LocalHit {
        let t = c.t;
        let p = ray.at(t);
        let n = (p - self.center) / self.radius;
        let n = n.normalize();
        let uv = if uv {
            let u = 0.5 + n.z.atan2(n.x) / (2.0 * PI);
            let v = n.y.clamp(-1.0, 1.0).acos() / PI;
            Vec2::new(u, v)
        } else {
            Vec2::ZERO
        };
        // u = 1/2 + atan2(z, x) / 2 pi grows along (-z, 0, x)
        LocalHit::flat(t, p, n, uv).with_dpdu(Vec3::new(-n.z, 0.0, n.x))
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the sphere.
    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: self.center - Vec3::splat(self.radius),
            max: self.center + Vec3::splat(self.radius),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    fn unit() -> Sphere {
        Sphere::new(Vec3::ZERO, 1.0)
    }

    #[test]
    fn hit_from_outside() {
        let r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        let h = unit().intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.t - 4.0).abs() < 1e-5);
        assert!(close(h.ng, -Vec3::Z, 1e-5));
    }

    #[test]
    fn miss_and_behind_and_t_max() {
        assert!(unit()
            .intersect(&ray([0.0, 2.0, -5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_none());
        assert!(unit()
            .intersect(&ray([0.0, 0.0, -5.0], [0.0, 0.0, -1.0]), f32::INFINITY)
            .is_none());
        assert!(unit()
            .intersect(&ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), 3.9)
            .is_none());
    }

    #[test]
    fn from_inside_hits_the_far_side() {
        let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let h = unit().intersect(&r, f32::INFINITY).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!(close(h.ng, Vec3::X, 1e-6), "outward normal");
    }

    #[test]
    fn tangent_ray_grazes() {
        let s = unit();
        let h = s.intersect(
            &ray([-5.0, 1.0 - 1e-3, 0.0], [1.0, 0.0, 0.0]),
            f32::INFINITY,
        );
        assert!(h.is_some());
        assert!(s
            .intersect(
                &ray([-5.0, 1.0 + 1e-3, 0.0], [1.0, 0.0, 0.0]),
                f32::INFINITY
            )
            .is_none());
    }

    #[test]
    fn small_far_sphere_is_accurate() {
        let s = Sphere::new(Vec3::new(0.0, 0.0, 1e4), 0.01);
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let h = s
            .intersect(&r, f32::INFINITY)
            .expect("naive discriminant misses this");
        assert!((h.t - (1e4 - 0.01)).abs() < 2e-3, "{}", h.t);
    }
}
