//! Blobs (metaballs, POV-Ray's `blob`): components, each a centre `c_i`, radius `r_i` and
//! strength `s_i`, whose fields add up, `F(p) = sum s_i (1 - |p - c_i|^2 / r_i^2)^2` over the
//! components within their radius of `p`; the surface is where `F` equals the threshold, inside
//! where it exceeds it. Where components come near each other, their fields merge into one
//! smooth surface.
//!
//! Along a ray `S + c t`, `|p - c_i|^2 / r_i^2 = q_i(t)` is a quadratic in `t`, so each
//! component adds `s_i (1 - q_i(t))^2`, a quartic, over the stretch of `t` where the ray is
//! within its radius. Between consecutive entries and exits the active components are fixed and
//! `F - threshold` is one quartic: its first root there ([`crate::math::poly::roots_in`]), the
//! stretches taken in order, is the hit, exactly.

use super::{Candidate, LocalHit};
use crate::math::poly;
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};

/// A component along a ray: `q(t)`'s coefficients, its strength, where the ray enters and
/// leaves its sphere.
type Part = ([f64; 3], f64, f64, f64);

/// One component of a blob.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlobComponent {
    /// Centre.
    pub center: Vec3,
    /// The radius of its field (0 beyond it).
    pub radius: f32,
    /// Its field at the centre (negative: it takes away).
    pub strength: f32,
}

/// A blob: components whose fields add up, and the threshold of its surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Blob {
    /// The components.
    pub components: Vec<BlobComponent>,
    /// The surface is where the field equals this.
    pub threshold: f32,
}

impl Blob {
    /// The blob of `components` with surface `F = threshold`.
    pub fn new(components: Vec<BlobComponent>, threshold: f32) -> Blob {
        Blob {
            components,
            threshold,
        }
    }

    /// The field at `p`.
    pub fn field(&self, p: Vec3) -> f64 {
        self.components
            .iter()
            .map(|k| {
                let q = ((p - k.center).length_squared() / (k.radius * k.radius)) as f64;
                if q < 1.0 {
                    k.strength as f64 * (1.0 - q) * (1.0 - q)
                } else {
                    0.0
                }
            })
            .sum()
    }

    /// The first `t` in `(0, t_max)` where the field crosses the threshold.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let o = ray.o.to_array().map(|v| v as f64);
        let d = ray.d.to_array().map(|v| v as f64);
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        // each component's quadratic q(t) = |S + c t - c_i|^2 / r_i^2 and its stretch q < 1
        let mut parts: Vec<Part> = Vec::new();
        for k in &self.components {
            let f = [0, 1, 2].map(|j| o[j] - k.center[j] as f64);
            let r2 = (k.radius as f64).powi(2);
            let (a, b, c) = (dot(d, d) / r2, 2.0 * dot(d, f) / r2, dot(f, f) / r2);
            let disc = b * b - 4.0 * a * (c - 1.0);
            if !(disc > 0.0) || !(a > 0.0) {
                continue;
            }
            let h = disc.sqrt();
            let (t0, t1) = ((-b - h) / (2.0 * a), (-b + h) / (2.0 * a));
            if t1 <= 0.0 || t0 >= t_max as f64 {
                continue;
            }
            parts.push(([c, b, a], k.strength as f64, t0.max(0.0), t1));
        }
        if parts.is_empty() {
            return None;
        }
        // the entries and exits in order: between two of them the field is one quartic
        let mut cuts: Vec<f64> = parts.iter().flat_map(|p| [p.2, p.3]).collect();
        cuts.sort_by(f64::total_cmp);
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1].min(t_max as f64));
            if !(lo < hi) {
                continue;
            }
            let mid = 0.5 * (lo + hi);
            // the most the field can reach here, each adding component at its nearest point
            // (q is smallest at its vertex, or at an end): below the threshold, no root
            let most: f64 = parts
                .iter()
                .filter(|(_, s, t0, t1)| *s > 0.0 && *t0 <= mid && mid <= *t1)
                .map(|(q, s, _, _)| {
                    let tv = (-q[1] / (2.0 * q[2])).clamp(lo, hi);
                    let qmin = q[0] + tv * (q[1] + tv * q[2]);
                    s * (1.0 - qmin.max(0.0)).powi(2)
                })
                .sum();
            if most < self.threshold as f64 {
                continue;
            }
            // s (1 - q)^2 with 1 - q = u0 + u1 t + u2 t^2
            let mut poly = [-(self.threshold as f64), 0.0, 0.0, 0.0, 0.0];
            for (q, s, t0, t1) in parts.iter() {
                if *t0 <= mid && mid <= *t1 {
                    let (u0, u1, u2) = (1.0 - q[0], -q[1], -q[2]);
                    poly[0] += s * u0 * u0;
                    poly[1] += s * 2.0 * u0 * u1;
                    poly[2] += s * (u1 * u1 + 2.0 * u0 * u2);
                    poly[3] += s * 2.0 * u1 * u2;
                    poly[4] += s * u2 * u2;
                }
            }
            if let Some(&t) = poly::roots_in(&poly, lo, hi)
                .as_slice()
                .iter()
                .find(|&&t| t > 0.0)
            {
                let t = t as f32;
                if t > 0.0 && t < t_max {
                    return Some(Candidate::at(t));
                }
            }
        }
        None
    }

    /// The normal is the field's gradient reversed (the field falls outward), `sum 4 s_i
    /// (1 - q_i) (p - c_i) / r_i^2`; uv are `x` and `z` across the blob's box.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let mut g = Vec3::ZERO;
        for k in &self.components {
            let v = p - k.center;
            let r2 = k.radius * k.radius;
            let q = v.length_squared() / r2;
            if q < 1.0 {
                g += v * (4.0 * k.strength * (1.0 - q) / r2);
            }
        }
        let n = if g.length_squared() > 0.0 && g.is_finite() {
            g.normalize()
        } else {
            -ray.d.normalize()
        };
        let b = self.bounds();
        let e = (b.max - b.min).max(Vec3::splat(f32::MIN_POSITIVE));
        let uv = Vec2::new((p.x - b.min.x) / e.x, (p.z - b.min.z) / e.z);
        LocalHit::flat(c.t, p, n, uv).with_dpdu(orthonormal_basis(n).0)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// The box around the components that add (those that take away cannot reach beyond them).
    pub fn bounds(&self) -> Aabb {
        self.components
            .iter()
            .filter(|k| k.strength > 0.0)
            .fold(Aabb::EMPTY, |b, k| {
                b.union(Aabb {
                    min: k.center - Vec3::splat(k.radius),
                    max: k.center + Vec3::splat(k.radius),
                })
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::Sphere;

    fn comp(c: [f32; 3], radius: f32, strength: f32) -> BlobComponent {
        BlobComponent {
            center: Vec3::from(c),
            radius,
            strength,
        }
    }

    #[test]
    fn one_component_is_the_sphere_where_its_field_is_the_threshold() {
        // s (1 - d^2/r^2)^2 = th at d = r sqrt(1 - sqrt(th / s))
        let (r, s, th) = (1.5f32, 2.0f32, 0.5f32);
        let blob = Blob::new(vec![comp([0.2, -0.1, 0.3], r, s)], th);
        let sphere = Sphere::new(
            Vec3::new(0.2, -0.1, 0.3),
            r * (1.0 - (th / s).sqrt()).sqrt(),
        );
        let mut st = 0x1357_9bdf_2468_ace0u64;
        let mut u = || crate::shape::test_util::uniform(&mut st);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Vec3::new(u(), u(), u()) * 6.0 - Vec3::splat(3.0);
            let to = Vec3::new(u(), u(), u()) * 2.0 - Vec3::splat(1.0);
            let ray = Ray::new(o, (to - o).normalize());
            match (
                sphere.intersect(&ray, f32::INFINITY),
                blob.intersect(&ray, f32::INFINITY),
            ) {
                (Some(a), Some(b)) => {
                    assert!((a.t - b.t).abs() < 1e-4, "{ray:?}: {} vs {}", b.t, a.t);
                    assert!(a.ng.dot(b.ng) > 0.9999, "{:?} vs {:?}", b.ng, a.ng);
                    hits += 1;
                }
                (None, None) => {}
                (a, b) => panic!("{ray:?}: {b:?} vs {a:?}"),
            }
        }
        assert!(hits > 300, "{hits}");
    }

    #[test]
    fn merging_components_agree_with_a_dense_search_of_the_field() {
        let blob = Blob::new(
            vec![
                comp([-0.6, 0.0, 0.0], 1.0, 1.0),
                comp([0.6, 0.1, 0.0], 1.0, 1.0),
                comp([0.0, 0.8, 0.2], 0.8, 1.5),
                comp([0.0, 0.0, 0.0], 0.5, -0.8),
            ],
            0.4,
        );
        let mut st = 0x0f0f_1234_5678_9abcu64;
        let mut u = || crate::shape::test_util::uniform(&mut st);
        let mut hits = 0;
        for _ in 0..300 {
            let o = Vec3::new(u(), u(), u()) * 6.0 - Vec3::splat(3.0);
            let to = Vec3::new(u(), u(), u()) * 2.0 - Vec3::splat(1.0);
            let ray = Ray::new(o, (to - o).normalize());
            let above = |t: f32| blob.field(ray.at(t)) > blob.threshold as f64;
            let start = above(1e-6);
            let want = (1..80_000)
                .map(|i| i as f32 * 1e-4)
                .find(|&t| above(t) != start);
            let got = blob.hit(&ray, 8.0).map(|c| c.t);
            match (want, got) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() < 2e-4, "{ray:?}: {b} vs {a}");
                    hits += 1;
                }
                (None, None) => {}
                _ => panic!("{ray:?}: {got:?} vs {want:?}"),
            }
        }
        assert!(hits > 80, "{hits}");
    }
}
