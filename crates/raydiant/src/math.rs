//! Rays, boxes, transforms and the two laws of geometric optics the lecture uses
//! (`reflect`, `refract`), on glam's SIMD vectors.

pub mod poly;

pub use glam::{Affine3A, Mat3A, Vec2};

/// Points, directions and normals. glam's 16-byte aligned SIMD vector.
pub type Vec3 = glam::Vec3A;
/// Linear RGB radiance or reflectance.
pub type Color = glam::Vec3A;

/// The lecture's ray in parametric form: `r(t) = S + c t` (here `o + t d`), valid for `0 < t < t_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin `S`.
    pub o: Vec3,
    /// Direction `c`: unit length for rays in world space; an object-space ray keeps the
    /// scaled direction so that `t` means the same point in both spaces.
    pub d: Vec3,
    /// The moment in the shutter interval the ray samples (for motion blur).
    pub time: f32,
    /// How far along the ray a surface may be found: infinite, except for a camera ray whose
    /// camera has a far clipping plane (its `t` at that plane). Integrators pass it to
    /// [`Scene::intersect`](crate::scene::Scene::intersect) as the search's `t_max`.
    pub t_max: f32,
}

impl Ray {
    /// A ray from `o` along `d` (not normalised here) at time 0, reaching for ever.
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray {
            o,
            d,
            time: 0.0,
            t_max: f32::INFINITY,
        }
    }

    /// The same ray at moment `time`.
    pub fn at_time(mut self, time: f32) -> Ray {
        self.time = time;
        self
    }

    /// The point at parameter `t`: `o + t d`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Relative size of the offset that moves a spawned ray's origin off the surface it leaves.
pub const OFFSET_SCALE: f32 = 1.0 / 8192.0;

/// Asks the processor to bring `r`'s cache line in, without waiting for it: for memory read at
/// random a little later (an emissive mesh's triangle), so that the miss overlaps other work.
/// A hint only: no effect on any value, and none at all off x86-64.
#[inline(always)]
pub fn prefetch<T>(r: &T) {
    prefetch_address(r as *const T as usize);
}

/// The prefetch instruction itself, for any address.
#[inline(always)]
fn prefetch_address(address: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing into the program and cannot fault, whatever the address
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(address as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}

/// [`prefetch`] for every cache line of the `len` values from `r` (a node, a leaf's triangles):
/// the lines are asked for together, so their misses overlap each other and other work.
#[inline(always)]
pub fn prefetch_lines<T>(r: &T, len: usize) {
    let start = r as *const T as usize;
    let bytes = std::mem::size_of::<T>() * len;
    if bytes == 0 {
        return;
    }
    // from the line the first byte is on to the line the last byte is on
    let mut line = start & !63;
    while line < start + bytes {
        prefetch_address(line);
        line += 64;
    }
}

/// The lecture's "self-shadowing" problem: a shadow feeler (or any secondary ray) started exactly at
/// the hit point may hit the surface it starts on, because the point computed in floating point lies a
/// little above or below it. The cure is to move the start point a little, along the normal, to the
/// side the new ray goes. How far: floating-point error grows with the magnitude of the coordinates,
/// so the offset is scaled by the largest coordinate of the point (as pbrt does), not one fixed epsilon.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3, dir: Vec3) -> Vec3 {
    let eps = OFFSET_SCALE * (1.0 + p.abs().max_element());
    if n.dot(dir) < 0.0 {
        p - n * eps
    } else {
        p + n * eps
    }
}

/// The lecture's mirror direction: `reflect(dir, N) = (2 N . -dir) N + dir`.
/// The component of `dir` along `N` changes sign, the tangential part stays.
#[inline]
pub fn reflect(dir: Vec3, n: Vec3) -> Vec3 {
    n * (2.0 * n.dot(-dir)) + dir
}

/// The lecture's refraction direction. With `u` the unit incident direction, `n` the unit normal on
/// the incident side (`u . n < 0`) and `eta = n_i / n_r`, Snell's law `sin(theta_r) = eta sin(theta_i)`
/// and the decomposition of `u` and `T` into normal and tangential parts give
/// `T = eta u - (cos(theta_r) - eta cos(theta_i)) n`, with `cos(theta_i) = -u . n` and
/// `cos(theta_r) = sqrt(1 - eta^2 (1 - cos^2(theta_i)))`. When the root is imaginary there is no
/// refracted ray: total internal reflection, and `None` is returned.
#[inline]
pub fn refract(u: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -u.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    let cos_r = k.sqrt();
    Some(u * eta - n * (cos_r - eta * cos_i))
}

/// Two unit vectors that with `n` form a right-handed orthonormal frame (Duff et al. 2017).
pub fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = Vec3::new(b, sign + n.y * n.y * a, -n.y);
    (t, bt)
}

/// Shirley and Chiu's concentric map from the unit square to the unit disk: squares to rings,
/// so strata stay compact and areas keep their proportion (uniform in, uniform out).
pub fn concentric_disk(u: f32, v: f32) -> (f32, f32) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    // phi = pi/4 b / a, or pi/2 - pi/4 a / b: an angle within pi/4 of an axis, chosen without a
    // branch (which half a sample falls in is a coin toss the branch predictor loses), and its
    // cosine and sine by short polynomials
    // (the choices by bit masks: written as `if`s, the compiler made them branches)
    let keep = 0u32.wrapping_sub((a.abs() > b.abs()) as u32);
    let pick = |a: f32, b: f32| f32::from_bits((a.to_bits() & keep) | (b.to_bits() & !keep));
    let (r, ratio) = (pick(a, b), pick(b, a) / pick(a, b));
    let (s, c) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * ratio);
    let (rc, rs) = (r * c, r * s);
    (pick(rc, rs), pick(rs, rc))
}

/// `(sin x, cos x)` for `|x| <= pi / 4` by their Taylor series to `x^7` and `x^8` (the first
/// terms left out are below 3.2e-7 and 2.5e-8 there), for sampling.
#[inline]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    // the same series, summed by Estrin's scheme: pairs of terms in parallel, then combined
    // with x^4, so the dependency chain is three multiply-adds long rather than seven
    let x2 = x * x;
    let x4 = x2 * x2;
    let s = x * ((1.0 - x2 * (1.0 / 6.0)) + x4 * ((1.0 / 120.0) - x2 * (1.0 / 5040.0)));
    let c = (1.0 - x2 * 0.5) + x4 * ((1.0 / 24.0) - x2 * (1.0 / 720.0) + x4 * (1.0 / 40320.0));
    (s, c)
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The lowest corner.
    pub min: Vec3,
    /// The highest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of `union`.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    /// A box that holds everything (for unbounded shapes such as the infinite plane).
    pub const INFINITE: Aabb = Aabb {
        min: Vec3::splat(f32::NEG_INFINITY),
        max: Vec3::splat(f32::INFINITY),
    };

    /// The smallest box holding every point.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.grow(p))
    }

    /// The box grown to hold `p`.
    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box holding both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// True when every coordinate is finite (the box of an infinite plane is not).
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// The box around this box's eight corners after `m`.
    pub fn transformed(&self, m: &Affine3A) -> Aabb {
        if !self.is_finite() {
            return Aabb::INFINITE;
        }
        let mut b = Aabb::EMPTY;
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            b = b.grow(m.transform_point3a(c));
        }
        b
    }

    /// Slab test: does the ray meet the box for some `t` in `[0, t_max]`? `inv_d` is `1 / ray.d`
    /// (infinite for a zero component). A ray with a NaN origin or direction never gets through. The
    /// one NaN an honest ray makes, `0 * inf` for an axis-parallel ray that starts exactly on a slab
    /// plane, means the ray runs inside that plane: the axis then does not limit `t`.
    #[inline]
    pub fn hit(&self, o: Vec3, inv_d: Vec3, t_max: f32) -> bool {
        if o.is_nan() || inv_d.is_nan() {
            return false;
        }
        let t0 = (self.min - o) * inv_d;
        let t1 = (self.max - o) * inv_d;
        let mut t_near = 0.0f32;
        let mut t_far = t_max;
        for a in 0..3 {
            let (lo, hi) = if t0[a] <= t1[a] {
                (t0[a], t1[a])
            } else if t1[a] < t0[a] {
                (t1[a], t0[a])
            } else {
                continue; // a NaN: parallel and on the plane
            };
            t_near = t_near.max(lo);
            t_far = t_far.min(hi);
        }
        t_near <= t_far
    }
}

/// An affine transform with its inverse and the matrix that carries normals (the inverse transpose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Object to world.
    pub m: Affine3A,
    /// World to object (the inverse of `m`).
    pub inv: Affine3A,
    normal: Mat3A,
    /// The matrix's determinant is negative: it turns a frame over (a mirror).
    mirrors: bool,
}

impl Transform {
    /// `None` where `m` is singular (cannot be inverted) or not finite.
    pub fn new(m: Affine3A) -> Option<Transform> {
        let det = m.matrix3.determinant();
        if !det.is_finite() || det.abs() < 1e-12 || !m.translation.is_finite() {
            return None;
        }
        let inv = m.inverse();
        Some(Transform {
            m,
            inv,
            normal: inv.matrix3.transpose(),
            mirrors: det < 0.0,
        })
    }

    /// Whether it turns a frame over (a negative determinant: a mirror), computed once.
    #[inline]
    pub fn mirrors(&self) -> bool {
        self.mirrors
    }

    /// The transform that changes nothing.
    pub fn identity() -> Transform {
        Transform::new(Affine3A::IDENTITY).expect("the identity is invertible")
    }

    /// The ray in object space. The direction is not renormalised, so `t` is shared.
    #[inline]
    pub fn ray_to_local(&self, r: &Ray) -> Ray {
        Ray::new(
            self.inv.transform_point3a(r.o),
            self.inv.transform_vector3a(r.d),
        )
        .at_time(r.time)
    }

    /// The transform between `self` (at `s = 0`) and `end` (at `s = 1`): scale and translation
    /// interpolated linearly, rotation along the shortest arc (slerp), as pbrt's animated
    /// transforms do. `None` if the blend is singular.
    pub fn lerp(&self, end: &Transform, s: f32) -> Option<Transform> {
        let (s0, r0, t0) = self.m.to_scale_rotation_translation();
        let (s1, r1, t1) = end.m.to_scale_rotation_translation();
        let m = Affine3A::from_scale_rotation_translation(
            s0.lerp(s1, s),
            r0.slerp(r1, s),
            t0.lerp(t1, s),
        );
        Transform::new(m)
    }

    /// A point carried from object to world.
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.m.transform_point3a(p)
    }

    /// A direction along the surface (a tangent) is carried by the matrix itself.
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3a(v)
    }

    /// A normal is carried by the inverse transpose, so that it stays perpendicular to the surface.
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        (self.normal * n).normalize()
    }
}

/// Rec. 709's weights of linear red, green and blue in relative luminance.
pub const LUMINANCE_WEIGHTS: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Relative luminance of linear sRGB (Rec. 709 weights).
#[inline]
pub fn luminance(c: Color) -> f32 {
    // (each weight as f32 is the f32 nearest its decimal, as a literal would be)
    let [r, g, b] = LUMINANCE_WEIGHTS.map(|w| w as f32);
    r * c.x + g * c.y + b * c.z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_sin_cos_matches_libm() {
        for i in 0..=1000 {
            let x = (i as f32 / 500.0 - 1.0) * std::f32::consts::FRAC_PI_4;
            let (s, c) = sin_cos_quarter(x);
            assert!(
                (s - x.sin()).abs() < 4e-7 && (c - x.cos()).abs() < 2e-7,
                "{x}"
            );
        }
    }

    fn unit(x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(x, y, z).normalize()
    }

    #[test]
    fn reflect_mirrors_the_normal_component() {
        let d = unit(1.0, -1.0, 0.0);
        let r = reflect(d, Vec3::Y);
        assert!((r - unit(1.0, 1.0, 0.0)).length() < 1e-6);
        assert!((r.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn refract_obeys_snell_law() {
        let n = Vec3::Y;
        for deg in [0.0f32, 10.0, 30.0, 45.0, 60.0, 80.0, 89.0] {
            let th = deg.to_radians();
            let u = Vec3::new(th.sin(), -th.cos(), 0.0);
            let (n1, n2) = (1.0, 1.5);
            let t = refract(u, n, n1 / n2).expect("air to glass always refracts");
            assert!((t.length() - 1.0).abs() < 1e-5, "unit length");
            let sin_t = t.cross(-n).length();
            assert!((n1 * th.sin() - n2 * sin_t).abs() < 1e-5, "Snell at {deg}");
            assert!(t.dot(n) < 0.0, "goes through the surface");
            // incident, normal and refracted ray lie in one plane
            assert!(t.z.abs() < 1e-6);
        }
    }

    #[test]
    fn total_internal_reflection_past_the_critical_angle() {
        let n = Vec3::Y;
        let eta = 1.5f32; // glass to air
        let critical = (1.0 / eta).asin().to_degrees();
        for deg in [critical - 1.0, critical - 0.1] {
            let th = deg.to_radians();
            let u = Vec3::new(th.sin(), -th.cos(), 0.0);
            assert!(refract(u, n, eta).is_some(), "below critical at {deg}");
        }
        for deg in [critical + 0.1, critical + 5.0, 89.0] {
            let th = deg.to_radians();
            let u = Vec3::new(th.sin(), -th.cos(), 0.0);
            assert!(refract(u, n, eta).is_none(), "TIR at {deg}");
        }
    }

    #[test]
    fn concentric_disk_is_uniform() {
        // 64 x 64 strata: the mean radius squared of a uniform unit disk is 1/2
        let n = 64;
        let mut r2 = 0.0;
        for i in 0..n {
            for j in 0..n {
                let (x, y) =
                    concentric_disk((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                assert!(x * x + y * y <= 1.0 + 1e-6);
                r2 += x * x + y * y;
            }
        }
        assert!((r2 / (n * n) as f32 - 0.5).abs() < 1e-3);
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z, unit(1.0, 2.0, -3.0)] {
            let (t, b) = orthonormal_basis(n);
            assert!(t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
            assert!((t.cross(b) - n).length() < 1e-5, "right-handed");
        }
    }

    #[test]
    fn slab_test_handles_axis_parallel_rays() {
        let b = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let o = Vec3::new(0.5, 0.5, -5.0);
        assert!(b.hit(o, Vec3::Z.recip(), f32::INFINITY));
        assert!(!b.hit(o, (-Vec3::Z).recip(), f32::INFINITY));
        assert!(!b.hit(o, Vec3::Z.recip(), 3.0), "t_max before the box");
        // origin on a slab plane with a zero direction component gives 0 * inf = NaN
        let o = Vec3::new(1.0, 0.0, -5.0);
        assert!(b.hit(o, Vec3::Z.recip(), f32::INFINITY));
        let o = Vec3::new(2.0, 0.0, -5.0);
        assert!(!b.hit(o, Vec3::Z.recip(), f32::INFINITY));
        // NaN never lets a ray through
        let nan = Vec3::new(f32::NAN, 0.0, -5.0);
        assert!(!b.hit(nan, Vec3::Z.recip(), f32::INFINITY));
        assert!(!b.hit(Vec3::ZERO, Vec3::splat(f32::NAN), f32::INFINITY));
    }

    #[test]
    fn offset_moves_to_the_side_of_the_new_ray() {
        let p = Vec3::new(100.0, 0.0, 0.0);
        let up = offset_ray_origin(p, Vec3::Y, Vec3::Y);
        let down = offset_ray_origin(p, Vec3::Y, -Vec3::Y);
        assert!(up.y > 0.0 && down.y < 0.0);
        assert!(
            up.y > offset_ray_origin(Vec3::ZERO, Vec3::Y, Vec3::Y).y,
            "scales with |p|"
        );
    }
}
