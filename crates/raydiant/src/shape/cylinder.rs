//! Finite cylinder with optional end caps: the lecture's `x^2 + y^2 - r^2 = 0, 0 < z < h`,
//! in a frame whose z axis runs from `base` to `top`.

use super::{plane_t, solve_quadratic, Candidate, LocalHit};
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};
use std::f32::consts::PI;

/// A cylinder between two points, with or without its end caps.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre of one end.
    pub base: Vec3,
    /// Centre of the other end.
    pub top: Vec3,
    /// Radius.
    pub radius: f32,
    /// Whether the ends are closed by disks.
    pub capped: bool,
    pub(crate) axis: Vec3, // unit, base -> top
    pub(crate) height: f32,
    pub(crate) ex: Vec3,
    pub(crate) ey: Vec3,
}

impl Cylinder {
    /// `base != top` is required.
    pub fn new(base: Vec3, top: Vec3, radius: f32, capped: bool) -> Cylinder {
        let v = top - base;
        let height = v.length();
        let axis = v / height;
        let (ex, ey) = orthonormal_basis(axis);
        Cylinder {
            base,
            top,
            radius,
            capped,
            axis,
            height,
            ex,
            ey,
        }
    }

    /// In the cylinder's frame (origin at `base`, z along the axis) the ray is `o + t d` with
    /// components `(ox, oy, oz)`, `(dx, dy, dz)`. Substituting into `x^2 + y^2 = r^2` gives
    /// `(dx^2 + dy^2) t^2 + 2 (ox dx + oy dy) t + (ox^2 + oy^2 - r^2) = 0`; a root counts if its `z`
    /// is in `[0, h]`. Each cap is a disk: the plane `z = 0` or `z = h`, kept where `x^2 + y^2 <= r^2`.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let q = ray.o - self.base;
        let (ox, oy, oz) = (q.dot(self.ex), q.dot(self.ey), q.dot(self.axis));
        let (dx, dy, dz) = (ray.d.dot(self.ex), ray.d.dot(self.ey), ray.d.dot(self.axis));
        let r2 = self.radius * self.radius;
        let mut best: Option<Candidate> = None;
        let mut t_best = t_max;

        let a = dx * dx + dy * dy;
        let b = ox * dx + oy * dy;
        let c = ox * ox + oy * oy - r2;
        // discriminant b^2 - a c, as a (r^2 - |o_xy - (b/a) d_xy|^2) (see the sphere)
        if a > 0.0 {
            let (lx, ly) = (ox - dx * b / a, oy - dy * b / a);
            let disc = a * (r2 - (lx * lx + ly * ly));
            if let Some((t0, t1)) = solve_quadratic(a, b, c, disc) {
                for t in [t0, t1] {
                    let z = oz + t * dz;
                    if t > 0.0 && t < t_best && (0.0..=self.height).contains(&z) {
                        best = Some(Candidate::at(t));
                        t_best = t;
                        break;
                    }
                }
            }
        }
        if self.capped {
            for (part, k) in [(1, 0.0), (2, self.height)] {
                // plane z = k in the local frame: axis . (x - base) = k
                let kk = k + self.axis.dot(self.base);
                if let Some(t) = plane_t(ray, self.axis, kk, t_best) {
                    let (x, y) = (ox + t * dx, oy + t * dy);
                    if x * x + y * y <= r2 {
                        best = Some(Candidate {
                            t,
                            u: 0.0,
                            v: 0.0,
                            part,
                        });
                        t_best = t;
                    }
                }
            }
        }
        best
    }

    /// Side (part 0): the normal is the radial direction `(x, y, 0) / r`; caps (parts 1 and 2):
    /// `-axis` and `+axis`.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let q = p - self.base;
        let (x, y, z) = (q.dot(self.ex), q.dot(self.ey), q.dot(self.axis));
        match c.part {
            0 => {
                let n = (self.ex * x + self.ey * y).normalize();
                let u = 0.5 + y.atan2(x) / (2.0 * PI);
                LocalHit::flat(c.t, p, n, Vec2::new(u, (z / self.height).clamp(0.0, 1.0)))
            }
            part => {
                let (n, v) = if part == 1 {
                    (-self.axis, 0.0)
                } else {
                    (self.axis, 1.0)
                };
                let uv = Vec2::new((x * x + y * y).sqrt() / self.radius, v);
                LocalHit::flat(c.t, p, n, uv)
            }
        }
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the cylinder and its caps.
    pub fn bounds(&self) -> Aabb {
        let e = (Vec3::ONE - self.axis * self.axis)
            .max(Vec3::ZERO)
            .powf(0.5)
            * self.radius;
        Aabb::from_points([self.base - e, self.base + e, self.top - e, self.top + e])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    fn cyl(capped: bool) -> Cylinder {
        Cylinder::new(Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0), 1.0, capped)
    }

    #[test]
    fn side_hit() {
        let r = ray([-5.0, 1.0, 0.0], [1.0, 0.0, 0.0]);
        let h = cyl(true).intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.t - 4.0).abs() < 1e-5);
        assert!(close(h.ng, -Vec3::X, 1e-5));
    }

    #[test]
    fn caps_and_open_ends() {
        let r = ray([0.3, 5.0, 0.0], [0.0, -1.0, 0.0]);
        let h = cyl(true).intersect(&r, f32::INFINITY).unwrap();
        assert!((h.t - 3.0).abs() < 1e-5);
        assert!(close(h.ng, Vec3::Y, 1e-6));
        // without caps the ray goes down the tube and sees nothing
        assert!(cyl(false).intersect(&r, f32::INFINITY).is_none());
        // above the top, beside it: miss
        assert!(cyl(true)
            .intersect(&ray([-5.0, 2.5, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_none());
    }

    #[test]
    fn from_inside_and_behind() {
        let r = ray([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let h = cyl(true).intersect(&r, f32::INFINITY).unwrap();
        assert!((h.t - 1.0).abs() < 1e-5);
        assert!(close(h.ng, Vec3::Z, 1e-5), "outward");
        assert!(cyl(true)
            .intersect(&ray([0.0, 1.0, 5.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_none());
    }

    #[test]
    fn tangent_and_oblique() {
        let c = cyl(false);
        assert!(c
            .intersect(&ray([-5.0, 1.0, 0.999], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_some());
        assert!(c
            .intersect(&ray([-5.0, 1.0, 1.001], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_none());
        let r = ray([-3.0, -1.0, 0.0], [1.0, 1.0, 0.0]);
        let h = c.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert!((h.p.x * h.p.x + h.p.z * h.p.z - 1.0).abs() < 1e-4);
    }
}
