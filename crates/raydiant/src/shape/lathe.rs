//! A surface of revolution (POV-Ray's `sor`): a profile curve turned about the y axis, what
//! glasses, vases and rings are made of.
//!
//! The profile is given as points `(r_i, y_i)` with `y` rising; between `P_i` and `P_i+1` the
//! squared radius is a cubic in height, `r^2 = H_i(y)`, through both points with the slopes
//! `d(r^2)/dy = 2 r_i (r_i+1 - r_i-1) / (y_i+1 - y_i-1)` (the chord of `r` between the
//! neighbours), so the first and last points only set the end slopes, as in POV-Ray. A point
//! is on the surface when `x^2 + z^2 = H(y)`: put in the ray `S + c t` and, `y` being linear in
//! `t`, `x^2 + z^2 - H(y(t)) = 0` is a cubic in `t` for each segment (the reason for a spline in
//! `r^2` rather than `r`), solved exactly by [`crate::math::poly::roots_in`] over the stretch of
//! `t` where `y` is in the segment. Disks close the ends unless the lathe is open.

use super::{Candidate, LocalHit};
use crate::math::poly;
use crate::math::{Aabb, Ray, Vec2, Vec3};
use std::f32::consts::PI;

/// A surface of revolution about the y axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Lathe {
    /// The profile's points `(r, y)`, `y` rising; the first and last set the end slopes.
    pub points: Vec<[f32; 2]>,
    /// Whether the ends are left open (no disks).
    pub open: bool,
    /// Each segment's `r^2` as a cubic in `s = (y - y0) / (y1 - y0)`: `[a0, a1, a2, a3]`, with
    /// its `y0` and `y1`.
    segments: Vec<([f64; 4], f64, f64)>,
    /// The largest radius.
    reach: f32,
    /// The side's area per radian of turn, summed from the bottom to each of
    /// [`AREA_STEPS`] equal steps of `s` in each segment (the first entry 0): the table that
    /// [`Lathe::sample`] inverts.
    side_area: Vec<f64>,
}

/// Steps of `s` per segment in the area table (each integrated by Gauss-Legendre, exact to
/// float precision for the smooth integrand).
const AREA_STEPS: usize = 8;

/// Five-point Gauss-Legendre nodes on `[-1, 1]` and their weights.
const GAUSS5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

impl Lathe {
    /// The lathe of `points` (at least 4, `y` strictly rising, `r >= 0`), or what is wrong.
    pub fn new(points: Vec<[f32; 2]>, open: bool) -> Result<Lathe, String> {
        if points.len() < 4 {
            return Err(format!(
                "points: {} given, at least 4 needed (the first and last set the slopes at the ends)",
                points.len()
            ));
        }
        for (i, w) in points.windows(2).enumerate() {
            if !(w[1][1] > w[0][1]) {
                return Err(format!(
                    "points: y must rise from point to point: point {} has y {} after {}",
                    i + 1,
                    w[1][1],
                    w[0][1]
                ));
            }
        }
        if let Some(i) = points.iter().position(|p| !(p[0] >= 0.0)) {
            return Err(format!(
                "points: point {i} has radius {}: the profile crosses the axis",
                points[i][0]
            ));
        }
        let r2 = |i: usize| (points[i][0] as f64).powi(2);
        let y = |i: usize| points[i][1] as f64;
        let mut segments = Vec::new();
        for i in 1..points.len() - 2 {
            let (y0, y1) = (y(i), y(i + 1));
            let dy = y1 - y0;
            // Hermite form with Catmull-Rom slopes, times the segment's height (ds = dy / dy)
            let (h0, h1) = (r2(i), r2(i + 1));
            // the slope of r^2 at a point, d(r^2)/dy = 2 r dr/dy, with dr/dy the chord's
            // between its neighbours (as POV-Ray's sor: a thin stem between wide parts keeps
            // its radius, where the chord of r^2 would take the spline below zero)
            let r = |i: usize| points[i][0] as f64;
            let m0 = 2.0 * r(i) * (r(i + 1) - r(i - 1)) / (y(i + 1) - y(i - 1)) * dy;
            let m1 = 2.0 * r(i + 1) * (r(i + 2) - r(i)) / (y(i + 2) - y(i)) * dy;
            let a = [
                h0,
                m0,
                -3.0 * h0 - 2.0 * m0 + 3.0 * h1 - m1,
                2.0 * h0 + m0 - 2.0 * h1 + m1,
            ];
            segments.push((a, y0, y1));
        }
        // the largest radius: at the segments' ends or where d(r^2)/ds = 0 inside
        let mut reach2 = 0.0f64;
        for (a, _, _) in &segments {
            let d = [a[1], 2.0 * a[2], 3.0 * a[3]];
            let crit = poly::roots_in(&d, 0.0, 1.0);
            for s in [0.0, 1.0].iter().chain(crit.as_slice()) {
                reach2 = reach2.max(poly::eval(a, *s));
            }
        }
        let mut lathe = Lathe {
            points,
            open,
            segments,
            reach: (reach2.sqrt() as f32) * (1.0 + 1e-5),
            side_area: vec![0.0],
        };
        let mut sum = 0.0;
        for k in 0..lathe.segments.len() {
            for j in 0..AREA_STEPS {
                let w = 1.0 / AREA_STEPS as f64;
                sum += lathe.side_integral(k, j as f64 * w, (j + 1) as f64 * w);
                lathe.side_area.push(sum);
            }
        }
        Ok(lathe)
    }

    /// The side's area per radian per unit of `s` in segment `k`. A ring at height `y` has
    /// radius `r = sqrt(H)` and its profile a length `sqrt(1 + r'^2) dy`, so turning it through
    /// `dphi` sweeps `r sqrt(1 + r'^2) dy dphi`; with `r' = H' / (2 r)` that is
    /// `sqrt(H + H'^2 / 4) dy dphi`, which stays finite where the profile meets the axis.
    fn side_density(&self, k: usize, s: f64) -> f64 {
        let (a, y0, y1) = &self.segments[k];
        let dy = y1 - y0;
        let h = poly::eval(a, s).max(0.0);
        let h_y = (a[1] + s * (2.0 * a[2] + s * 3.0 * a[3])) / dy;
        (h + h_y * h_y / 4.0).sqrt() * dy
    }

    /// The integral of [`Lathe::side_density`] over `s` in `[s0, s1]` of segment `k`.
    fn side_integral(&self, k: usize, s0: f64, s1: f64) -> f64 {
        let (mid, half) = ((s0 + s1) / 2.0, (s1 - s0) / 2.0);
        GAUSS5
            .iter()
            .map(|&(x, w)| w * self.side_density(k, mid + half * x))
            .sum::<f64>()
            * half
    }

    /// The ends' disks' areas (bottom, top): zero for an open lathe.
    fn cap_areas(&self) -> (f64, f64) {
        if self.open {
            return (0.0, 0.0);
        }
        let n = self.points.len();
        let disk = |r: f32| std::f64::consts::PI * (r as f64).powi(2);
        (disk(self.points[1][0]), disk(self.points[n - 2][0]))
    }

    /// The surface area: the side, `2 pi` times its area per radian, and the end disks.
    pub fn area(&self) -> f32 {
        let (b, t) = self.cap_areas();
        (2.0 * std::f64::consts::PI * self.side_area[self.side_area.len() - 1] + b + t) as f32
    }

    /// A point uniformly distributed over the surface for `(u, v)` in `[0, 1)^2`, and the outward
    /// normal there. `u` picks the side or an end in proportion to area and then, on the side,
    /// the height, by inverting the area table (the step by its cumulative sum, the place in the
    /// step by Newton's method on the integral, kept inside the step by bisection); `v` is the
    /// angle about the axis, or the angle on an end's disk.
    pub fn sample(&self, u: f32, v: f32) -> (Vec3, Vec3) {
        let (bottom_area, top_area) = self.cap_areas();
        let side = 2.0 * std::f64::consts::PI * self.side_area[self.side_area.len() - 1];
        let total = side + bottom_area + top_area;
        let x = u as f64 * total;
        let (bottom, top) = self.ends();
        let n = self.points.len();
        if x >= side {
            // an end: the rest of u for the radius, uniform in area
            let (y, r, x, area, normal) = if x < side + bottom_area {
                (bottom, self.points[1][0], x - side, bottom_area, -Vec3::Y)
            } else {
                (
                    top,
                    self.points[n - 2][0],
                    x - side - bottom_area,
                    top_area,
                    Vec3::Y,
                )
            };
            let rho = r * ((x / area).clamp(0.0, 1.0) as f32).sqrt();
            let phi = 2.0 * PI * v;
            return (Vec3::new(rho * phi.cos(), y, rho * phi.sin()), normal);
        }
        // the side: find the step whose cumulative area passes the target, then s within it
        let target = x / (2.0 * std::f64::consts::PI);
        let step = (self.side_area.partition_point(|&a| a <= target).max(1) - 1)
            .min(self.side_area.len() - 2);
        let (k, j) = (step / AREA_STEPS, step % AREA_STEPS);
        let w = 1.0 / AREA_STEPS as f64;
        let (mut lo, mut hi) = (j as f64 * w, (j + 1) as f64 * w);
        let rest = target - self.side_area[step];
        let mut s = (lo + hi) / 2.0;
        for _ in 0..20 {
            let f = self.side_integral(k, j as f64 * w, s) - rest;
            if f.abs() < 1e-13 * self.side_area[self.side_area.len() - 1] {
                break;
            }
            if f > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let g = self.side_density(k, s);
            let next = s - f / g;
            s = if g > 0.0 && next >= lo && next <= hi {
                next
            } else {
                (lo + hi) / 2.0
            };
            if hi - lo < 1e-12 {
                break;
            }
        }
        let (a, y0, y1) = &self.segments[k];
        let y = (y0 + s * (y1 - y0)) as f32;
        let r = poly::eval(a, s).max(0.0).sqrt() as f32;
        let phi = 2.0 * PI * v;
        let p = Vec3::new(r * phi.cos(), y, r * phi.sin());
        let h_y = ((a[1] + s * (2.0 * a[2] + s * 3.0 * a[3])) / (y1 - y0)) as f32;
        let g = Vec3::new(2.0 * p.x, -h_y, 2.0 * p.z);
        let normal = if g.length_squared() > 0.0 && g.is_finite() {
            g.normalize()
        } else {
            Vec3::Y
        };
        (
            p.clamp(
                Vec3::new(-self.reach, bottom, -self.reach),
                Vec3::new(self.reach, top, self.reach),
            ),
            normal,
        )
    }

    /// The heights of the bottom and the top (the second and the last but one points).
    fn ends(&self) -> (f32, f32) {
        let n = self.points.len();
        (self.points[1][1], self.points[n - 2][1])
    }

    /// The nearest hit: each segment's cubic over the stretch of `t` where `y` is in it, and the
    /// end disks.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let o = ray.o.to_array().map(|v| v as f64);
        let d = ray.d.to_array().map(|v| v as f64);
        let mut best = t_max as f64;
        let mut found: Option<Candidate> = None;
        // x^2 + z^2 along the ray: q2 t^2 + q1 t + q0
        let q = [
            o[0] * o[0] + o[2] * o[2],
            2.0 * (o[0] * d[0] + o[2] * d[2]),
            d[0] * d[0] + d[2] * d[2],
        ];
        // a ray that passes the axis farther than the largest radius misses
        if q[2] > 0.0 {
            let t = -q[1] / (2.0 * q[2]);
            if q[0] + t * (q[1] + t * q[2]) > (self.reach as f64).powi(2) {
                return None;
            }
        } else if q[0] > (self.reach as f64).powi(2) {
            return None;
        }
        for (k, (a, y0, y1)) in self.segments.iter().enumerate() {
            // s = (y - y0) / (y1 - y0) = s0 + s1 t
            let dy = y1 - y0;
            let (s0, s1) = ((o[1] - y0) / dy, d[1] / dy);
            let (lo, hi) = if s1 != 0.0 {
                let (ta, tb) = (-s0 / s1, (1.0 - s0) / s1);
                (ta.min(tb).max(0.0), ta.max(tb).min(best))
            } else if (0.0..=1.0).contains(&s0) {
                (0.0, best)
            } else {
                continue;
            };
            if !(lo < hi) {
                continue;
            }
            // H(s0 + s1 t) as a cubic in t, minus x^2 + z^2: the segment's equation
            let h = compose_cubic(a, s0, s1);
            let g = [q[0] - h[0], q[1] - h[1], q[2] - h[2], -h[3]];
            if let Some(&t) = poly::roots_in(&g, lo, hi)
                .as_slice()
                .iter()
                .find(|&&t| t > 0.0 && t < best)
            {
                best = t;
                found = Some(Candidate {
                    t: t as f32,
                    u: 0.0,
                    v: 0.0,
                    part: k as u32,
                });
            }
        }
        if !self.open {
            let (bottom, top) = self.ends();
            let n = self.points.len();
            for (part, y, r) in [
                (u32::MAX - 1, bottom, self.points[1][0]),
                (u32::MAX, top, self.points[n - 2][0]),
            ] {
                if d[1] == 0.0 {
                    continue;
                }
                let t = (y as f64 - o[1]) / d[1];
                if t > 0.0 && t < best {
                    let (x, z) = (o[0] + t * d[0], o[2] + t * d[2]);
                    if x * x + z * z <= (r as f64).powi(2) {
                        best = t;
                        found = Some(Candidate {
                            t: t as f32,
                            u: 0.0,
                            v: 0.0,
                            part,
                        });
                    }
                }
            }
        }
        found.filter(|c| c.t > 0.0 && c.t < t_max)
    }

    /// The normal: the gradient of `x^2 + z^2 - H(y)`, `(2x, -H'(y), 2z)`, normalised (outward);
    /// the end disks face down and up. `u` goes around the axis, `v` up from the bottom.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let (bottom, top) = self.ends();
        let v = ((p.y - bottom) / (top - bottom)).clamp(0.0, 1.0);
        let u = 0.5 + p.z.atan2(p.x) / (2.0 * PI);
        let tangent = Vec3::new(-p.z, 0.0, p.x);
        if c.part >= u32::MAX - 1 {
            let n = if c.part == u32::MAX {
                Vec3::Y
            } else {
                -Vec3::Y
            };
            return LocalHit::flat(c.t, p, n, Vec2::new(u, v)).with_dpdu(tangent);
        }
        let (a, y0, y1) = &self.segments[c.part as usize];
        let s = (p.y as f64 - y0) / (y1 - y0);
        // dH/dy = dH/ds / (y1 - y0)
        let dh = (a[1] + s * (2.0 * a[2] + s * 3.0 * a[3])) / (y1 - y0);
        let n = Vec3::new(2.0 * p.x, -(dh as f32), 2.0 * p.z);
        let n = if n.length_squared() > 0.0 && n.is_finite() {
            n.normalize()
        } else {
            Vec3::Y
        };
        LocalHit::flat(c.t, p, n, Vec2::new(u, v)).with_dpdu(tangent)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around it: the largest radius about the axis, from the bottom to the top.
    pub fn bounds(&self) -> Aabb {
        let (bottom, top) = self.ends();
        Aabb {
            min: Vec3::new(-self.reach, bottom, -self.reach),
            max: Vec3::new(self.reach, top, self.reach),
        }
    }

    /// The radius of the surface at height `y` (the square root of the spline `H(y)`), where
    /// it is defined.
    pub fn radius_at(&self, y: f32) -> Option<f32> {
        let (a, y0, y1) = self
            .segments
            .iter()
            .find(|(_, y0, y1)| (*y0..=*y1).contains(&(y as f64)))?;
        let h = poly::eval(a, (y as f64 - y0) / (y1 - y0));
        (h >= 0.0).then(|| h.sqrt() as f32)
    }
}

/// The cubic `a0 + a1 s + a2 s^2 + a3 s^3` with `s = s0 + s1 t`, as coefficients in `t`.
fn compose_cubic(a: &[f64; 4], s0: f64, s1: f64) -> [f64; 4] {
    // (s0 + s1 t)^k expanded by the binomial theorem
    [
        a[0] + s0 * (a[1] + s0 * (a[2] + s0 * a[3])),
        s1 * (a[1] + s0 * (2.0 * a[2] + 3.0 * s0 * a[3])),
        s1 * s1 * (a[2] + 3.0 * s0 * a[3]),
        s1 * s1 * s1 * a[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    /// A vase: narrow foot, a belly, a neck, a lip.
    fn vase() -> Lathe {
        Lathe::new(
            vec![
                [0.2, -0.5],
                [0.3, 0.0],
                [0.8, 0.6],
                [0.9, 1.0],
                [0.4, 1.8],
                [0.5, 2.2],
                [0.7, 2.6],
            ],
            false,
        )
        .unwrap()
    }

    #[test]
    fn the_surface_is_where_the_profile_says() {
        // a horizontal ray toward the axis at height y hits at x = -radius_at(y), and the
        // profile passes through its points
        let l = vase();
        for (k, p) in l.points[1..l.points.len() - 1].iter().enumerate() {
            let got = l.radius_at(p[1]).unwrap();
            assert!((got - p[0]).abs() < 1e-5, "point {k}: {got} vs {}", p[0]);
        }
        for i in 1..60 {
            let y = 0.01 + i as f32 * (2.19 / 60.0);
            let want = l.radius_at(y).unwrap();
            let r = ray([-5.0, y, 0.0], [1.0, 0.0, 0.0]);
            let h = l.intersect(&r, f32::INFINITY).unwrap();
            check_hit(&r, &h);
            assert!((h.p.x + want).abs() < 1e-4, "y {y}: {} vs {want}", -h.p.x);
            // the normal leans with the profile: perpendicular to the curve in the (x, y) plane
            let dy = 1e-3;
            let slope = (l.radius_at(y + dy).unwrap() - l.radius_at(y - dy).unwrap()) / (2.0 * dy);
            let along = Vec3::new(-slope, 1.0, 0.0).normalize();
            assert!(h.ng.dot(along).abs() < 1e-3, "y {y}: {:?}", h.ng);
            assert!(h.ng.x < 0.0);
        }
    }

    #[test]
    fn random_rays_agree_with_a_dense_search_and_the_caps_close_it() {
        let l = vase();
        let inside = |p: [f64; 3]| -> bool {
            let y = p[1] as f32;
            let (b, t) = (0.0, 2.2);
            y > b
                && y < t
                && l.radius_at(y)
                    .is_some_and(|r| ((p[0] * p[0] + p[2] * p[2]) as f32) < r * r)
        };
        let mut s = 0x0123_4567_89ab_cdefu64;
        let mut u = || crate::shape::test_util::uniform(&mut s);
        let mut hits = 0;
        for _ in 0..300 {
            let o = Vec3::new(u() * 6.0 - 3.0, u() * 5.0 - 1.5, u() * 6.0 - 3.0);
            let to = Vec3::new(u() * 1.6 - 0.8, u() * 2.2, u() * 1.6 - 0.8);
            let r = Ray::new(o, (to - o).normalize());
            // the first change of inside-ness along the ray, by small steps
            let start = inside([o.x as f64, o.y as f64, o.z as f64]);
            let mut want = None;
            for i in 1..60_000 {
                let t = i as f32 * 1e-4;
                let p = r.at(t);
                if inside([p.x as f64, p.y as f64, p.z as f64]) != start {
                    want = Some(t);
                    break;
                }
            }
            let got = l.hit(&r, 6.0).map(|c| c.t);
            match (want, got) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() < 2e-4, "{r:?}: {b} vs {a}");
                    hits += 1;
                }
                (None, None) => {}
                _ => panic!("{r:?}: {got:?} vs {want:?}"),
            }
        }
        assert!(hits > 100, "{hits}");
    }

    #[test]
    fn the_area_is_the_cylinders_and_the_cones() {
        // r = 1 from y = 0 to 2: a side of 2 pi r h = 4 pi and two unit disks
        let cyl = Lathe::new(
            vec![[1.0, -1.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0], [1.0, 3.0]],
            false,
        )
        .unwrap();
        assert!((cyl.area() - 6.0 * PI).abs() < 1e-5, "{}", cyl.area());
        // r = y (the spline in r^2 is y^2 exactly) from 0.5 to 1.5: the frustum's side
        // pi (r1 + r2) slant = 2 sqrt 2 pi, and disks of radius 0.5 and 1.5
        let pts: Vec<[f32; 2]> = (0..5).map(|i| [i as f32 * 0.5; 2]).collect();
        let cone = Lathe::new(pts.clone(), false).unwrap();
        let want = 2.0 * 2f32.sqrt() * PI + 2.5 * PI;
        assert!((cone.area() - want).abs() < 1e-5 * want, "{}", cone.area());
        let open = Lathe::new(pts, true).unwrap();
        assert!((open.area() - 2.0 * 2f32.sqrt() * PI).abs() < 1e-5 * want);
    }

    #[test]
    fn samples_are_uniform_in_area_on_the_surface_with_outward_normals() {
        let l = vase();
        let (bottom, top) = (0.0f32, 2.2f32);
        // the side as thin frustums from the radius at many heights: its area below each height
        let rings = 4000;
        let y_at = |i: usize| bottom + (top - bottom) * i as f32 / rings as f32;
        let mut below = vec![0.0f64];
        for i in 0..rings {
            let (ya, yb) = (y_at(i), y_at(i + 1));
            let (ra, rb) = (l.radius_at(ya).unwrap(), l.radius_at(yb).unwrap());
            let band = PI * (ra + rb) * ((rb - ra).powi(2) + (yb - ya).powi(2)).sqrt();
            below.push(below[i] + band as f64);
        }
        let side = below[rings];
        let caps = PI * (0.3f32.powi(2) + 0.5f32.powi(2));
        assert!(
            (l.area() as f64 - side - caps as f64).abs() < 1e-4 * side,
            "{} vs {}",
            l.area(),
            side + caps as f64
        );
        // stratified samples: the share at each end and the share of the side below each height
        let n = 256;
        let mut counts = [0usize; 2];
        let quarters = [rings / 4, rings / 2, 3 * rings / 4];
        let mut under = [0usize; 3];
        for i in 0..n {
            for j in 0..n {
                let (p, nrm) = l.sample((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                assert!((nrm.length() - 1.0).abs() < 1e-4);
                if nrm == -Vec3::Y && p.y == bottom {
                    counts[0] += 1;
                    continue;
                }
                if nrm == Vec3::Y && p.y == top {
                    counts[1] += 1;
                    continue;
                }
                let r = (p.x * p.x + p.z * p.z).sqrt();
                let want = l.radius_at(p.y).unwrap();
                assert!((r - want).abs() < 1e-4, "{p:?}: {r} vs {want}");
                // outward and across the profile
                let dy = 1e-3;
                let (ya, yb) = ((p.y - dy).max(bottom), (p.y + dy).min(top));
                let slope = (l.radius_at(yb).unwrap() - l.radius_at(ya).unwrap()) / (yb - ya);
                let out = Vec3::new(p.x, 0.0, p.z) / r;
                let along = (out * slope + Vec3::Y).normalize();
                assert!(nrm.dot(along).abs() < 2e-3, "{p:?}: {nrm:?}");
                assert!(nrm.dot(out) > 0.0, "{p:?}: {nrm:?}");
                for (k, &q) in quarters.iter().enumerate() {
                    under[k] += (p.y < y_at(q)) as usize;
                }
            }
        }
        let total = l.area() as f64;
        let samples = (n * n) as f64;
        let ends = [
            0.3f64.powi(2) * std::f64::consts::PI,
            0.5f64.powi(2) * std::f64::consts::PI,
        ];
        for k in 0..2 {
            let share = counts[k] as f64 / samples;
            assert!((share - ends[k] / total).abs() < 2e-3, "end {k}: {share}");
        }
        for (k, &q) in quarters.iter().enumerate() {
            let share = under[k] as f64 / samples;
            let want = below[q] / total;
            assert!(
                (share - want).abs() < 2e-3,
                "below {}: {share} vs {want}",
                y_at(q)
            );
        }
    }

    #[test]
    fn a_profile_that_crosses_the_axis_or_turns_back_is_an_error() {
        let e =
            Lathe::new(vec![[0.5, 0.0], [-0.1, 1.0], [0.5, 2.0], [0.5, 3.0]], false).unwrap_err();
        assert!(e.contains("crosses the axis"), "{e}");
        let e =
            Lathe::new(vec![[0.5, 0.0], [0.5, 1.0], [0.5, 0.5], [0.5, 3.0]], false).unwrap_err();
        assert!(e.contains("y must rise"), "{e}");
        assert!(Lathe::new(vec![[0.5, 0.0], [0.5, 1.0], [0.5, 2.0]], false).is_err());
    }
}
