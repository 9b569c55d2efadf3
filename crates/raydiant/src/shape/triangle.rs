//! Triangle: the lecture's barycentric form and its solution by Cramer's rule (Moller-Trumbore).

use super::{Candidate, LocalHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// A triangle, with optional vertex normals and uv.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangle {
    /// First corner.
    pub a: Vec3,
    /// Second corner.
    pub b: Vec3,
    /// Third corner.
    pub c: Vec3,
    /// Vertex normals for smooth shading, if given.
    pub normals: Option<[Vec3; 3]>,
    /// Vertex uv, if given; otherwise the barycentric (u, v).
    pub uvs: Option<[Vec2; 3]>,
}

impl Triangle {
    /// The triangle `a, b, c` (counter-clockwise seen from the front), flat, uv barycentric.
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Triangle {
        Triangle {
            a,
            b,
            c,
            normals: None,
            uvs: None,
        }
    }

    /// Twice the area; zero for a degenerate triangle.
    pub fn double_area(&self) -> f32 {
        (self.b - self.a).cross(self.c - self.a).length()
    }

    /// A point on the triangle is `(1 - u - v) A + u B + v C`; setting it equal to the ray
    /// `O + t D` gives the linear system `(-D, B - A, C - A) (t, u, v)^T = O - A`. Cramer's rule
    /// with `det(a, b, c) = (a x b) . c` rewritten as in the lecture, and the names
    /// `E1 = B - A`, `E2 = C - A`, `S = O - A`, `P = D x E2`, `Q = S x E1`, gives
    /// `(t, u, v) = (Q.E2, P.S, Q.D) / (P.E1)`. The hit is inside when `u >= 0, v >= 0, u + v <= 1`.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let (t, u, v) = moller_trumbore(ray, self.a, self.b, self.c, t_max)?;
        Some(Candidate { t, u, v, part: 0 })
    }

    /// The point, normals and uv at the barycentrics `(u, v)` of the hit.
    #[inline]
    pub fn surface(&self, _ray: &Ray, c: &Candidate) -> LocalHit {
        let (t, u, v) = (c.t, c.u, c.v);
        let e1 = self.b - self.a;
        let e2 = self.c - self.a;
        let ng = e1.cross(e2).normalize();
        let w = 1.0 - u - v;
        let ns = match &self.normals {
            Some([na, nb, nc]) => {
                let n = (*na * w + *nb * u + *nc * v).normalize_or_zero();
                // keep the shading normal on the geometric normal's side
                if n == Vec3::ZERO {
                    ng
                } else if n.dot(ng) < 0.0 {
                    -n
                } else {
                    n
                }
            }
            None => ng,
        };
        let (uv, (dpdu, dpdv)) = match &self.uvs {
            Some([ua, ub, uc]) => (
                *ua * w + *ub * u + *uc * v,
                uv_frame([self.a, self.b, self.c], [*ua, *ub, *uc]),
            ),
            None => (Vec2::new(u, v), (e1, e2)),
        };
        LocalHit {
            t,
            p: self.a * w + self.b * u + self.c * v,
            ng,
            ns,
            uv,
            dpdu: e1,
            dpdv: e2,
        }
        .with_dpdu(dpdu)
        .with_dpdv(dpdv)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the corners.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points([self.a, self.b, self.c])
    }
}

/// The lecture's `rayTriIntersect`: `(t, u, v)` of the hit with `0 < t < t_max`, if any.
#[inline]
pub fn moller_trumbore(
    ray: &Ray,
    a: Vec3,
    b: Vec3,
    c: Vec3,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    moller_trumbore_edges(ray, a, b - a, c - a, t_max)
}

/// `dp/du` and `dp/dv` of a triangle with corners `p` and uv `uv`: the edges from the third
/// corner are `p02 = d02.u dp/du + d02.v dp/dv` and `p12 = d12.u dp/du + d12.v dp/dv`, a 2x2
/// system solved by Cramer's rule (zero vectors where the uv are degenerate).
pub fn uv_frame(p: [Vec3; 3], uv: [Vec2; 3]) -> (Vec3, Vec3) {
    let (d02, d12) = (uv[0] - uv[2], uv[1] - uv[2]);
    let (p02, p12) = (p[0] - p[2], p[1] - p[2]);
    let det = d02.x * d12.y - d02.y * d12.x;
    if det == 0.0 {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    (
        (p02 * d12.y - p12 * d02.y) / det,
        (p12 * d02.x - p02 * d12.x) / det,
    )
}

/// `rayTriIntersect` with the edges `E1 = B - A`, `E2 = C - A` given (a mesh stores them).
/// Only an exactly zero determinant (ray parallel to the plane) is rejected: a fixed epsilon
/// would wrongly reject small triangles, and a tiny determinant still gives a finite `1/det`.
#[inline]
pub fn moller_trumbore_edges(
    ray: &Ray,
    a: Vec3,
    e1: Vec3,
    e2: Vec3,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let p = ray.d.cross(e2);
    let det_m = p.dot(e1);
    let f = 1.0 / det_m;
    let s = ray.o - a;
    let u = f * p.dot(s);
    let q = s.cross(e1);
    let v = f * q.dot(ray.d);
    let t = f * q.dot(e2);
    // every test evaluated, then one branch: a ray's outcome at each test is unpredictable, and
    // mispredicted early exits cost more than the arithmetic they skip (NaN fails every test)
    let inside = (det_m != 0.0) & det_m.is_finite() & (0.0..=1.0).contains(&u) & (v >= 0.0);
    (inside & (u + v <= 1.0) & (t > 0.0) & (t < t_max)).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    fn tri() -> Triangle {
        Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y)
    }

    #[test]
    fn uv_frame_is_dp_du_and_dp_dv() {
        // u runs along the first edge (length 2), v along the second (length 3)
        let p = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0),
        ];
        let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-6;
        let (du, dv) = uv_frame(p, [Vec2::ZERO, Vec2::X, Vec2::Y]);
        assert!(close(du, Vec3::new(2.0, 0.0, 0.0)) && close(dv, Vec3::new(0.0, 3.0, 0.0)));
        // u and v swapped
        let (du, dv) = uv_frame(p, [Vec2::ZERO, Vec2::Y, Vec2::X]);
        assert!(close(du, Vec3::new(0.0, 3.0, 0.0)) && close(dv, Vec3::new(2.0, 0.0, 0.0)));
        // a sheared, scaled map: p = du u + dv v reproduces every corner
        let uv = [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.7, 0.3),
            Vec2::new(0.2, 0.9),
        ];
        let (du, dv) = uv_frame(p, uv);
        for k in 0..3 {
            let d = uv[k] - uv[0];
            assert!(close(p[0] + du * d.x + dv * d.y, p[k]), "{k}");
        }
        assert_eq!(uv_frame(p, [Vec2::ZERO; 3]), (Vec3::ZERO, Vec3::ZERO));
    }

    #[test]
    fn hit_gives_barycentrics() {
        let r = ray([0.25, 0.5, 1.0], [0.0, 0.0, -1.0]);
        let h = tri().intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!(close(
            Vec3::new(h.uv.x, h.uv.y, 0.0),
            Vec3::new(0.25, 0.5, 0.0),
            1e-6
        ));
        assert!(close(h.ng, Vec3::Z, 1e-6));
    }

    #[test]
    fn misses_outside_edges_parallel_and_behind() {
        let t = tri();
        for o in [[0.6, 0.6, 1.0], [-0.1, 0.5, 1.0], [0.5, -0.1, 1.0]] {
            assert!(t
                .intersect(&ray(o, [0.0, 0.0, -1.0]), f32::INFINITY)
                .is_none());
        }
        assert!(t
            .intersect(&ray([0.2, 0.2, 1.0], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_none());
        assert!(t
            .intersect(&ray([0.2, 0.2, 1.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_none());
    }

    #[test]
    fn back_side_and_grazing() {
        let h = tri()
            .intersect(&ray([0.2, 0.2, -1.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .unwrap();
        assert!(close(h.ng, Vec3::Z, 1e-6), "geometric normal does not flip");
        // a ray through a vertex grazes it
        assert!(tri()
            .intersect(&ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
            .is_some());
    }

    #[test]
    fn small_triangles_are_not_rejected() {
        let s = 1e-4;
        let t = Triangle::new(Vec3::ZERO, Vec3::X * s, Vec3::Y * s);
        assert!(t
            .intersect(
                &ray([s / 4.0, s / 4.0, 1.0], [0.0, 0.0, -1.0]),
                f32::INFINITY
            )
            .is_some());
    }

    #[test]
    fn vertex_normals_interpolate() {
        let mut t = tri();
        t.normals = Some([Vec3::Z, Vec3::Z, Vec3::new(0.0, 1.0, 1.0).normalize()]);
        let h = t
            .intersect(&ray([0.0, 0.999, 1.0], [0.0, 0.0, -1.0]), 9.0)
            .unwrap();
        assert!(h.ns.y > 0.6 && close(h.ng, Vec3::Z, 1e-6));
    }
}
