//! Axis-aligned box (`[[box]]` in a scene file; rotate it with a transform): the intersection of
//! three slabs `min_i <= x_i <= max_i`.

use super::{Candidate, LocalHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// An axis-aligned box (`[[box]]`); rotate it with a transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Cuboid {
    /// The lowest corner.
    pub min: Vec3,
    /// The highest corner.
    pub max: Vec3,
}

impl Cuboid {
    /// The box between two corners.
    pub fn new(min: Vec3, max: Vec3) -> Cuboid {
        Cuboid {
            min: min.min(max),
            max: min.max(max),
        }
    }

    /// Each slab is entered at `t = (min_i - o_i) / d_i` or `(max_i - o_i) / d_i`, whichever is
    /// smaller. The ray is inside the box between the last entry and the first exit; the hit is the
    /// entry, or the exit when the ray starts inside. The normal is the axis of that slab.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let ((t_near, near_axis), (t_far, far_axis)) = self.span(ray)?;
        let (t, axis) = if t_near > 0.0 {
            (t_near, near_axis)
        } else {
            (t_far, far_axis)
        };
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        Some(Candidate {
            t,
            u: 0.0,
            v: 0.0,
            part: axis as u32,
        })
    }

    /// Where the ray's whole line enters and leaves the box (the latest entry and the earliest
    /// exit over the slabs), each with the axis of its slab, or `None` for a miss.
    #[inline]
    pub fn span(&self, ray: &Ray) -> Option<((f32, usize), (f32, usize))> {
        let inv = ray.d.recip();
        let t0 = (self.min - ray.o) * inv;
        let t1 = (self.max - ray.o) * inv;
        let (mut t_near, mut t_far) = (f32::NEG_INFINITY, f32::INFINITY);
        let (mut near_axis, mut far_axis) = (0, 0);
        for a in 0..3 {
            if ray.d[a] == 0.0 {
                if ray.o[a] < self.min[a] || ray.o[a] > self.max[a] {
                    return None;
                }
                continue;
            }
            let (lo, hi) = if t0[a] < t1[a] {
                (t0[a], t1[a])
            } else {
                (t1[a], t0[a])
            };
            if lo > t_near {
                t_near = lo;
                near_axis = a;
            }
            if hi < t_far {
                t_far = hi;
                far_axis = a;
            }
        }
        (t_near <= t_far).then_some(((t_near, near_axis), (t_far, far_axis)))
    }

    /// The normal is the hit slab's axis, pointing away from the box's middle.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let (t, axis) = (c.t, c.part as usize);
        let p = ray.at(t);
        let mid = (self.min + self.max) * 0.5;
        let mut n = Vec3::ZERO;
        n[axis] = if p[axis] > mid[axis] { 1.0 } else { -1.0 };
        let rel = (p - self.min) / (self.max - self.min);
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        LocalHit::flat(t, p, n, Vec2::new(rel[i], rel[j]))
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// The box itself.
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
    use crate::shape::test_util::*;

    fn unit() -> Cuboid {
        Cuboid::new(Vec3::splat(-1.0), Vec3::splat(1.0))
    }

    #[test]
    fn hits_each_face_from_outside() {
        for axis in 0..3 {
            for s in [-1.0f32, 1.0] {
                let mut o = [0.2f32, 0.3, 0.1];
                o[axis] = 4.0 * s;
                let mut d = [0.0f32; 3];
                d[axis] = -s;
                let r = ray(o, d);
                let h = unit().intersect(&r, f32::INFINITY).unwrap();
                check_hit(&r, &h);
                assert!((h.t - 3.0).abs() < 1e-5);
                assert_eq!(h.ng[axis], s);
            }
        }
    }

    #[test]
    fn inside_behind_miss_and_oblique() {
        let r = ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let h = unit().intersect(&r, f32::INFINITY).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && h.ng == Vec3::Y);
        assert!(unit()
            .intersect(&ray([0.0, 3.0, 0.0], [0.0, 1.0, 0.0]), f32::INFINITY)
            .is_none());
        assert!(unit()
            .intersect(&ray([2.0, 3.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none());
        let r = ray([-3.0, -2.5, 0.0], [1.0, 1.0, 0.0]);
        let h = unit().intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &h);
        assert_eq!(h.ng, -Vec3::X);
    }
}
