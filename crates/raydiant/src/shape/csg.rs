//! Constructive solid geometry: solids combined by union, intersection and difference, each a
//! tree of closed solids (and half-spaces) whose surface is where membership changes.
//!
//! A ray's nearest hit on a combination is not the nearest hit of any child: in `A - B` the
//! ray may enter `A` inside `B`, where nothing is; the surface it meets is `B`'s far side. So a
//! ray is followed along its whole line through each child: the *spans* of `t` where the line is
//! inside (every crossing found, from outside the child's bounds on), and the spans combine as
//! sets do (union, intersection, difference of intervals). The combination's surface is at the
//! ends of its spans; the nearest end after `t = 0` is the hit, whether the ray starts outside
//! (the first span's start), inside (the end of the span holding 0) or in a hole.
//!
//! A child's crossings are found with its own nearest-hit test, stepping the ray's origin along
//! the line past each one, and each is an entry or an exit by the side its outward normal faces
//! (`d . n < 0`: entering). Crossings that disagree with the parity (an entry while inside: a
//! ray through the edge two triangles share, or a tangent root counted once) are dropped, so the
//! spans stay a valid alternation whatever the child's numerics report. Where the combined solid
//! is bounded by a subtracted child, the child's surface faces the other way: the normal is
//! turned (`flip`).

use super::{solve_quadratic, Candidate, LocalHit, Shape};
use crate::math::{Aabb, Ray, Transform};
use smallvec::SmallVec;

/// A solid's spans along a line: a convex one has one, most a few (on the stack).
type Spans = SmallVec<[Span; 4]>;

/// How a CSG node combines its children.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOp {
    /// Inside any child.
    Union,
    /// Inside every child.
    Intersection,
    /// Inside the first child and no other.
    Difference,
}

impl CsgOp {
    /// The name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            CsgOp::Union => "union",
            CsgOp::Intersection => "intersection",
            CsgOp::Difference => "difference",
        }
    }

    fn combine(self, a: bool, b: bool) -> bool {
        match self {
            CsgOp::Union => a || b,
            CsgOp::Intersection => a && b,
            CsgOp::Difference => a && !b,
        }
    }
}

/// A solid at the leaves of a CSG tree, in the tree's coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct CsgLeaf {
    /// The closed solid (or a plane: the half-space behind its normal).
    pub shape: Shape,
    /// Leaf to tree coordinates (every node's transform on the way down, composed).
    pub transform: Option<Transform>,
    /// Index into the scene's materials.
    pub material: u32,
}

/// A node of the tree: a leaf (by index) or an operation on children.
#[derive(Clone, Debug, PartialEq)]
pub enum CsgNode {
    /// [`Csg::leaves`]`[i]`.
    Leaf(u32),
    /// An operation on two or more children (a difference takes the first minus the rest).
    Op(CsgOp, Vec<CsgNode>),
}

/// A CSG tree: its leaves and how they combine.
#[derive(Clone, Debug, PartialEq)]
pub struct Csg {
    /// The solids, in the order the tree names them.
    pub leaves: Vec<CsgLeaf>,
    /// The combination.
    pub root: CsgNode,
    bounds: Aabb,
}

/// The most surfaces followed through one leaf along a line (a closed mesh crossed this many
/// times by one line is beyond any scene; past them the line stays inside or outside as it was).
pub const MAX_CROSSINGS: usize = 512;

/// Where a span begins or ends: a crossing of one leaf's surface, or an end of the line.
#[derive(Clone, Copy, Debug, PartialEq)]
struct End {
    /// Along the ray (infinite at an end of the line).
    t: f32,
    /// The leaf whose surface this is; `u32::MAX` for none.
    leaf: u32,
    /// Whether the line enters the leaf here.
    enter: bool,
}

const NO_LEAF: u32 = u32::MAX;

/// A stretch of the line inside a solid, `from.t <= to.t`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Span {
    from: End,
    to: End,
}

/// A leaf's crossing as its own nearest-hit test found it: on the ray moved to `shift`.
#[derive(Clone, Copy, Debug)]
struct Crossing {
    shift: f32,
    c: Candidate,
    t: f32,
    enter: bool,
}

impl Csg {
    /// The tree over `leaves`, or what is wrong: a node with fewer than two children, a leaf
    /// index out of range, or a leaf that is not a closed solid.
    pub fn new(leaves: Vec<CsgLeaf>, root: CsgNode) -> Result<Csg, String> {
        fn check(n: &CsgNode, count: usize) -> Result<(), String> {
            match n {
                CsgNode::Leaf(i) if *i as usize >= count => Err(format!("no leaf {i}")),
                CsgNode::Leaf(_) => Ok(()),
                CsgNode::Op(op, kids) if kids.len() < 2 => Err(format!(
                    "a {} of {} child: a CSG node takes at least two",
                    op.name(),
                    kids.len()
                )),
                CsgNode::Op(_, kids) => kids.iter().try_for_each(|k| check(k, count)),
            }
        }
        check(&root, leaves.len())?;
        for (i, l) in leaves.iter().enumerate() {
            if let Some(why) = open_surface(&l.shape) {
                return Err(format!("leaf {i} is {why}"));
            }
        }
        let mut csg = Csg {
            leaves,
            root,
            bounds: Aabb::EMPTY,
        };
        csg.bounds = csg.node_bounds(&csg.root);
        Ok(csg)
    }

    fn leaf_bounds(&self, i: u32) -> Aabb {
        let l = &self.leaves[i as usize];
        let b = l.shape.bounds();
        match &l.transform {
            Some(t) if b.is_finite() => b.transformed(&t.m),
            _ => b,
        }
    }

    /// A union holds its children's boxes; an intersection lies in every child's; a
    /// difference in its first child's.
    fn node_bounds(&self, n: &CsgNode) -> Aabb {
        match n {
            CsgNode::Leaf(i) => self.leaf_bounds(*i),
            CsgNode::Op(CsgOp::Union, kids) => kids
                .iter()
                .fold(Aabb::EMPTY, |b, k| b.union(self.node_bounds(k))),
            CsgNode::Op(CsgOp::Intersection, kids) => kids.iter().fold(Aabb::INFINITE, |b, k| {
                let c = self.node_bounds(k);
                Aabb {
                    min: b.min.max(c.min),
                    max: b.max.min(c.max),
                }
            }),
            CsgNode::Op(CsgOp::Difference, kids) => self.node_bounds(&kids[0]),
        }
    }

    /// A box around the combination.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The material of the leaf a hit is on.
    pub fn material_at(&self, c: &Candidate) -> u32 {
        self.leaves[(c.part >> 1) as usize].material
    }

    /// The nearest end of a span of the combination in `(0, t_max)`: the hit. `part` holds
    /// the leaf and whether its normal turns.
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        // the scene's BVH leaves hold a few objects each: a ray that misses this one's box
        // must not pay for its spans
        if self.bounds.is_finite() && !self.bounds.hit(ray.o, ray.d.recip(), t_max) {
            return None;
        }
        let spans = self.spans(&self.root, ray);
        for s in &spans {
            for (e, starts) in [(s.from, true), (s.to, false)] {
                if e.leaf != NO_LEAF && e.t > 0.0 && e.t < t_max {
                    // entering the combination where the leaf is left (or the reverse): the
                    // leaf's outward normal points into the combination
                    let flip = (e.enter != starts) as u32;
                    return Some(Candidate {
                        t: e.t,
                        u: 0.0,
                        v: 0.0,
                        part: e.leaf << 1 | flip,
                    });
                }
                if e.t >= t_max {
                    return None;
                }
            }
        }
        None
    }

    /// The surface at a hit: the leaf's crossing at the same `t` found again (the same
    /// arithmetic, so the same bits), its surface carried to the tree's coordinates, turned
    /// where the leaf was subtracted.
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let i = c.part >> 1;
        let leaf = &self.leaves[i as usize];
        let local = leaf
            .transform
            .as_ref()
            .map_or(*ray, |t| t.ray_to_local(ray));
        let mut found = None;
        self.crossings(i, &local, |x| {
            if x.t == c.t {
                found = Some(x);
            }
        });
        let mut h = match found {
            Some(x) => {
                let moved = Ray::new(local.o + local.d * x.shift, local.d).at_time(ray.time);
                let mut h = leaf.shape.surface(&moved, &x.c);
                h.t = c.t;
                h
            }
            // (not reached: the crossing was found once)
            None => LocalHit::flat(c.t, local.at(c.t), -local.d.normalize(), Default::default()),
        };
        if let Some(t) = &leaf.transform {
            h = LocalHit {
                t: h.t,
                p: t.point(h.p),
                ng: t.normal(h.ng),
                ns: t.normal(h.ns),
                uv: h.uv,
                dpdu: t.vector(h.dpdu),
                dpdv: t.vector(h.dpdv),
            };
        }
        if c.part & 1 == 1 {
            h.ng = -h.ng;
            h.ns = -h.ns;
        }
        h
    }

    /// The spans of a node along the whole line of `ray`, in order.
    fn spans(&self, n: &CsgNode, ray: &Ray) -> Spans {
        match n {
            CsgNode::Leaf(i) => self.leaf_spans(*i, ray),
            CsgNode::Op(op, kids) => {
                let mut acc = self.spans(&kids[0], ray);
                let mut next = Spans::new();
                for k in &kids[1..] {
                    if acc.is_empty() && *op != CsgOp::Union {
                        break;
                    }
                    let b = self.spans(k, ray);
                    if b.is_empty() {
                        // (nothing joins a union or is taken from a difference; an
                        // intersection with nothing is empty)
                        if *op == CsgOp::Intersection {
                            acc.clear();
                        }
                        continue;
                    }
                    combine(*op, &acc, &b, &mut next);
                    std::mem::swap(&mut acc, &mut next);
                }
                acc
            }
        }
    }

    /// Every crossing of leaf `i`'s surface along the line of `local` (in the leaf's own
    /// coordinates), in order along the line, entries and exits alternating from outside.
    fn crossings(&self, i: u32, local: &Ray, mut each: impl FnMut(Crossing)) {
        let leaf = &self.leaves[i as usize];
        let at = |c: Candidate, enter: bool| Crossing {
            shift: 0.0,
            t: c.t,
            c,
            enter,
        };
        // the convex solids' one span, and a half-space's one crossing, in closed form
        match &leaf.shape {
            Shape::Plane(p) => {
                // a half-space: one crossing, or the whole line in or out
                let dn = local.d.dot(p.normal);
                if dn != 0.0 {
                    let t = (p.point - local.o).dot(p.normal) / dn;
                    each(at(Candidate::at(t), dn < 0.0));
                }
                return;
            }
            Shape::Sphere(_) | Shape::Cuboid(_) | Shape::Cylinder(_) => {
                if let Some((a, b)) = convex_span(&leaf.shape, local) {
                    each(at(a, true));
                    each(at(b, false));
                }
                return;
            }
            _ => {}
        }
        let Some((t_in, t_out)) = line_in_box(&leaf.shape.bounds(), local) else {
            return;
        };
        // start outside the box, step past each crossing by a millionth of the box's length
        let margin = 1e-3 * (t_out - t_in) + 1e-6;
        let step = 1e-6 * (t_out - t_in) + f32::MIN_POSITIVE;
        let (mut shift, end) = (t_in - margin, t_out + margin);
        let mut inside = false;
        for _ in 0..MAX_CROSSINGS {
            let moved = Ray::new(local.o + local.d * shift, local.d).at_time(local.time);
            let Some(c) = leaf.shape.hit(&moved, end - shift) else {
                break;
            };
            let n = leaf.shape.surface(&moved, &c).ng;
            let dn = local.d.dot(n);
            let t = shift + c.t;
            if (dn < 0.0 && !inside) || (dn > 0.0 && inside) {
                inside = !inside;
                each(Crossing {
                    shift,
                    c,
                    t,
                    enter: inside,
                });
            }
            // past it, by at least one representable step of t
            let next = (t + step).max(shift.next_up());
            if !(next < end) {
                break;
            }
            shift = next;
        }
    }

    fn leaf_spans(&self, i: u32, ray: &Ray) -> Spans {
        let leaf = &self.leaves[i as usize];
        let local = leaf
            .transform
            .as_ref()
            .map_or(*ray, |t| t.ray_to_local(ray));
        let mut spans = Spans::new();
        let mut open: Option<End> = None;
        let line_start = End {
            t: f32::NEG_INFINITY,
            leaf: NO_LEAF,
            enter: true,
        };
        let plane_inside = match &leaf.shape {
            // a line parallel to the plane is in the half-space throughout or not at all
            Shape::Plane(p) => {
                local.d.dot(p.normal) == 0.0 && (local.o - p.point).dot(p.normal) < 0.0
            }
            _ => false,
        };
        let mut first = true;
        self.crossings(i, &local, |x| {
            let e = End {
                t: x.t,
                leaf: i,
                enter: x.enter,
            };
            // a half-space left without being entered began at the line's start
            if first && !x.enter {
                open = Some(line_start);
            }
            first = false;
            if x.enter {
                open = Some(e);
            } else if let Some(from) = open.take() {
                spans.push(Span { from, to: e });
            }
        });
        if plane_inside {
            open = Some(line_start);
        }
        if let Some(from) = open {
            // entered and never left: a half-space, or an exit beyond what was followed
            spans.push(Span {
                from,
                to: End {
                    t: f32::INFINITY,
                    leaf: NO_LEAF,
                    enter: false,
                },
            });
        }
        spans
    }
}

/// Why a shape cannot be a CSG leaf (it has no inside), or `None`.
pub fn open_surface(s: &Shape) -> Option<String> {
    let kind = s.kind();
    match s {
        Shape::Disk(_) | Shape::Triangle(_) | Shape::Polygon(_) | Shape::Quad(_) => Some(format!(
            "a {kind}, an open surface: CSG combines solids (a plane serves as a half-space)"
        )),
        Shape::Heightfield(_) => Some(
            "a heightfield, an open surface (a sheet of triangles over its box): CSG combines solids"
                .into(),
        ),
        Shape::Cylinder(c) if !c.capped => {
            Some("an uncapped cylinder, an open surface: give it `capped = true`".into())
        }
        Shape::Lathe(l) if l.open => {
            Some("an open lathe, an open surface: leave `open` false to close its ends".into())
        }
        Shape::Mesh(m) => {
            let open = m.boundary_edges();
            (open > 0).then(|| {
                format!("a mesh with {open} edges on only one triangle: not closed, so it has no inside")
            })
        }
        _ => None,
    }
}

/// Where the whole line (any `t`) enters and leaves a sphere, a box or a capped cylinder, as
/// candidates their own `surface` reads (the box's and the cylinder's `part`), or `None`.
fn convex_span(s: &Shape, r: &Ray) -> Option<(Candidate, Candidate)> {
    let part = |t: f32, part: u32| Candidate {
        t,
        u: 0.0,
        v: 0.0,
        part,
    };
    match s {
        Shape::Sphere(sp) => {
            let (t0, t1) = sp.roots(r)?;
            Some((Candidate::at(t0), Candidate::at(t1)))
        }
        Shape::Cuboid(bx) => {
            let ((t0, a0), (t1, a1)) = bx.span(r)?;
            Some((part(t0, a0 as u32), part(t1, a1 as u32)))
        }
        Shape::Cylinder(cy) => {
            // the infinite tube's span (part 0) cut by the caps' slab (parts 1 and 2)
            let q = r.o - cy.base;
            let (ox, oy, oz) = (q.dot(cy.ex), q.dot(cy.ey), q.dot(cy.axis));
            let (dx, dy, dz) = (r.d.dot(cy.ex), r.d.dot(cy.ey), r.d.dot(cy.axis));
            let r2 = cy.radius * cy.radius;
            let a = dx * dx + dy * dy;
            let (mut enter, mut leave) = if a > 0.0 {
                let b = ox * dx + oy * dy;
                let (lx, ly) = (ox - dx * b / a, oy - dy * b / a);
                let disc = a * (r2 - (lx * lx + ly * ly));
                let (t0, t1) = solve_quadratic(a, b, ox * ox + oy * oy - r2, disc)?;
                (part(t0, 0), part(t1, 0))
            } else if ox * ox + oy * oy < r2 {
                (part(f32::NEG_INFINITY, 0), part(f32::INFINITY, 0))
            } else {
                return None;
            };
            if dz != 0.0 {
                let (t_base, t_top) = (-oz / dz, (cy.height - oz) / dz);
                let (lo, hi) = if t_base < t_top {
                    (part(t_base, 1), part(t_top, 2))
                } else {
                    (part(t_top, 2), part(t_base, 1))
                };
                if lo.t > enter.t {
                    enter = lo;
                }
                if hi.t < leave.t {
                    leave = hi;
                }
            } else if !(0.0..=cy.height).contains(&oz) {
                return None;
            }
            (enter.t <= leave.t && enter.t.is_finite() && leave.t.is_finite())
                .then_some((enter, leave))
        }
        _ => None,
    }
}

/// The stretch of the whole line (any `t`) inside a box, or `None`.
fn line_in_box(b: &Aabb, r: &Ray) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    for k in 0..3 {
        let (o, d) = (r.o[k], r.d[k]);
        if d == 0.0 {
            if o < b.min[k] || o > b.max[k] {
                return None;
            }
            continue;
        }
        let (a, c) = ((b.min[k] - o) / d, (b.max[k] - o) / d);
        lo = lo.max(a.min(c));
        hi = hi.min(a.max(c));
    }
    (lo <= hi && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// The spans of `a op b` from the spans of each, into `out`: a merge of their ends in order
/// along the line (each list is sorted already), each end toggling its side's membership, the
/// combination's ends where `op` of the two changes. At the same `t` an end goes before a
/// start, and spans that touch are joined and empty ones dropped, so coincident faces leave no
/// surface.
fn combine(op: CsgOp, a: &[Span], b: &[Span], out: &mut Spans) {
    out.clear();
    // endpoint k of a list: span k / 2, its start when k is even
    let end = |s: &[Span], k: usize| {
        let x = &s[k / 2];
        if k.is_multiple_of(2) {
            x.from
        } else {
            x.to
        }
    };
    let (na, nb) = (2 * a.len(), 2 * b.len());
    let (mut i, mut j) = (0, 0);
    let mut inside = [false, false];
    let mut open: Option<End> = None;
    while i < na || j < nb {
        // the next end along the line: the smaller t; at a tie, an end before a start
        let take_a = if i == na {
            false
        } else if j == nb {
            true
        } else {
            let (x, y) = (end(a, i), end(b, j));
            x.t < y.t || (x.t == y.t && (i % 2 == 1 || j.is_multiple_of(2)))
        };
        let (e, side, starts) = if take_a {
            i += 1;
            (end(a, i - 1), 0, i % 2 == 1)
        } else {
            j += 1;
            (end(b, j - 1), 1, j % 2 == 1)
        };
        let was = op.combine(inside[0], inside[1]);
        inside[side] = starts;
        let now = op.combine(inside[0], inside[1]);
        if now && !was {
            open = Some(e);
        } else if was && !now {
            if let Some(from) = open.take() {
                match out.last_mut() {
                    Some(last) if last.to.t >= from.t => last.to = e,
                    _ if from.t < e.t => out.push(Span { from, to: e }),
                    _ => {}
                }
            }
        }
        // nothing more can be inside an intersection, or a difference, once a side is done
        if !now
            && ((op == CsgOp::Intersection && (i == na || j == nb))
                || (op == CsgOp::Difference && i == na))
        {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::shape::test_util::uniform;
    use crate::shape::{Cuboid, Cylinder, Plane, Sphere, Torus};

    fn leaf(shape: Shape) -> CsgLeaf {
        CsgLeaf {
            shape,
            transform: None,
            material: 0,
        }
    }

    fn op(o: CsgOp, kids: &[u32]) -> CsgNode {
        CsgNode::Op(o, kids.iter().map(|&i| CsgNode::Leaf(i)).collect())
    }

    /// Point membership of each leaf, by hand.
    fn inside(s: &Shape, p: Vec3) -> bool {
        match s {
            Shape::Sphere(s) => (p - s.center).length() < s.radius,
            Shape::Cuboid(b) => p.cmpgt(b.min).all() && p.cmplt(b.max).all(),
            Shape::Cylinder(c) => {
                let axis = c.top - c.base;
                let h = (p - c.base).dot(axis) / axis.length_squared();
                let radial = (p - c.base) - axis * h;
                (0.0..1.0).contains(&h) && radial.length() < c.radius
            }
            Shape::Torus(t) => {
                let q = p - t.center;
                let along = q.dot(t.axis);
                let rho = (q - t.axis * along).length();
                (rho - t.major_radius).hypot(along) < t.minor_radius
            }
            Shape::Plane(pl) => (p - pl.point).dot(pl.normal) < 0.0,
            Shape::Implicit(i) => {
                p.cmpgt(i.min).all()
                    && p.cmplt(i.max).all()
                    && i.value(p.to_array().map(f64::from)) < 0.0
            }
            Shape::Lathe(l) => {
                let (lo, hi) = (l.points[1][1], l.points[l.points.len() - 2][1]);
                p.y > lo && p.y < hi && l.radius_at(p.y).is_some_and(|r| p.x.hypot(p.z) < r)
            }
            _ => unreachable!(),
        }
    }

    fn member(csg: &Csg, n: &CsgNode, p: Vec3) -> bool {
        match n {
            CsgNode::Leaf(i) => inside(&csg.leaves[*i as usize].shape, p),
            CsgNode::Op(o, kids) => kids[1..].iter().fold(member(csg, &kids[0], p), |m, k| {
                o.combine(m, member(csg, k, p))
            }),
        }
    }

    /// A die, a lens, a ring through a slab and a nested tree with a half-space.
    fn trees() -> Vec<Csg> {
        let sphere =
            |x: f32, y: f32, z: f32, r: f32| Shape::Sphere(Sphere::new(Vec3::new(x, y, z), r));
        let cube = Shape::Cuboid(Cuboid::new(Vec3::splat(-1.0), Vec3::splat(1.0)));
        let die = Csg::new(
            vec![
                leaf(cube.clone()),
                leaf(sphere(0.0, 0.0, -1.0, 0.3)),
                leaf(sphere(1.0, 0.4, 0.4, 0.3)),
                leaf(sphere(-0.4, 1.0, 0.4, 0.3)),
                leaf(sphere(0.0, 0.0, 0.0, 1.3)),
            ],
            CsgNode::Op(
                CsgOp::Intersection,
                vec![op(CsgOp::Difference, &[0, 1, 2, 3]), CsgNode::Leaf(4)],
            ),
        )
        .unwrap();
        let lens = Csg::new(
            vec![
                leaf(sphere(0.0, 0.0, 1.2, 1.5)),
                leaf(sphere(0.0, 0.0, -1.2, 1.5)),
            ],
            op(CsgOp::Intersection, &[0, 1]),
        )
        .unwrap();
        let ring = Csg::new(
            vec![
                leaf(Shape::Torus(Torus::new(Vec3::ZERO, Vec3::Y, 1.0, 0.35))),
                leaf(Shape::Cuboid(Cuboid::new(
                    Vec3::new(-2.0, -0.1, -0.5),
                    Vec3::new(2.0, 0.1, 0.5),
                ))),
                leaf(Shape::Cylinder(Cylinder::new(
                    Vec3::new(0.0, -1.0, 0.0),
                    Vec3::new(0.0, 1.0, 0.0),
                    0.5,
                    true,
                ))),
            ],
            CsgNode::Op(
                CsgOp::Union,
                vec![op(CsgOp::Difference, &[0, 1]), CsgNode::Leaf(2)],
            ),
        )
        .unwrap();
        let cut = Csg::new(
            vec![
                leaf(sphere(0.0, 0.0, 0.0, 1.0)),
                leaf(Shape::Plane(Plane::new(
                    Vec3::new(0.0, 0.2, 0.0),
                    Vec3::new(0.3, 1.0, 0.2).normalize(),
                ))),
                leaf(sphere(0.6, 0.0, 0.0, 0.5)),
            ],
            CsgNode::Op(
                CsgOp::Difference,
                vec![op(CsgOp::Intersection, &[0, 1]), CsgNode::Leaf(2)],
            ),
        )
        .unwrap();
        // a vase (a closed lathe) with a ball typed as an implicit surface bitten out of its
        // side: the generic crossings of both
        let bitten = Csg::new(
            vec![
                leaf(Shape::Lathe(
                    crate::shape::Lathe::new(
                        vec![
                            [0.2, -1.5],
                            [0.3, -1.0],
                            [0.9, -0.3],
                            [0.8, 0.5],
                            [0.4, 1.0],
                            [0.5, 1.4],
                        ],
                        false,
                    )
                    .unwrap(),
                )),
                leaf(Shape::Implicit(
                    crate::shape::Implicit::new(
                        "(x - 0.8)^2 + y^2 + z^2 - 0.3",
                        Default::default(),
                        Vec3::new(0.2, -0.6, -0.6),
                        Vec3::new(1.4, 0.6, 0.6),
                    )
                    .unwrap(),
                )),
            ],
            op(CsgOp::Difference, &[0, 1]),
        )
        .unwrap();
        vec![die, lens, ring, cut, bitten]
    }

    #[test]
    fn the_first_hit_is_where_membership_changes_along_the_ray() {
        // random rays from outside and inside: the hit against a fine march of point membership
        let mut s = 0x1234_5678_9abc_def1u64;
        for (k, csg) in trees().iter().enumerate() {
            let mut hits = 0;
            for _ in 0..400 {
                let mut u = || uniform(&mut s);
                let o = Vec3::new(u(), u(), u()) * 5.0 - Vec3::splat(2.5);
                let to = Vec3::new(u(), u(), u()) * 2.0 - Vec3::splat(1.0);
                let r = Ray::new(o, (to - o).normalize());
                let start = member(csg, &csg.root, o);
                let mut want = None;
                for i in 1..40_000 {
                    let t = i as f32 * 2e-4;
                    if member(csg, &csg.root, r.at(t)) != start {
                        want = Some(t);
                        break;
                    }
                }
                let got = csg.hit(&r, 8.0);
                match (want, got) {
                    (Some(a), Some(b)) => {
                        assert!((a - b.t).abs() < 3e-4, "tree {k} {r:?}: {} vs {a}", b.t);
                        // the normal points out of the combination: along the ray where it
                        // leaves, against it where it enters
                        let h = csg.surface(&r, &b);
                        let leaving = start;
                        assert!(
                            (h.ng.dot(r.d) > 0.0) == leaving,
                            "tree {k} {r:?}: {:?} {leaving}",
                            h.ng
                        );
                        assert!((h.p - r.at(b.t)).length() < 1e-4);
                        hits += 1;
                    }
                    (None, None) => {}
                    (a, b) => panic!("tree {k} {r:?}: {b:?} vs {a:?}"),
                }
            }
            assert!(hits > 60, "tree {k}: {hits}");
        }
    }

    #[test]
    fn a_lens_of_two_spheres_focuses_where_the_thick_lens_formula_says() {
        // a biconvex lens, R = 1.6 and 0.8 thick, n = 1.5, axis along -y: rays parallel to the
        // axis, refracted in (the hit from outside) and out (the hit from inside the lens),
        // cross the axis at the back focal distance f (1 - (n - 1) t / (n R)) past the back
        // vertex, with 1/f = (n - 1) (2/R - (n - 1) t / (n R^2))
        let (r, t, n) = (1.6f32, 0.8f32, 1.5f32);
        let lens = Csg::new(
            vec![
                leaf(Shape::Sphere(Sphere::new(
                    Vec3::new(0.0, t / 2.0 - r, 0.0),
                    r,
                ))),
                leaf(Shape::Sphere(Sphere::new(
                    Vec3::new(0.0, r - t / 2.0, 0.0),
                    r,
                ))),
            ],
            op(CsgOp::Intersection, &[0, 1]),
        )
        .unwrap();
        let f = 1.0 / ((n - 1.0) * (2.0 / r - (n - 1.0) * t / (n * r * r)));
        let bfd = f * (1.0 - (n - 1.0) * t / (n * r));
        for h in [0.01f32, 0.02, 0.04] {
            let mut ray = Ray::new(Vec3::new(h, 3.0, 0.0), -Vec3::Y);
            for (eta, k) in [(1.0 / n, "in"), (n, "out")] {
                let c = lens.hit(&ray, f32::INFINITY).expect(k);
                let s = lens.surface(&ray, &c);
                // the normal faces out of the lens: against the ray going in, along it going out
                let facing = if eta < 1.0 { s.ng } else { -s.ng };
                assert!(facing.dot(ray.d) < 0.0, "{k}: {:?}", s.ng);
                let d = crate::math::refract(ray.d, facing, eta).unwrap();
                ray = Ray::new(s.p + d * 1e-4, d);
            }
            // where it crosses x = 0, measured from the back vertex at y = -t/2
            let s = -ray.o.x / ray.d.x;
            let y = ray.o.y + ray.d.y * s;
            let got = -t / 2.0 - y;
            assert!((got - bfd).abs() < 2e-3 * bfd, "h {h}: {got} vs {bfd}");
        }
    }

    #[test]
    fn a_node_of_one_child_or_an_open_surface_is_an_error() {
        let ball = leaf(Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)));
        let e = Csg::new(vec![ball.clone()], op(CsgOp::Union, &[0])).unwrap_err();
        assert!(e.contains("at least two"), "{e}");
        let disk = leaf(Shape::Disk(crate::shape::Disk::new(
            Vec3::ZERO,
            Vec3::Y,
            1.0,
            0.0,
        )));
        let e = Csg::new(vec![ball, disk], op(CsgOp::Difference, &[0, 1])).unwrap_err();
        assert!(e.contains("leaf 1 is a disk, an open surface"), "{e}");
    }
}
