//! Disk (or annulus): the plane `n . (x - c) = 0`, kept where `inner <= |x - c| <= radius`.

use super::{plane_t, Candidate, LocalHit};
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};
use std::f32::consts::PI;

/// A disk (or an annulus) in a plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Disk {
    /// Centre.
    pub center: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    /// Outer radius.
    pub radius: f32,
    /// Radius of the hole (0 for none).
    pub inner_radius: f32,
    tangent: Vec3,
    bitangent: Vec3,
}

impl Disk {
    /// The disk at `center` facing `normal` (normalised here).
    pub fn new(center: Vec3, normal: Vec3, radius: f32, inner_radius: f32) -> Disk {
        let normal = normal.normalize();
        let (tangent, bitangent) = orthonormal_basis(normal);
        Disk {
            center,
            normal,
            radius,
            inner_radius,
            tangent,
            bitangent,
        }
    }

    /// Ray-plane `t`, then a distance test in the plane. uv = (r / radius, angle / 2 pi).
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let t = plane_t(ray, self.normal, self.normal.dot(self.center), t_max)?;
        let q = ray.at(t) - self.center;
        let (x, y) = (q.dot(self.tangent), q.dot(self.bitangent));
        let r2 = x * x + y * y;
        if r2 > self.radius * self.radius || r2 < self.inner_radius * self.inner_radius {
            return None;
        }
        Some(Candidate {
            t,
            u: x,
            v: y,
            part: 0,
        })
    }

    /// The surface at a hit: the plane's normal, `uv = (r / radius, angle / 360)`.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let (x, y) = (c.u, c.v);
        let uv = Vec2::new(
            (x * x + y * y).sqrt() / self.radius,
            0.5 + y.atan2(x) / (2.0 * PI),
        );
        LocalHit::flat(c.t, ray.at(c.t), self.normal, uv)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the disk.
    pub fn bounds(&self) -> Aabb {
        // extent along each axis of a circle of radius r with normal n: r sqrt(1 - n_i^2)
        let e = (Vec3::ONE - self.normal * self.normal)
            .max(Vec3::ZERO)
            .powf(0.5)
            * self.radius;
        Aabb {
            min: self.center - e,
            max: self.center + e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    #[test]
    fn inside_outside_and_hole() {
        let d = Disk::new(Vec3::ZERO, Vec3::Z, 1.0, 0.25);
        let r = ray([0.5, 0.0, 2.0], [0.0, 0.0, -1.0]);
        let h = d.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.uv.x - 0.5).abs() < 1e-6);
        assert!(d
            .intersect(&ray([1.1, 0.0, 2.0], [0.0, 0.0, -1.0]), f32::INFINITY)
            .is_none());
        assert!(d
            .intersect(&ray([0.1, 0.0, 2.0], [0.0, 0.0, -1.0]), f32::INFINITY)
            .is_none());
        assert!(d
            .intersect(&ray([0.5, 0.0, 2.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_none());
    }

    #[test]
    fn bounds_hold_the_rim() {
        let d = Disk::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), 2.0, 0.0);
        let b = d.bounds();
        let (t, bt) = orthonormal_basis(d.normal);
        for k in 0..64 {
            let a = k as f32 / 64.0 * 2.0 * PI;
            let p = (t * a.cos() + bt * a.sin()) * 2.0;
            assert!(p.cmpge(b.min - 1e-5).all() && p.cmple(b.max + 1e-5).all());
        }
    }
}
