//! The shapes a ray can hit, one file each, each with the lecture's derivation beside its code.
//!
//! Every shape is intersected in its own coordinates ("object space"); an [`crate::scene::Object`]
//! carries the transform that places it in the world.

mod blob;
mod csg;
mod cuboid;
mod cylinder;
mod disk;
mod heightfield;
mod implicit;
mod lathe;
mod mesh;
mod plane;
mod polygon;
mod quad;
mod sphere;
mod torus;
mod triangle;

pub use blob::{Blob, BlobComponent};
pub use csg::{open_surface, Csg, CsgLeaf, CsgNode, CsgOp, MAX_CROSSINGS};
pub use cuboid::Cuboid;
pub use cylinder::Cylinder;
pub use disk::Disk;
pub use heightfield::{HeightSource, Heightfield, MAX_SAMPLES};
pub use implicit::{Implicit, MAX_EVALUATIONS, MAX_STEPS};
pub use lathe::Lathe;
pub use mesh::{Mesh, MeshData};
pub(crate) use mesh::{Ray4, Tri4};
pub use plane::Plane;
pub use polygon::Polygon;
pub use quad::Quad;
pub use sphere::Sphere;
pub use torus::Torus;
pub use triangle::{moller_trumbore_edges, Triangle};

use crate::math::{Aabb, Ray, Vec2, Vec3};
use std::sync::Arc;

/// What a shape reports about the nearest hit, in its own coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalHit {
    /// Ray parameter of the hit: the point is `ray.o + t ray.d`.
    pub t: f32,
    /// The hit point.
    pub p: Vec3,
    /// Geometric normal, unit length, pointing out of a solid (or along the surface's own normal).
    pub ng: Vec3,
    /// Shading normal (interpolated vertex normals for a triangle), on the same side as `ng`.
    pub ns: Vec3,
    /// Surface coordinates.
    pub uv: Vec2,
    /// The direction in which `u` grows on the surface, `dp/du` (not unit length): the tangent
    /// that orients a normal map. A shape without a meaningful one gives any tangent.
    pub dpdu: Vec3,
    /// The direction in which `v` grows, `dp/dv` (not unit length): what a bump map's slope in
    /// `v` tilts the normal by. Exact on quads, triangles and meshes; elsewhere a unit tangent
    /// perpendicular to `dpdu`'s default.
    pub dpdv: Vec3,
}

impl LocalHit {
    /// A hit whose shading normal is its geometric normal (and some tangent).
    pub fn flat(t: f32, p: Vec3, n: Vec3, uv: Vec2) -> LocalHit {
        let (s, t2) = crate::math::orthonormal_basis(n);
        LocalHit {
            t,
            p,
            ng: n,
            ns: n,
            uv,
            dpdu: s,
            dpdv: t2,
        }
    }

    /// The same hit with `dpdv` given (kept as it was when `d` is zero or not finite).
    pub fn with_dpdv(mut self, d: Vec3) -> LocalHit {
        if d.length_squared() > 0.0 && d.is_finite() {
            self.dpdv = d;
        }
        self
    }

    /// The same hit with `dpdu` given (kept as it was when `d` is zero or not finite).
    pub fn with_dpdu(mut self, d: Vec3) -> LocalHit {
        if d.length_squared() > 0.0 && d.is_finite() {
            self.dpdu = d;
        }
        self
    }
}

/// A hit found by [`Shape::hit`]: enough to rebuild the surface details with [`Shape::surface`]
/// once the nearest hit over all shapes is known (most hits a ray finds are not the nearest, and
/// their normals and uv would be wasted work).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Distance along the ray.
    pub t: f32,
    /// Shape-specific coordinates of the hit (a triangle's barycentrics, a quad's edge coordinates).
    pub u: f32,
    /// The second shape-specific coordinate.
    pub v: f32,
    /// Which part of the shape was hit (a cylinder's side or caps, a box's slab axis).
    pub part: u32,
}

impl Candidate {
    /// A hit at `t` with no coordinates.
    #[inline]
    pub fn at(t: f32) -> Candidate {
        Candidate {
            t,
            u: 0.0,
            v: 0.0,
            part: 0,
        }
    }
}

/// Every kind of shape: a closed set, so an enum (no virtual call per ray).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A disk or annulus.
    Disk(Disk),
    /// A cylinder.
    Cylinder(Cylinder),
    /// A triangle.
    Triangle(Triangle),
    /// A convex polygon.
    Polygon(Polygon),
    /// A parallelogram.
    Quad(Quad),
    /// An axis-aligned box.
    Cuboid(Cuboid),
    /// A triangle mesh, shared by every object that places it.
    Mesh(Arc<Mesh>),
    /// A torus.
    Torus(Torus),
    /// An implicit surface `F(x, y, z) = 0` in a box.
    Implicit(Implicit),
    /// A surface of revolution.
    Lathe(Lathe),
    /// A blob (metaballs).
    Blob(Blob),
    /// Solids combined by union, intersection and difference.
    Csg(Arc<Csg>),
    /// A height field (a terrain), shared by every object that places it.
    Heightfield(Arc<Heightfield>),
}

impl Shape {
    /// The nearest hit with `0 < t < t_max`, if any: only the ray parameter and what
    /// [`Shape::surface`] needs.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        // The sphere's and the plane's tests are a few lines: written out where they are called,
        // they skip the call into the whole match (its saved registers and its chain of
        // compares on the enum's tag were half of a sphere test's instructions).
        match self {
            Shape::Sphere(s) => s.hit(ray, t_max),
            Shape::Plane(s) => s.hit(ray, t_max),
            s => s.hit_any(ray, t_max),
        }
    }

    /// [`Shape::hit`] for every shape, not inlined.
    #[inline(never)]
    fn hit_any(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        match self {
            Shape::Sphere(s) => s.hit(ray, t_max),
            Shape::Plane(s) => s.hit(ray, t_max),
            Shape::Disk(s) => s.hit(ray, t_max),
            Shape::Cylinder(s) => s.hit(ray, t_max),
            Shape::Triangle(s) => s.hit(ray, t_max),
            Shape::Polygon(s) => s.hit(ray, t_max),
            Shape::Quad(s) => s.hit(ray, t_max),
            Shape::Cuboid(s) => s.hit(ray, t_max),
            Shape::Mesh(s) => s.hit(ray, t_max),
            Shape::Torus(s) => s.hit(ray, t_max),
            Shape::Implicit(s) => s.hit(ray, t_max),
            Shape::Lathe(s) => s.hit(ray, t_max),
            Shape::Blob(s) => s.hit(ray, t_max),
            Shape::Csg(s) => s.hit(ray, t_max),
            Shape::Heightfield(s) => s.hit(ray, t_max),
        }
    }

    /// [`Shape::surface`], with the uv worked out only if `uv`: a sphere's need an `atan2`
    /// and an `acos`, which a material without uv-dependent textures never reads (they are
    /// zero then).
    #[inline]
    pub fn surface_with(&self, ray: &Ray, c: &Candidate, uv: bool) -> LocalHit {
        match self {
            Shape::Sphere(s) => s.surface_with(ray, c, uv),
            s => s.surface(ray, c),
        }
    }

    /// Point, normals and uv of a hit that [`Shape::hit`] found for the same ray.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        match self {
            Shape::Sphere(s) => s.surface(ray, c),
            Shape::Plane(s) => s.surface(ray, c),
            Shape::Disk(s) => s.surface(ray, c),
            Shape::Cylinder(s) => s.surface(ray, c),
            Shape::Triangle(s) => s.surface(ray, c),
            Shape::Polygon(s) => s.surface(ray, c),
            Shape::Quad(s) => s.surface(ray, c),
            Shape::Cuboid(s) => s.surface(ray, c),
            Shape::Mesh(s) => s.surface(ray, c),
            Shape::Torus(s) => s.surface(ray, c),
            Shape::Implicit(s) => s.surface(ray, c),
            Shape::Lathe(s) => s.surface(ray, c),
            Shape::Blob(s) => s.surface(ray, c),
            Shape::Csg(s) => s.surface(ray, c),
            Shape::Heightfield(s) => s.surface(ray, c),
        }
    }

    /// Is the shape hit anywhere in `(0, t_max)`? (A mesh stops at the first triangle it finds.)
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        match self {
            Shape::Mesh(m) => m.occluded(ray, t_max),
            s => s.hit(ray, t_max).is_some(),
        }
    }

    /// The nearest hit with `0 < t < t_max` and its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the shape in its own coordinates ([`Aabb::INFINITE`] for the plane).
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Sphere(s) => s.bounds(),
            Shape::Plane(_) => Aabb::INFINITE,
            Shape::Disk(s) => s.bounds(),
            Shape::Cylinder(s) => s.bounds(),
            Shape::Triangle(s) => s.bounds(),
            Shape::Polygon(s) => s.bounds(),
            Shape::Quad(s) => s.bounds(),
            Shape::Cuboid(s) => s.bounds(),
            Shape::Mesh(s) => s.bounds(),
            Shape::Torus(s) => s.bounds(),
            Shape::Implicit(s) => s.bounds(),
            Shape::Lathe(s) => s.bounds(),
            Shape::Blob(s) => s.bounds(),
            Shape::Csg(s) => s.bounds(),
            Shape::Heightfield(s) => s.bounds(),
        }
    }

    /// Why the shape cannot be rendered, if it cannot: a degenerate triangle, quad or box, a
    /// disk whose hole is as large as itself, a cylinder with no axis. (A shape's numbers are
    /// finite and its radii positive by the front end's types; these are what only the shape
    /// as a whole can tell.)
    pub fn check(&self) -> Result<(), String> {
        match self {
            Shape::Disk(d) if d.inner_radius >= d.radius => Err(format!(
                "inner_radius {} must be less than radius {}",
                d.inner_radius, d.radius
            )),
            Shape::Cylinder(c) if c.base == c.top => Err(format!(
                "base and top are the same point {:?}",
                c.base.to_array()
            )),
            Shape::Triangle(t) if !(t.double_area() > 0.0) => Err(format!(
                "degenerate (no area): vertices {:?}",
                [t.a, t.b, t.c].map(|v| v.to_array())
            )),
            Shape::Quad(q) if !(q.edge_u.cross(q.edge_v).length_squared() > 0.0) => Err(format!(
                "edge_u {:?} and edge_v {:?} are parallel or zero",
                q.edge_u.to_array(),
                q.edge_v.to_array()
            )),
            Shape::Cuboid(b) if !((b.max - b.min).min_element() > 0.0) => Err(format!(
                "min {:?} and max {:?} give a box with no volume",
                b.min.to_array(),
                b.max.to_array()
            )),
            Shape::Mesh(m) if m.triangle_count() == 0 => Err("has no triangles".into()),
            Shape::Implicit(i) if !(i.max - i.min).cmpgt(Vec3::ZERO).all() => Err(format!(
                "min {:?} and max {:?} give a box with no volume",
                i.min.to_array(),
                i.max.to_array()
            )),
            Shape::Blob(b) if !b.components.iter().any(|k| k.strength > 0.0) => {
                Err("has no component of positive strength: nothing reaches the threshold".into())
            }
            Shape::Blob(b) if !(b.threshold > 0.0) => Err(format!(
                "threshold {}: must be above 0 (the field is 0 far from every component)",
                b.threshold
            )),
            Shape::Torus(t) if !(t.minor_radius < t.major_radius) => Err(format!(
                "minor_radius {} must be less than major_radius {} (a torus whose tube crosses its axis)",
                t.minor_radius, t.major_radius
            )),
            _ => Ok(()),
        }
    }

    /// The kinds of shape in the order of the enum (and of raydiant's scene format).
    pub const ORDER: [&'static str; 16] = [
        "sphere",
        "plane",
        "disk",
        "cylinder",
        "triangle",
        "polygon",
        "quad",
        "box",
        "torus",
        "implicit",
        "sdf",
        "lathe",
        "blob",
        "heightfield",
        "mesh",
        "csg",
    ];

    /// The name used in scene files and messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere(_) => "sphere",
            Shape::Plane(_) => "plane",
            Shape::Disk(_) => "disk",
            Shape::Cylinder(_) => "cylinder",
            Shape::Triangle(_) => "triangle",
            Shape::Polygon(_) => "polygon",
            Shape::Quad(_) => "quad",
            Shape::Cuboid(_) => "box",
            Shape::Mesh(_) => "mesh",
            Shape::Torus(_) => "torus",
            Shape::Implicit(i) if i.lipschitz.is_some() => "sdf",
            Shape::Implicit(_) => "implicit",
            Shape::Lathe(_) => "lathe",
            Shape::Blob(_) => "blob",
            Shape::Csg(_) => "csg",
            Shape::Heightfield(_) => "heightfield",
        }
    }
}

/// The two real roots `t0 <= t1` of `a t^2 + 2 b t + c = 0` (note the half `b`), or `None`.
///
/// The textbook `(-b +- sqrt(b^2 - a c)) / a` loses every digit to cancellation in the root where
/// `-b` and the square root nearly cancel. Instead take the root where they add,
/// `q = -(b + sign(b) sqrt(b^2 - a c))`, and get the other from the product of the roots,
/// `t0 t1 = c / a`: `t = q / a` and `t = c / q` (Numerical Recipes 5.6). The caller passes the
/// discriminant `b^2 - a c` because it can often compute it more accurately than by subtraction.
#[inline]
pub(crate) fn solve_quadratic(a: f32, b: f32, c: f32, discriminant: f32) -> Option<(f32, f32)> {
    if !(discriminant >= 0.0) || a == 0.0 {
        return None;
    }
    let q = -(b + discriminant.sqrt().copysign(b));
    if q == 0.0 {
        // b == 0 and discriminant == 0: the double root at 0
        return Some((0.0, 0.0));
    }
    let (t0, t1) = (q / a, c / q);
    Some(if t0 <= t1 { (t0, t1) } else { (t1, t0) })
}

/// The nearer of two roots that lies in `(0, t_max)`.
#[inline]
pub(crate) fn nearest_root(roots: (f32, f32), t_max: f32) -> Option<f32> {
    let (t0, t1) = roots;
    if t0 > 0.0 && t0 < t_max {
        Some(t0)
    } else if t1 > 0.0 && t1 < t_max {
        Some(t1)
    } else {
        None
    }
}

/// Ray-plane parameter for the plane `n . x = k`: substituting `x = o + t d` gives
/// `t = (k - n . o) / (n . d)`. `None` for a ray parallel to the plane or outside `(0, t_max)`.
#[inline]
pub(crate) fn plane_t(ray: &Ray, n: Vec3, k: f32, t_max: f32) -> Option<f32> {
    let denom = n.dot(ray.d);
    if denom == 0.0 {
        return None;
    }
    let t = (k - n.dot(ray.o)) / denom;
    (t > 0.0 && t < t_max).then_some(t)
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::*;

    pub fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Vec3::from(o), Vec3::from(d).normalize())
    }

    /// A small deterministic generator (xorshift) for the shapes' random-ray tests: a number
    /// in `[0, 1)` from `state`, which it advances.
    pub fn uniform(state: &mut u64) -> f32 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    pub fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
        (a - b).length() < eps
    }

    /// The hit point lies where the ray says, and the normals are unit length.
    pub fn check_hit(r: &Ray, h: &LocalHit) {
        assert!(
            close(r.at(h.t), h.p, 1e-4 * (1.0 + h.p.length())),
            "p = o + t d"
        );
        assert!((h.ng.length() - 1.0).abs() < 1e-4, "unit ng");
        assert!((h.ns.length() - 1.0).abs() < 1e-4, "unit ns");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_is_accurate_for_both_roots() {
        // roots 1e-4 and 1e4: the naive formula loses the small one in f32
        let (a, b, c) = (1.0f32, -(1e4 + 1e-4) / 2.0, 1.0);
        let (t0, t1) = solve_quadratic(a, b, c, b * b - a * c).unwrap();
        assert!((t0 - 1e-4).abs() / 1e-4 < 1e-3, "{t0}");
        assert!((t1 - 1e4).abs() / 1e4 < 1e-5, "{t1}");
        assert!(solve_quadratic(1.0, 0.0, 1.0, -1.0).is_none());
        assert!(solve_quadratic(1.0, 0.0, 1.0, f32::NAN).is_none());
    }
}
