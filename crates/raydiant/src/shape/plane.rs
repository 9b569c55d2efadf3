//! Infinite plane: the lecture's implicit form `n . x + d = 0`, here `n . (x - p0) = 0`.

use super::{plane_t, Candidate, LocalHit};
use crate::math::{orthonormal_basis, Ray, Vec2, Vec3};

/// An infinite plane through a point.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane.
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
    tangent: Vec3,
    bitangent: Vec3,
}

impl Plane {
    /// `normal` need not be unit length; it must not be zero.
    pub fn new(point: Vec3, normal: Vec3) -> Plane {
        let normal = normal.normalize();
        let (tangent, bitangent) = orthonormal_basis(normal);
        Plane {
            point,
            normal,
            tangent,
            bitangent,
        }
    }

    /// `t = n.(p0 - S) / n.c`; uv are the hit's coordinates along two axes in the plane, in scene
    /// units, so a checkerboard of scale 1 has unit squares.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        plane_t(ray, self.normal, self.normal.dot(self.point), t_max).map(Candidate::at)
    }

    /// The surface at a hit: the plane's normal, uv the distances along two axes in it.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let q = p - self.point;
        let uv = Vec2::new(q.dot(self.tangent), q.dot(self.bitangent));
        LocalHit::flat(c.t, p, self.normal, uv).with_dpdu(self.tangent)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    #[test]
    fn hit_miss_parallel_behind() {
        let pl = Plane::new(Vec3::ZERO, Vec3::Y * 3.0);
        let r = ray([1.0, 2.0, 0.0], [0.0, -1.0, 0.0]);
        let h = pl.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.t - 2.0).abs() < 1e-6);
        assert!(pl
            .intersect(&ray([0.0, 2.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_none());
        assert!(pl
            .intersect(&ray([0.0, 2.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY)
            .is_none());
        // from below (the back side) it is hit too, with the same normal
        let h = pl
            .intersect(&ray([0.0, -2.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY)
            .unwrap();
        assert!(close(h.ng, Vec3::Y, 1e-6));
    }

    #[test]
    fn uv_are_distances_in_the_plane() {
        let pl = Plane::new(Vec3::ZERO, Vec3::Y);
        let a = pl
            .intersect(&ray([0.0, 1.0, 0.0], [0.0, -1.0, 0.0]), 9.0)
            .unwrap();
        let b = pl
            .intersect(&ray([3.0, 1.0, 4.0], [0.0, -1.0, 0.0]), 9.0)
            .unwrap();
        assert!(((a.uv - b.uv).length() - 5.0).abs() < 1e-5);
    }
}
