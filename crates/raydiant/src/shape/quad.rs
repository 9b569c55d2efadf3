//! Quad (parallelogram): `corner + a edge_u + b edge_v` for `a, b` in `[0, 1]`.

use super::{plane_t, Candidate, LocalHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// A parallelogram `corner + u edge_u + v edge_v`, `u, v` in `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quad {
    /// One corner.
    pub corner: Vec3,
    /// The first edge.
    pub edge_u: Vec3,
    /// The second edge.
    pub edge_v: Vec3,
    normal: Vec3,
    /// `w = n / |n|^2` with `n = edge_u x edge_v`: gives the in-plane coordinates (see `intersect`).
    w: Vec3,
}

impl Quad {
    /// The edges must not be parallel (nor zero).
    pub fn new(corner: Vec3, edge_u: Vec3, edge_v: Vec3) -> Quad {
        let n = edge_u.cross(edge_v);
        Quad {
            corner,
            edge_u,
            edge_v,
            normal: n.normalize(),
            w: n / n.dot(n),
        }
    }

    /// The plane through `corner` with normal `u x v`; then, for `q = p - corner = a u + b v`,
    /// crossing with `v` and `u` and dotting with `w` isolates the coefficients:
    /// `a = w . (q x v)`, `b = w . (u x q)`.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let t = plane_t(ray, self.normal, self.normal.dot(self.corner), t_max)?;
        let p = ray.at(t);
        let q = p - self.corner;
        let a = self.w.dot(q.cross(self.edge_v));
        let b = self.w.dot(self.edge_u.cross(q));
        if !(0.0..=1.0).contains(&a) || !(0.0..=1.0).contains(&b) {
            return None;
        }
        Some(Candidate {
            t,
            u: a,
            v: b,
            part: 0,
        })
    }

    /// The surface at a hit: the normal `edge_u x edge_v`, `uv = (u, v)`.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        LocalHit::flat(c.t, ray.at(c.t), self.normal, Vec2::new(c.u, c.v))
            .with_dpdu(self.edge_u)
            .with_dpdv(self.edge_v)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the four corners.
    pub fn bounds(&self) -> Aabb {
        let c = self.corner;
        Aabb::from_points([
            c,
            c + self.edge_u,
            c + self.edge_v,
            c + self.edge_u + self.edge_v,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    #[test]
    fn hit_uv_and_miss() {
        let q = Quad::new(Vec3::ZERO, Vec3::X * 2.0, Vec3::Z);
        let r = ray([1.0, 3.0, 0.25], [0.0, -1.0, 0.0]);
        let h = q.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.uv - Vec2::new(0.5, 0.25)).length() < 1e-6);
        assert!(close(h.ng, -Vec3::Y, 1e-6), "x cross z = -y");
        assert!(q
            .intersect(&ray([2.1, 3.0, 0.5], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none());
        assert!(q
            .intersect(&ray([1.0, 3.0, 0.5], [0.0, 1.0, 0.0]), f32::INFINITY)
            .is_none());
    }
}
