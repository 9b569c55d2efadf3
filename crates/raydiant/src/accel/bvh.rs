//! A bounding volume hierarchy built with the surface area heuristic (SAH), binned, in parallel.
//!
//! The BVH knows only boxes. It is generic over what its leaves hold: the caller gives one box per
//! primitive, gets back the order in which to store its primitives, and passes a closure that
//! intersects primitive `i` (in that order) during traversal. One type serves the instance level
//! (objects of a scene) and the triangle level (a mesh).
//!
//! The build makes a binary tree; it is then collapsed into an 8-wide tree: each [`WideNode`] holds
//! the boxes of up to eight children coordinate by coordinate, so two 4-wide SIMD slab tests serve
//! all eight, and a ray takes a third as many dependent steps (cache misses) from the root to a leaf.
//! Nodes are in depth-first order. Traversal visits children nearest first, pushes the others with
//! their entry distances, and keeps a fixed-size stack: no allocation per ray.
//!
//! Packets of up to eight rays that share a direction octant and main axis (coherent camera
//! rays) walk the tree together ([`Bvh::closest_packet`]), each node's children tested for all
//! of them at once, a lane a ray. They take the children in a fixed order for their octant and
//! axes, which the collapse prepares by putting each child in the slot of the octant it lies
//! in from its parent's centre; so a ray's walk depends on its own ray alone, and a ray finds
//! in a packet bit for bit what it finds alone in that order ([`Bvh::closest_in_order`]).

use super::simd;
use crate::math::{prefetch, prefetch_lines, Aabb, Ray, Vec3};
use glam::Vec4;
use rayon::prelude::*;

/// A node of the binary tree the build makes (and the root): 32 bytes. (Aligned to no more than
/// its fields, so that the build's array of them can come zeroed from the allocator: see
/// `unused_slots`.)
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Node {
    min: [f32; 3],
    /// Leaf: first primitive. Interior: index of the second child (the first is the next node).
    index: u32,
    max: [f32; 3],
    /// Leaf: number of primitives (at least 1). Interior: `INTERIOR` and the layout in wide
    /// nodes chosen for the subtree ([`choice`]).
    count: u32,
}

const INTERIOR: u32 = 1 << 31;

/// `len` node slots that the build has not used, all bits zero (count 0 is neither a leaf nor an
/// interior node). They come from `alloc_zeroed`: a large block is fresh pages from the system,
/// already zero, so the slots the build never writes (a subtree's share is sized for leaves of
/// one primitive) are never touched, and the others are first touched by the thread that builds
/// them. (`vec![node; len]` wrote all 64 bytes a primitive up front, on one thread: 56 MB for the
/// dragon.)
fn unused_slots(len: usize) -> Vec<Node> {
    if len == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<Node>(len).expect("node slots fit in memory");
    // SAFETY: the layout is non-zero in size; all-zero bits are a valid `Node` (f32 and u32
    // fields); the block comes from the global allocator with the layout of a `Vec<Node>` of
    // capacity `len`, so the `Vec` may own and free it
    unsafe {
        let p = std::alloc::alloc_zeroed(layout) as *mut Node;
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(p, len, len)
    }
}

impl Node {
    #[inline]
    fn is_leaf(&self) -> bool {
        self.count & INTERIOR == 0
    }
}

/// A ray prepared for slab tests: its reciprocal direction, with zero components replaced by a
/// tiny number of the same sign so that `0 * inf` (a NaN) cannot arise, broadcast per axis for
/// the 4-wide tests, and which axes run backwards.
#[derive(Clone, Copy, Debug)]
pub struct RayInv {
    o: [Vec4; 3],
    inv: [Vec4; 3],
    /// Per axis, where in a node's bounds (as [`WideNode::bounds`] lays them out) the slab the
    /// ray enters first starts, and the one it leaves by: the `min` row for a ray running
    /// forward along the axis, the `max` row for one running backwards. Loading from these
    /// offsets needs no branch or blend per node.
    entry: [usize; 3],
    exit: [usize; 3],
    /// Which of [`ORDER`]'s orders a walk in order ([`Bvh::closest_in_order`], packets) takes
    /// a node's children in: the ray's axes from the one it runs along most to the one it runs
    /// along least, and its direction octant. Set by [`RayInv::in_order`] (0 from
    /// [`RayInv::new`], whose nearest-first walks do not read it).
    pub(crate) order: u32,
    /// False for a ray with a NaN or infinite component: it hits nothing.
    pub valid: bool,
}

impl RayInv {
    /// The reciprocal direction and the per-axis slab order of `ray`, computed once per ray.
    #[inline]
    pub fn new(ray: &Ray) -> RayInv {
        let tiny = |x: f32| {
            if x.abs() < 1e-30 {
                1e-30f32.copysign(x)
            } else {
                x
            }
        };
        // the sign bit, as `copysign` above sees it: -0.0 runs backwards too
        // (arrays written out, not mapped: `array::map` is not always inlined)
        let neg = [ray.d.x, ray.d.y, ray.d.z].map(f32::is_sign_negative);
        let (min, max) = (|a: usize| a * WIDTH, |a: usize| (3 + a) * WIDTH);
        let entry = |a: usize| if neg[a] { max(a) } else { min(a) };
        let exit = |a: usize| if neg[a] { min(a) } else { max(a) };
        let inv = |a: usize| Vec4::splat(1.0 / tiny(ray.d[a]));
        RayInv {
            o: [
                Vec4::splat(ray.o.x),
                Vec4::splat(ray.o.y),
                Vec4::splat(ray.o.z),
            ],
            inv: [inv(0), inv(1), inv(2)],
            entry: [entry(0), entry(1), entry(2)],
            exit: [exit(0), exit(1), exit(2)],
            order: 0,
            valid: ray.o.is_finite() && ray.d.is_finite() && ray.d != Vec3::ZERO,
        }
    }

    /// [`RayInv::new`] with the order in which a walk in order (a packet's) takes a node's
    /// children worked out: the rays given to [`Bvh::closest_in_order`] and [`Packet::new`].
    #[inline]
    pub fn in_order(ray: &Ray) -> RayInv {
        RayInv {
            order: order_of(ray.d),
            ..RayInv::new(ray)
        }
    }

    /// Slab test against the four boxes of a node for `t` in `[0, t_max]`: a bit mask of the
    /// children hit, and their entry distances. Per axis, `(min - o) / d` and `(max - o) / d` are
    /// the slab's entry and exit (swapped when the ray runs backwards along it); a box's entry is
    /// the largest entry, its exit the smallest exit. The exit is widened by `1 + 2 gamma_3`
    /// (pbrt's bound on the rounding of the three operations that make it), so that rounding never
    /// makes a ray that touches a box miss it.
    #[inline(always)]
    fn hits(&self, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut mask = 0;
        let mut near = [0.0f32; WIDTH];
        let b = n.bounds();
        // four children at a time
        for g in 0..WIDTH / 4 {
            let at = |k: usize| {
                let k = k + 4 * g;
                // (checked where `RayInv::new` makes the offsets: a check here cost 3% of a
                // stream walk, where the offsets are read back from memory at every node)
                debug_assert!(k + 4 <= b.len());
                // SAFETY: an offset is a row start, `a * WIDTH` or `(3 + a) * WIDTH` with
                // `a < 3`, so the four floats from it plus `4 * g < WIDTH` lie inside `b`
                Vec4::from_array(unsafe { b.as_ptr().add(k).cast::<[f32; 4]>().read() })
            };
            let (e, x) = (&self.entry, &self.exit);
            let (m4, n4) = self.slabs(
                [at(e[0]), at(e[1]), at(e[2])],
                [at(x[0]), at(x[1]), at(x[2])],
                Vec4::splat(t_max),
            );
            mask |= m4 << (4 * g);
            n4.write_to_slice(&mut near[4 * g..]);
        }
        (mask, near)
    }

    /// The slab test of four boxes, given per axis the planes the ray enters and leaves by.
    #[inline(always)]
    fn slabs(&self, entry: [Vec4; 3], exit: [Vec4; 3], t_max: Vec4) -> (u32, Vec4) {
        let slab = |a: usize| {
            (
                (entry[a] - self.o[a]) * self.inv[a],
                (exit[a] - self.o[a]) * self.inv[a],
            )
        };
        let ((x0, x1), (y0, y1), (z0, z1)) = (slab(0), slab(1), slab(2));
        let n4 = x0.max(y0).max(z0).max(Vec4::ZERO);
        let f4 = (x1.min(y1).min(z1) * (1.0 + 2.0 * GAMMA3)).min(t_max);
        (n4.cmple(f4).bitmask(), n4)
    }

    /// The same test against one box (the root's).
    #[inline]
    fn hits_box(&self, b: &Aabb, t_max: f32) -> bool {
        // a node row's offset below 3 * WIDTH is a minimum
        let plane =
            |k: usize, a: usize| Vec4::splat(if k < 3 * WIDTH { b.min[a] } else { b.max[a] });
        let (e, x) = (&self.entry, &self.exit);
        let entry = [plane(e[0], 0), plane(e[1], 1), plane(e[2], 2)];
        let exit = [plane(x[0], 0), plane(x[1], 1), plane(x[2], 2)];
        self.slabs(entry, exit, Vec4::splat(t_max)).0 & 1 != 0
    }
}

#[cfg(target_arch = "x86_64")]
impl RayInv {
    /// [`RayInv::hits`] with 8-wide AVX registers: all eight children in one pass, with the same
    /// operations on each lane in the same order (subtract, multiply, then `max`/`min` with the
    /// operands as the 4-wide test orders them, no fused multiply-add), so the mask and the
    /// entry distances are bit for bit the 4-wide test's.
    ///
    /// # Safety
    /// The CPU must have AVX ([`simd::avx`] says so).
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn hits_avx(&self, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        use std::arch::x86_64::*;
        const _: () = assert!(WIDTH == 8, "one AVX register holds a row");
        let b = n.bounds().as_ptr();
        let (e, x) = (&self.entry, &self.exit);
        // SAFETY: each offset is a row start (`a * WIDTH` or `(3 + a) * WIDTH`, `a < 3`), so
        // the eight floats from it lie inside the node's bounds
        let slab = |a: usize, at: usize| {
            let row = unsafe { _mm256_loadu_ps(b.add(at)) };
            let o = _mm256_set1_ps(self.o[a].x);
            let inv = _mm256_set1_ps(self.inv[a].x);
            _mm256_mul_ps(_mm256_sub_ps(row, o), inv)
        };
        let (x0, y0, z0) = (slab(0, e[0]), slab(1, e[1]), slab(2, e[2]));
        let (x1, y1, z1) = (slab(0, x[0]), slab(1, x[1]), slab(2, x[2]));
        let near = _mm256_max_ps(
            _mm256_max_ps(_mm256_max_ps(x0, y0), z0),
            _mm256_setzero_ps(),
        );
        let far = _mm256_min_ps(
            _mm256_mul_ps(
                _mm256_min_ps(_mm256_min_ps(x1, y1), z1),
                _mm256_set1_ps(1.0 + 2.0 * GAMMA3),
            ),
            _mm256_set1_ps(t_max),
        );
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(near, far)) as u32;
        let mut out = [0.0f32; WIDTH];
        // SAFETY: `out` holds eight floats
        unsafe { _mm256_storeu_ps(out.as_mut_ptr(), near) };
        (mask, out)
    }
}

impl RayInv {
    /// The node test of the SIMD level a walk was compiled for: [`RayInv::hits_avx`] inside the
    /// walks compiled for AVX (`AVX` true), [`RayInv::hits`] elsewhere.
    #[inline(always)]
    fn test<const AVX: bool>(&self, n: &WideNode, t_max: f32) -> (u32, [f32; WIDTH]) {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: `AVX` is true only in the walks `simd::avx` chose, on a CPU with AVX
            return unsafe { self.hits_avx(n, t_max) };
        }
        self.hits(n, t_max)
    }
}

/// `3 u / (1 - 3 u)` with `u` the unit roundoff of f32.
const GAMMA3: f32 = 3.0 * (f32::EPSILON * 0.5) / (1.0 - 3.0 * (f32::EPSILON * 0.5));

/// Build parameters.
#[derive(Clone, Copy, Debug)]
pub struct BuildOptions {
    /// Largest number of primitives in a leaf.
    pub max_leaf: usize,
    /// SAH cost of one traversal step, relative to one primitive test.
    pub traversal_cost: f32,
    /// Subtrees with more primitives than this are built on another rayon task.
    pub parallel_threshold: usize,
    /// Primitives are tested `block` at a time (a mesh's four SIMD lanes): a leaf of `n` costs
    /// `ceil(n / block)` tests, and the SAH counts in those.
    pub block: usize,
}

impl Default for BuildOptions {
    fn default() -> BuildOptions {
        BuildOptions {
            max_leaf: 8,
            traversal_cost: 2.0,
            parallel_threshold: 4096,
            block: 1,
        }
    }
}

/// Children per node.
pub const WIDTH: usize = 8;

/// Up to [`WIDTH`] children, their boxes stored coordinate by coordinate (`min[axis][child]`), and
/// for each child either its primitives (`count` of them from `child`), or, for an interior child
/// (`count == INTERIOR`), the index of its node. An empty slot has count 0 and an inverted box,
/// which no ray hits. 256 bytes: four cache lines.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct WideNode {
    min: [[f32; WIDTH]; 3],
    max: [[f32; WIDTH]; 3],
    child: [u32; WIDTH],
    count: [u32; WIDTH],
}

impl WideNode {
    /// `min` and then `max` as one array: axis `a`'s minima at `a * WIDTH`, maxima at
    /// `(3 + a) * WIDTH`.
    #[inline]
    fn bounds(&self) -> &[f32; 6 * WIDTH] {
        // SAFETY: `min` and `max` are adjacent `[[f32; WIDTH]; 3]` fields of a `repr(C)`
        // struct, so together they are `6 * WIDTH` consecutive f32s with no padding between
        unsafe { &*(self as *const WideNode as *const [f32; 6 * WIDTH]) }
    }

    /// The box of child `k`.
    fn child_box(&self, k: usize) -> Aabb {
        Aabb {
            min: Vec3::new(self.min[0][k], self.min[1][k], self.min[2][k]),
            max: Vec3::new(self.max[0][k], self.max[1][k], self.max[2][k]),
        }
    }

    const EMPTY: WideNode = WideNode {
        min: [[f32::INFINITY; WIDTH]; 3],
        max: [[f32::NEG_INFINITY; WIDTH]; 3],
        child: [0; WIDTH],
        count: [0; WIDTH],
    };
}

/// The hierarchy: nodes only. Primitives are stored by the caller in the order `build` returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    /// The root's box, and its primitives when it is a leaf (else its children are `nodes[0]`).
    root: Option<Node>,
    nodes: Vec<WideNode>,
}

const BINS: usize = 16;
/// Entries of a traversal stack kept inline; a deeper stack (possible only for a pathological
/// tree) spills to the heap rather than overflowing.
const STACK: usize = 64;
/// Below this depth the SAH decides; beyond it subtrees are halved, which adds at most 32 levels
/// for 2^32 primitives.
const SAH_DEPTH: usize = 64;

impl Bvh {
    /// Builds over one box per primitive. Returns the BVH and the order in which the primitives
    /// must be stored: leaf ranges index into that order. A box that is not finite or is
    /// inverted (such as [`Aabb::EMPTY`]) is left out: no leaf holds it, and the order does
    /// not name it. Empty input gives an empty BVH.
    pub fn build(boxes: &[Aabb], options: BuildOptions) -> (Bvh, Vec<u32>) {
        let Some((slots, order, _)) = binary(boxes, options) else {
            return (Bvh::default(), Vec::new());
        };
        let mut nodes = Vec::new();
        let mut root = slots[0];
        if !root.is_leaf() {
            collapse(&slots, 0, &mut nodes);
            root.count = INTERIOR;
        }
        (
            Bvh {
                root: Some(root),
                nodes,
            },
            order,
        )
    }

    /// Renumbers the leaves: each leaf's `first` becomes `f(first, count)` (a mesh stores its
    /// triangles in blocks of four, and a leaf then names its first block).
    pub fn map_leaves(&mut self, mut f: impl FnMut(u32, u32) -> u32) {
        if let Some(r) = &mut self.root {
            if r.is_leaf() {
                r.index = f(r.index, r.count);
            }
        }
        for n in &mut self.nodes {
            for k in 0..WIDTH {
                if n.count[k] != 0 && n.count[k] != INTERIOR {
                    n.child[k] = f(n.child[k], n.count[k]);
                }
            }
        }
    }

    /// Every leaf: (first primitive, count, box).
    pub fn leaves(&self) -> Vec<(u32, u32, Aabb)> {
        let mut out = Vec::new();
        if let Some(r) = &self.root {
            if r.is_leaf() {
                out.push((r.index, r.count, node_box(r)));
            }
        }
        for n in &self.nodes {
            for k in 0..WIDTH {
                if n.count[k] != 0 && n.count[k] != INTERIOR {
                    out.push((n.child[k], n.count[k], n.child_box(k)));
                }
            }
        }
        out
    }
}

fn node_box(n: &Node) -> Aabb {
    Aabb {
        min: Vec3::from(n.min),
        max: Vec3::from(n.max),
    }
}

/// The binary tree over `boxes` (its slots, the root at 0) and the order of the primitives,
/// or `None` when no box is kept.
fn binary(boxes: &[Aabb], options: BuildOptions) -> Option<(Vec<Node>, Vec<u32>, Costs)> {
    let (mut prims, span) = primitives(boxes, &options);
    if prims.is_empty() {
        return None;
    }
    // A subtree over n primitives has at most 2n - 1 nodes: each subtree writes into its own
    // slice of that size (so subtrees can be built in parallel); the used slots are then laid
    // out as sibling pairs.
    let mut slots = unused_slots(2 * prims.len() - 1);
    let cost = build_recursive(&mut prims, span, 0, &mut slots, 0, 0, options);
    let order = prims.par_iter().map(|p| p.index).collect();
    Some((slots, order, cost))
}

/// For a binary subtree, the least cost of laying it out as at most `i` children of a wide
/// node, at index `i - 1` for `i = 1..=WIDTH`: the sum over the wide nodes made of their half
/// areas (a wide node's test costs the same whoever its children are, and a ray meets it with a
/// chance in proportion to its area; the leaves' own tests are the same however the tree is
/// laid out, so they count 0).
type Costs = [f32; WIDTH];

/// Bits of an interior slot's `count` (below [`INTERIOR`]) that hold one choice of [`costs`].
const CHOICE_BITS: u32 = 3;
const _: () = assert!(WIDTH <= 1 << CHOICE_BITS && CHOICE_BITS * WIDTH as u32 <= 31);

/// The [`Costs`] of a binary interior node of half area `area` whose children's subtrees cost
/// `a` and `b`, and what it chose, as its slot's `count` keeps it ([`choice`]). A leaf is one
/// child: 0 for every `i`. An interior node either is one child (a wide node of its own, whose
/// cost is its area plus that of its best [`WIDTH`] children) or gives `j` of its `i` places
/// to its first child's subtree and `i - j` to its second's, whichever costs less (Ylitie,
/// Karras and Laine 2017's dynamic program, for wide nodes over the binary tree's leaves as
/// they are). The build works it out as each subtree finishes, so it needs no table and no
/// pass of its own.
fn costs(area: f32, a: &Costs, b: &Costs) -> (Costs, u32) {
    let full = split(a, b, WIDTH);
    let own = area + full.0;
    let mut c = [own; WIDTH];
    let mut chosen = full.1 as u32;
    for i in 2..=WIDTH {
        let (shared, j) = if i == WIDTH { full } else { split(a, b, i) };
        // (a wide node of its own where that costs no more)
        if shared < own {
            c[i - 1] = shared;
            chosen |= (j as u32) << (CHOICE_BITS * (i as u32 - 1));
        }
    }
    (c, chosen)
}

/// What [`costs`] chose at an interior slot: for `i` of 2 to [`WIDTH`] places, 0 to be one
/// child, else how many go to the first child's subtree; for `i = 1`, how many of the wide
/// node's own places go to its first child's subtree.
#[inline]
fn choice(n: &Node, i: usize) -> usize {
    ((n.count >> (CHOICE_BITS * (i as u32 - 1))) & ((1 << CHOICE_BITS) - 1)) as usize
}

/// The cheapest way to share `i` places between two sibling subtrees of costs `a` and `b`:
/// the cost, and how many the first takes (at least one each; the first of equal costs).
#[inline]
fn split(a: &Costs, b: &Costs, i: usize) -> (f32, usize) {
    let mut best = (f32::INFINITY, 1);
    for j in 1..i {
        let c = a[j - 1] + b[i - j - 1];
        if c < best.0 {
            best = (c, j);
        }
    }
    best
}

/// The children of a wide node that the binary subtree at slot `s` gives when it has `i` places
/// among them ([`costs`] chose how): itself, or its children's shares.
fn gather(slots: &[Node], s: usize, i: usize, kids: &mut [usize; WIDTH], len: &mut usize) {
    let n = &slots[s];
    if !n.is_leaf() && i > 1 {
        let j = choice(n, i);
        if j != 0 {
            gather(slots, s + 1, j, kids, len);
            gather(slots, n.index as usize, i - j, kids, len);
            return;
        }
    }
    kids[*len] = s;
    *len += 1;
}

/// The axis permutations: the axis a ray runs along most, then the next, then the least.
const PERMS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The index in [`ORDER`] of the order a ray of direction `d` takes a node's children in.
#[inline]
fn order_of(d: Vec3) -> u32 {
    let a = d.abs();
    let p = if a.x >= a.y {
        if a.y >= a.z {
            0
        } else if a.x >= a.z {
            1
        } else {
            4
        }
    } else if a.x >= a.z {
        2
    } else if a.y >= a.z {
        3
    } else {
        5
    };
    let o = d.x.is_sign_negative() as u32
        | (d.y.is_sign_negative() as u32) << 1
        | (d.z.is_sign_negative() as u32) << 2;
    p * 8 + o
}

/// For each of the 48 orders (an axis permutation of [`PERMS`] times 8, plus an octant): the
/// mask of children hit, a bit a slot, turned into a mask of places in the visiting order, and
/// each place's slot. The `i`-th child visited is in the slot whose octant bits are `i`'s bits
/// (the highest for the ray's main axis) spread to the axes, flipped where the ray runs
/// backwards: a ray meets first the children on the side it comes from along its main axis,
/// and among them first those on the side it comes from along the next.
static ORDER: [([u8; 1 << WIDTH], [u8; WIDTH]); 48] = {
    let mut t = [([0u8; 1 << WIDTH], [0u8; WIDTH]); 48];
    let mut q = 0;
    while q < 48 {
        let (perm, o) = (PERMS[q / 8], q % 8);
        let mut slot = [0u8; WIDTH];
        let mut i = 0;
        while i < WIDTH {
            let s = ((i >> 2) & 1) << perm[0] | ((i >> 1) & 1) << perm[1] | (i & 1) << perm[2];
            // slot bit set: the positive side; a ray running backwards comes from it
            slot[i] = (s ^ o) as u8;
            i += 1;
        }
        let mut m = 0;
        while m < 1 << WIDTH {
            let mut r = 0u8;
            let mut i = 0;
            while i < WIDTH {
                if m & (1 << slot[i]) != 0 {
                    r |= 1 << i;
                }
                i += 1;
            }
            t[q].0[m] = r;
            m += 1;
        }
        t[q].1 = slot;
        q += 1;
    }
    t
};

/// The slots of a wide node's children (`boxes`, at most [`WIDTH`]): slot `s` names an octant
/// around the parent's centre (bit `a` of `s` set: the positive side of axis `a`), and each
/// child goes to the slot of the octant its centre lies in, where that slot is free; the
/// children that find theirs taken then go, in turn, to the free slot whose octant they lie
/// in most (`(c - p) . sign(s)` largest). (Ylitie, Karras and Laine 2017 assign the slots
/// greedily over all pairs of child and slot: that made the dragon's build 7% slower, this
/// is within the noise, and the packets walk 2.6% fewer instructions over its layout.)
fn place(boxes: &[Aabb]) -> [usize; WIDTH] {
    let centre = |b: &Aabb| b.min + b.max;
    let parent = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
    let p = centre(&parent);
    let mut slot = [usize::MAX; WIDTH];
    let mut taken = 0u32;
    let mut offsets = [Vec3::ZERO; WIDTH];
    for (c, b) in boxes.iter().enumerate() {
        let d = centre(b) - p;
        offsets[c] = d;
        let s = (d.x > 0.0) as usize | ((d.y > 0.0) as usize) << 1 | ((d.z > 0.0) as usize) << 2;
        if taken & (1 << s) == 0 {
            slot[c] = s;
            taken |= 1 << s;
        }
    }
    for c in 0..boxes.len() {
        if slot[c] != usize::MAX {
            continue;
        }
        let d = offsets[c];
        let score = |s: usize| {
            let sign = |a: usize| if s & (1 << a) != 0 { 1.0 } else { -1.0 };
            d.x * sign(0) + d.y * sign(1) + d.z * sign(2)
        };
        let mut best = usize::MAX;
        for s in Lanes(!taken & ((1 << WIDTH) - 1)) {
            if best == usize::MAX || score(s) > score(best) {
                best = s;
            }
        }
        slot[c] = best;
        taken |= 1 << best;
    }
    slot
}

/// Collapses the binary subtree at slot `s` (an interior node: first child next, second at
/// `index`; [`costs`] has made its choices) into wide nodes, each with the children found
/// cheapest. Returns the index of the node made; children are laid out after their parent,
/// depth first.
fn collapse(slots: &[Node], s: usize, out: &mut Vec<WideNode>) -> u32 {
    // (a fixed array: no allocation per node)
    let mut kids = [0usize; WIDTH];
    let mut len = 0;
    let j = choice(&slots[s], 1);
    gather(slots, s + 1, j, &mut kids, &mut len);
    gather(
        slots,
        slots[s].index as usize,
        WIDTH - j,
        &mut kids,
        &mut len,
    );
    let kids = &kids[..len];
    let at = out.len();
    out.push(WideNode::EMPTY);
    let mut node = WideNode::EMPTY;
    let mut boxes = [Aabb::EMPTY; WIDTH];
    for (b, &k) in boxes.iter_mut().zip(kids) {
        *b = node_box(&slots[k]);
    }
    let place = place(&boxes[..kids.len()]);
    for (&c, &k) in place.iter().zip(kids) {
        let n = &slots[k];
        for a in 0..3 {
            node.min[a][c] = n.min[a];
            node.max[a][c] = n.max[a];
        }
        if n.is_leaf() {
            node.child[c] = n.index;
            node.count[c] = n.count;
        } else {
            node.child[c] = collapse(slots, k, out);
            node.count[c] = INTERIOR;
        }
    }
    out[at] = node;
    at as u32
}

impl Bvh {
    /// True when the BVH has no nodes (built over no boxes).
    pub fn is_empty(&self) -> bool {
        self.root.is_none()
    }

    /// Number of wide nodes (plus the root's box).
    pub fn node_count(&self) -> usize {
        self.root.map_or(0, |_| 1 + self.nodes.len())
    }

    /// Bytes held by the nodes.
    pub fn bytes(&self) -> usize {
        std::mem::size_of::<Node>() + self.nodes.len() * std::mem::size_of::<WideNode>()
    }

    /// The box around everything.
    pub fn bounds(&self) -> Aabb {
        self.root.as_ref().map_or(Aabb::EMPTY, node_box)
    }

    /// Whether the walks take their AVX versions on this tree: the CPU has AVX and the tree has
    /// [`AVX_NODES`] nodes or more.
    #[cfg(target_arch = "x86_64")]
    #[inline]
    fn avx(&self) -> bool {
        self.nodes.len() >= AVX_NODES && simd::avx()
    }

    /// The node to start from, or `None` when there is nothing below the root to traverse (after
    /// handing a leaf root's primitives to `leaf`).
    #[inline]
    fn start(&self, ray: &RayInv, t_max: f32, leaf: impl FnOnce(u32, u32)) -> Option<usize> {
        let root = self.root.as_ref()?;
        if !ray.valid {
            return None;
        }
        if root.is_leaf() {
            if ray.hits_box(&node_box(root), t_max) {
                leaf(root.index, root.count);
            }
            return None;
        }
        // (the root's box is not tested: its children's boxes, tested next, lie inside it)
        Some(0)
    }

    /// Nearest hit: `leaf(i, t_max)` intersects primitive `i` (in build order) and returns the
    /// ray parameter of a hit closer than `t_max`, if any. Returns the nearest `t` found.
    ///
    /// The children a ray enters are taken nearest first: leaves are searched at once, the nearest
    /// interior child is visited next and the others are pushed with their entry distances, so
    /// that once a hit is found a pushed subtree farther than it is dropped unvisited.
    #[inline]
    pub fn closest<F: FnMut(u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        mut leaf: F,
    ) -> Option<f32> {
        self.closest_leaves(ray, t_max, |first, count, t_max| {
            let mut t_max = t_max;
            let mut found = None;
            for p in first..first + count {
                if let Some(t) = leaf(p, t_max) {
                    t_max = t;
                    found = Some(t);
                }
            }
            found
        })
    }

    /// [`Bvh::closest`] a leaf at a time: `leaf(first, count, t_max)` searches a whole leaf (as
    /// its `first` and `count` read after [`Bvh::map_leaves`]) and returns its nearest hit.
    #[inline]
    pub fn closest_leaves<F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        leaf: F,
    ) -> Option<f32> {
        #[cfg(target_arch = "x86_64")]
        if self.avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.closest_leaves_avx(ray, t_max, leaf) };
        }
        self.closest_leaves_in::<false, F>(ray, t_max, leaf)
    }

    /// [`Bvh::closest_leaves`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn closest_leaves_avx<F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        leaf: F,
    ) -> Option<f32> {
        self.closest_leaves_in::<true, F>(ray, t_max, leaf)
    }

    #[inline(always)]
    fn closest_leaves_in<const AVX: bool, F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        mut leaf: F,
    ) -> Option<f32> {
        let mut buffer = std::mem::MaybeUninit::uninit();
        let mut w = Closest::new(Stack::new(&mut buffer));
        if !self.start_closest(ray, t_max, &mut w, &mut leaf) {
            return w.found;
        }
        loop {
            self.sort_hits::<AVX>(ray, &mut w, |_, _| {});
            if !self.take_hits(&mut w, &mut leaf) {
                return w.found;
            }
        }
    }

    /// [`Bvh::closest_leaves`] for many rays at once (`ray(i)` the `i`-th, `t_max[i]` its
    /// reach), each one's nearest hit handed to `done(i, hit)` as its walk ends; `leaf(i, first,
    /// count, t_max)` searches a leaf for ray `i`.
    ///
    /// [`IN_FLIGHT`] rays are walked down the tree in turn, half a node each: a step tests a
    /// node and asks for the memory its children hit lie in (a node's first line, a leaf's
    /// triangles through `prefetch_leaf(first, count)`); the ray's next step takes those
    /// children, searching the leaves, and asks for the node it moves to. The other rays' steps
    /// run while the memory arrives, so on a tree larger than the caches the misses of several
    /// rays overlap. A ray's steps are the single-ray walk's, in the same order, so every answer
    /// is bit for bit what [`Bvh::closest_leaves`] gives. Where the tree is in cache (a small
    /// mesh, coherent camera rays) the turn-taking costs more than it saves.
    pub fn closest_many<R, F, P, D>(
        &self,
        t_max: &[f32],
        ray: R,
        leaf: F,
        prefetch_leaf: P,
        done: D,
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> Option<f32>,
        P: FnMut(u32, u32),
        D: FnMut(usize, Option<f32>),
    {
        #[cfg(target_arch = "x86_64")]
        if self.avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.closest_many_avx(t_max, ray, leaf, prefetch_leaf, done) };
        }
        self.closest_many_in::<false, R, F, P, D>(t_max, ray, leaf, prefetch_leaf, done)
    }

    /// [`Bvh::closest_many`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn closest_many_avx<R, F, P, D>(
        &self,
        t_max: &[f32],
        ray: R,
        leaf: F,
        prefetch_leaf: P,
        done: D,
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> Option<f32>,
        P: FnMut(u32, u32),
        D: FnMut(usize, Option<f32>),
    {
        self.closest_many_in::<true, R, F, P, D>(t_max, ray, leaf, prefetch_leaf, done)
    }

    #[inline(always)]
    fn closest_many_in<const AVX: bool, R, F, P, D>(
        &self,
        t_max: &[f32],
        ray: R,
        mut leaf: F,
        mut prefetch_leaf: P,
        mut done: D,
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> Option<f32>,
        P: FnMut(u32, u32),
        D: FnMut(usize, Option<f32>),
    {
        let mut buffers = [const { std::mem::MaybeUninit::uninit() }; IN_FLIGHT];
        let mut lanes = buffers.each_mut().map(|b| Lane {
            ray: IDLE,
            index: usize::MAX,
            sorted: false,
            walk: Closest::new(Stack::new(b)),
        });
        let mut next = 0;
        loop {
            let mut live = false;
            for lane in &mut lanes {
                // an idle lane takes the next ray that reaches below the root
                while lane.index == usize::MAX && next < t_max.len() {
                    lane.ray = ray(next);
                    let below = self.start_closest(
                        &lane.ray,
                        t_max[next],
                        &mut lane.walk,
                        &mut |f, c, t| leaf(next, f, c, t),
                    );
                    if below {
                        (lane.index, lane.sorted) = (next, false);
                    } else {
                        done(next, lane.walk.found);
                    }
                    next += 1;
                }
                let Lane {
                    ray,
                    index,
                    sorted,
                    walk: w,
                } = lane;
                if *index == usize::MAX {
                    continue;
                }
                live = true;
                if !*sorted {
                    // the memory the children hit lie in asked for: a leaf's triangles, a
                    // node's first line (the hardware brings the lines after it)
                    self.sort_hits::<AVX>(ray, w, |n, k| {
                        if n.count[k] != INTERIOR {
                            prefetch_leaf(n.child[k], n.count[k]);
                        } else {
                            prefetch(&self.nodes[n.child[k] as usize]);
                        }
                    });
                    *sorted = true;
                } else {
                    let at = *index;
                    if self.take_hits(w, &mut |f, c, t| leaf(at, f, c, t)) {
                        prefetch_lines(&self.nodes[w.cur], 1);
                        *sorted = false;
                    } else {
                        done(at, w.found);
                        *index = usize::MAX;
                    }
                }
            }
            if !live {
                return;
            }
        }
    }

    /// A closest-hit walk's first step: the root. False when there is nothing below it to walk
    /// (after searching a leaf root).
    #[inline(always)]
    fn start_closest<F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        w: &mut Closest,
        leaf: &mut F,
    ) -> bool {
        w.t_max = t_max;
        let mut t_root = t_max;
        let mut found = None;
        let start = self.start(ray, t_max, |f, c| {
            if let Some(t) = leaf(f, c, t_root) {
                t_root = t;
                found = Some(t);
            }
        });
        (w.t_max, w.found) = (t_root, found);
        w.cur = 0;
        start.is_some()
    }

    /// The node a walk is at, tested: the children the ray enters, nearest first (insertion
    /// sort).
    /// `each(node, k)` is told of each child `k` hit.
    #[inline(always)]
    fn sort_hits<const AVX: bool>(
        &self,
        ray: &RayInv,
        w: &mut Closest,
        mut each: impl FnMut(&WideNode, usize),
    ) {
        let n = &self.nodes[w.cur];
        let (mask, near) = ray.test::<AVX>(n, w.t_max);
        let mut m = 0;
        let mut bits = mask;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            each(n, k);
            let d = near[k];
            let mut j = m;
            while j > 0 && w.order[j - 1].0 > d {
                w.order[j] = w.order[j - 1];
                j -= 1;
            }
            w.order[j] = (d, k as u32);
            m += 1;
        }
        w.m = m;
    }

    /// The sorted children taken: leaves are searched at once, the nearest interior child is
    /// the next node, the others are pushed with their entry distances, all while they are
    /// nearer than the nearest hit so far. Then the walk moves to the next node, or to the
    /// nearest pushed one still nearer than the hit; false when there is none.
    #[inline(always)]
    fn take_hits<F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        w: &mut Closest,
        leaf: &mut F,
    ) -> bool {
        let n = &self.nodes[w.cur];
        let mut next: Option<usize> = None;
        let mut pending = [(0u32, 0f32); WIDTH];
        let mut np = 0;
        for &(d, k) in &w.order[..w.m] {
            let k = k as usize;
            if d > w.t_max {
                break;
            }
            if n.count[k] != INTERIOR {
                if let Some(t) = leaf(n.child[k], n.count[k], w.t_max) {
                    w.t_max = t;
                    w.found = Some(t);
                }
            } else if next.is_none() {
                next = Some(n.child[k] as usize);
            } else {
                pending[np] = (n.child[k], d);
                np += 1;
            }
        }
        // farthest pushed first, so the nearer pop first
        for &e in pending[..np].iter().rev() {
            w.stack.push(e);
        }
        match next {
            Some(c) => w.cur = c,
            None => loop {
                let Some((c, t_near)) = w.stack.pop() else {
                    return false;
                };
                if t_near <= w.t_max {
                    w.cur = c as usize;
                    break;
                }
            },
        }
        true
    }

    /// The nearest hits of a packet of rays that share an order ([`Packet`]), walked through
    /// the tree together: `t_max[l]` is lane `l`'s reach, and drops to each nearer hit found;
    /// `leaf(first, count, lanes, t_max)` searches a leaf for the lanes in the bit mask `lanes`
    /// (each up to its `t_max`) and lowers the `t_max` of those that hit.
    ///
    /// The walk takes each node's children in the packet's order (fixed for its octant and
    /// axes, the collapse having put each child in the slot of its octant), not nearest
    /// first: a leaf is searched at once for the lanes that enter it and are not yet past
    /// their nearest hit; the interior children are pushed, each with the lanes that enter it
    /// and their entry distances, and popped in that order for the lanes still nearer than
    /// their hit. So each lane's steps (the nodes it tests, with its own reach at the time, and
    /// the leaves it searches) depend on its own ray alone: a ray in a packet finds bit for bit
    /// what it finds in a packet of its own ([`Bvh::closest_in_order`]), whichever rays share
    /// its packet. Only the occupied children of a node are tested, each for all lanes at once.
    #[inline]
    pub fn closest_packet<F: FnMut(u32, u32, u32, &mut [f32; PACKET])>(
        &self,
        packet: &Packet,
        t_max: &mut [f32; PACKET],
        leaf: F,
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.closest_packet_avx(packet, t_max, leaf) };
        }
        self.closest_packet_in::<false, F>(packet, t_max, leaf)
    }

    /// [`Bvh::closest_packet`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn closest_packet_avx<F: FnMut(u32, u32, u32, &mut [f32; PACKET])>(
        &self,
        packet: &Packet,
        t_max: &mut [f32; PACKET],
        leaf: F,
    ) {
        self.closest_packet_in::<true, F>(packet, t_max, leaf)
    }

    /// One ray's nearest hit by the walk of a packet ([`Bvh::closest_packet`]): what the ray
    /// finds in any packet. `leaf(first, count, t_max)` searches a leaf. (`ray` from
    /// [`RayInv::in_order`].)
    #[inline]
    pub fn closest_in_order<F: FnMut(u32, u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        t_max: f32,
        mut leaf: F,
    ) -> Option<f32> {
        let packet = Packet::new(std::slice::from_ref(ray));
        let mut reach = [t_max; PACKET];
        let mut found = None;
        self.closest_packet(&packet, &mut reach, |first, count, _, t| {
            if let Some(h) = leaf(first, count, t[0]) {
                t[0] = h;
                found = Some(h);
            }
        });
        found
    }

    /// [`Bvh::closest_packet`] with the node tests of one SIMD level: AVX's (`AVX` true, only
    /// on a CPU with AVX, from code compiled for it) or SSE's.
    #[inline(always)]
    pub(crate) fn closest_packet_in<
        const AVX: bool,
        F: FnMut(u32, u32, u32, &mut [f32; PACKET]),
    >(
        &self,
        p: &Packet,
        t_max: &mut [f32; PACKET],
        mut leaf: F,
    ) {
        let Some(root) = &self.root else {
            return;
        };
        if p.lanes == 0 {
            return;
        }
        if root.is_leaf() {
            let b = node_box(root);
            let mut lanes = 0;
            for l in Lanes(p.lanes) {
                if p.rays[l].hits_box(&b, t_max[l]) {
                    lanes |= 1 << l;
                }
            }
            if lanes != 0 {
                leaf(root.index, root.count, lanes, t_max);
            }
            return;
        }
        let (table, slot) = &ORDER[p.order as usize];
        let mut buffer = std::mem::MaybeUninit::uninit();
        let mut stack: Stack<(u32, u32, [f32; PACKET])> = Stack::new(&mut buffer);
        // (the root's box is not tested: its children's boxes lie inside it)
        let (mut cur, mut lanes) = (0usize, p.lanes);
        let mut hit = [0u32; WIDTH];
        let mut near = [[0.0f32; PACKET]; WIDTH];
        loop {
            let n = &self.nodes[cur];
            let any = p.test::<AVX>(n, lanes, t_max, &mut hit, &mut near);
            let mut pending = [(0u32, 0u32); WIDTH];
            let mut np = 0;
            let mut bits = table[any as usize] as u32;
            while bits != 0 {
                let c = slot[bits.trailing_zeros() as usize] as usize;
                bits &= bits - 1;
                // (the lanes past their nearest hit, found in a leaf before this one, drop it)
                let l = hit[c] & within::<AVX>(&near[c], t_max);
                if l == 0 {
                    continue;
                }
                if n.count[c] != INTERIOR {
                    leaf(n.child[c], n.count[c], l, t_max);
                } else {
                    pending[np] = (c as u32, l);
                    np += 1;
                }
            }
            // the last pushed first, so they pop in order
            for &(c, l) in pending[..np].iter().rev() {
                stack.push((n.child[c as usize], l, near[c as usize]));
            }
            loop {
                let Some((c, l, d)) = stack.pop() else {
                    return;
                };
                let l = l & within::<AVX>(&d, t_max);
                if l != 0 {
                    (cur, lanes) = (c as usize, l);
                    break;
                }
            }
        }
    }

    /// Any hit: true as soon as `leaf(i, t_max)` reports a hit (early exit, for shadow rays).
    #[inline]
    pub fn any<F: FnMut(u32, f32) -> bool>(&self, ray: &RayInv, t_max: f32, mut leaf: F) -> bool {
        self.any_leaves(ray, t_max, |first, count, t_max| {
            (first..first + count).any(|p| leaf(p, t_max))
        })
    }

    /// [`Bvh::any`] a leaf at a time, as [`Bvh::closest_leaves`].
    #[inline]
    pub fn any_leaves<F: FnMut(u32, u32, f32) -> bool>(
        &self,
        ray: &RayInv,
        t_max: f32,
        leaf: F,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.any_leaves_avx(ray, t_max, leaf) };
        }
        self.any_leaves_in::<false, F>(ray, t_max, leaf)
    }

    /// [`Bvh::any_leaves`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn any_leaves_avx<F: FnMut(u32, u32, f32) -> bool>(
        &self,
        ray: &RayInv,
        t_max: f32,
        leaf: F,
    ) -> bool {
        self.any_leaves_in::<true, F>(ray, t_max, leaf)
    }

    #[inline(always)]
    fn any_leaves_in<const AVX: bool, F: FnMut(u32, u32, f32) -> bool>(
        &self,
        ray: &RayInv,
        t_max: f32,
        mut leaf: F,
    ) -> bool {
        let mut hit = false;
        let start = self.start(ray, t_max, |f, c| hit = leaf(f, c, t_max));
        if start.is_none() {
            return hit;
        }
        let mut buffer = std::mem::MaybeUninit::uninit();
        let mut w = AnyWalk {
            cur: 0,
            mask: 0,
            stack: Stack::new(&mut buffer),
        };
        loop {
            w.mask = ray.test::<AVX>(&self.nodes[w.cur], t_max).0;
            if let Some(done) = self.take_any(&mut w, t_max, &mut leaf) {
                return done;
            }
        }
    }

    /// [`Bvh::any_leaves`] for `n` rays at once, walked in turn as [`Bvh::closest_many`] walks
    /// them: `blocked[i]` is whether ray `i` hits anything before `t_max[i]`, bit for bit what
    /// [`Bvh::any_leaves`] answers.
    pub fn any_many<R, F, P>(
        &self,
        t_max: &[f32],
        ray: R,
        leaf: F,
        prefetch_leaf: P,
        blocked: &mut [bool],
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> bool,
        P: FnMut(u32, u32),
    {
        #[cfg(target_arch = "x86_64")]
        if self.avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.any_many_avx(t_max, ray, leaf, prefetch_leaf, blocked) };
        }
        self.any_many_in::<false, R, F, P>(t_max, ray, leaf, prefetch_leaf, blocked)
    }

    /// [`Bvh::any_many`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn any_many_avx<R, F, P>(
        &self,
        t_max: &[f32],
        ray: R,
        leaf: F,
        prefetch_leaf: P,
        blocked: &mut [bool],
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> bool,
        P: FnMut(u32, u32),
    {
        self.any_many_in::<true, R, F, P>(t_max, ray, leaf, prefetch_leaf, blocked)
    }

    #[inline(always)]
    fn any_many_in<const AVX: bool, R, F, P>(
        &self,
        t_max: &[f32],
        ray: R,
        mut leaf: F,
        mut prefetch_leaf: P,
        blocked: &mut [bool],
    ) where
        R: Fn(usize) -> RayInv,
        F: FnMut(usize, u32, u32, f32) -> bool,
        P: FnMut(u32, u32),
    {
        assert_eq!(t_max.len(), blocked.len());
        let mut buffers = [const { std::mem::MaybeUninit::uninit() }; IN_FLIGHT];
        let mut lanes = buffers.each_mut().map(|b| Lane {
            ray: IDLE,
            index: usize::MAX,
            sorted: false,
            walk: AnyWalk {
                cur: 0,
                mask: 0,
                stack: Stack::new(b),
            },
        });
        let mut next = 0;
        loop {
            let mut live = false;
            for lane in &mut lanes {
                while lane.index == usize::MAX && next < t_max.len() {
                    lane.ray = ray(next);
                    let mut hit = false;
                    let start = self.start(&lane.ray, t_max[next], |f, c| {
                        hit = leaf(next, f, c, t_max[next])
                    });
                    if start.is_some() {
                        lane.walk.cur = 0;
                        (lane.index, lane.sorted) = (next, false);
                    } else {
                        blocked[next] = hit;
                    }
                    next += 1;
                }
                let Lane {
                    ray,
                    index,
                    sorted: tested,
                    walk: w,
                } = lane;
                if *index == usize::MAX {
                    continue;
                }
                live = true;
                let reach = t_max[*index];
                let n = &self.nodes[w.cur];
                if !*tested {
                    w.mask = ray.test::<AVX>(n, reach).0;
                    let mut m = w.mask;
                    while m != 0 {
                        let k = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if n.count[k] != INTERIOR {
                            prefetch_leaf(n.child[k], n.count[k]);
                        } else {
                            prefetch(&self.nodes[n.child[k] as usize]);
                        }
                    }
                    *tested = true;
                } else {
                    let at = *index;
                    match self.take_any(w, reach, &mut |f, c, t| leaf(at, f, c, t)) {
                        None => {
                            prefetch_lines(&self.nodes[w.cur], 1);
                            *tested = false;
                        }
                        Some(done) => {
                            blocked[at] = done;
                            *index = usize::MAX;
                        }
                    }
                }
            }
            if !live {
                return;
            }
        }
    }

    /// The children an any-hit walk's ray enters (`w.mask`), taken lowest slot first: a leaf is
    /// searched at once, the first interior child is the next node, the others are pushed.
    /// `Some(answer)` when the walk is over: a hit, or nothing left to visit.
    #[inline(always)]
    fn take_any<F: FnMut(u32, u32, f32) -> bool>(
        &self,
        w: &mut AnyWalk,
        t_max: f32,
        leaf: &mut F,
    ) -> Option<bool> {
        let n = &self.nodes[w.cur];
        let mut next = None;
        let mut m = w.mask;
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            if n.count[k] != INTERIOR {
                if leaf(n.child[k], n.count[k], t_max) {
                    return Some(true);
                }
            } else if next.is_none() {
                next = Some(n.child[k] as usize);
            } else {
                w.stack.push(n.child[k]);
            }
        }
        match next {
            Some(c) => w.cur = c,
            None => match w.stack.pop() {
                Some(c) => w.cur = c as usize,
                None => return Some(false),
            },
        }
        None
    }
}

/// Trees of fewer wide nodes are walked with the SSE test even on a CPU with AVX. The AVX walks
/// are functions of their own (a `#[target_feature]` function is not inlined into code compiled
/// without it), and for a scene's tree of a few nodes that call cost more than the wider test
/// saves: the Cornell box (64x64, 16 spp) took 494.8 M instructions with AVX walks everywhere,
/// 493.0 M with SSE ones.
const AVX_NODES: usize = 16;

/// Rays in a packet ([`Bvh::closest_packet`]).
pub const PACKET: usize = 8;

/// The lanes set in a bit mask, lowest first.
struct Lanes(u32);

impl Iterator for Lanes {
    type Item = usize;
    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        let l = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(l)
    }
}

/// The lanes of `lanes` whose entry distance `near[l]` is not past `t_max[l]` (`!(near >
/// t_max)`, a single walk's test for dropping a child).
#[inline(always)]
fn within<const AVX: bool>(near: &[f32; PACKET], t_max: &[f32; PACKET]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use std::arch::x86_64::*;
        // SAFETY: `AVX` is true only in the walks compiled for AVX, on a CPU with it; the
        // arrays hold eight floats each
        return unsafe {
            let (a, b) = (
                _mm256_loadu_ps(near.as_ptr()),
                _mm256_loadu_ps(t_max.as_ptr()),
            );
            _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NGT_UQ>(a, b)) as u32
        };
    }
    let mut m = 0;
    for l in 0..PACKET {
        m |= (!(near[l] > t_max[l]) as u32) << l;
    }
    m
}

/// Up to [`PACKET`] rays that a walk takes through the tree together ([`Bvh::closest_packet`]):
/// those of the rays given that are valid and share the first valid one's order, in the lanes
/// of their places (`lanes`, a bit mask). The others are left to the caller, to be walked
/// alone.
pub struct Packet<'a> {
    /// Each lane's ray (a lane outside the packet holds the first one's).
    rays: [&'a RayInv; PACKET],
    /// Per axis, each lane's origin and reciprocal direction.
    o: [[f32; PACKET]; 3],
    inv: [[f32; PACKET]; 3],
    order: u32,
    /// The lanes in the packet.
    pub lanes: u32,
    /// Per axis, the least and greatest origin and reciprocal direction of the packet's lanes:
    /// the bounds a node test for the whole packet works with.
    o_range: [[f32; 2]; 3],
    inv_range: [[f32; 2]; 3],
}

impl<'a> Packet<'a> {
    /// The packet of `rays` (at most [`PACKET`], and at least one, each from
    /// [`RayInv::in_order`]).
    #[inline]
    pub fn new(rays: &'a [RayInv]) -> Packet<'a> {
        assert!(
            !rays.is_empty() && rays.len() <= PACKET,
            "from 1 to {PACKET} rays in a packet"
        );
        let first = rays.iter().find(|r| r.valid).unwrap_or(&rays[0]);
        let mut p = Packet {
            rays: [first; PACKET],
            o: [[0.0; PACKET]; 3],
            inv: [[0.0; PACKET]; 3],
            order: first.order,
            lanes: 0,
            o_range: [[0.0; 2]; 3],
            inv_range: [[0.0; 2]; 3],
        };
        for (l, r) in rays.iter().enumerate() {
            if r.valid && r.order == p.order {
                p.rays[l] = r;
                p.lanes |= 1 << l;
            }
        }
        for l in 0..PACKET {
            for a in 0..3 {
                p.o[a][l] = p.rays[l].o[a].x;
                p.inv[a][l] = p.rays[l].inv[a].x;
            }
        }
        // (the lanes outside the packet hold the first ray, which is in it)
        for a in 0..3 {
            let range = |v: &[f32; PACKET]| {
                let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
                let hi = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                [lo, hi]
            };
            p.o_range[a] = range(&p.o[a]);
            p.inv_range[a] = range(&p.inv[a]);
        }
        p
    }

    /// The node test for the lanes `lanes`, each with its reach: per child, the lanes that
    /// enter its box (`hit`), and each lane's entry distance (`near`, written only for the
    /// children some lane may hit); returned, the children some lane enters, a bit each. Lane for lane the single ray's test ([`RayInv::hits`],
    /// [`RayInv::hits_avx`]): the AVX version tests the occupied children one at a time for
    /// all eight lanes, with the same operations in the same order.
    #[inline(always)]
    fn test<const AVX: bool>(
        &self,
        n: &WideNode,
        lanes: u32,
        t_max: &[f32; PACKET],
        hit: &mut [u32; WIDTH],
        near: &mut [[f32; PACKET]; WIDTH],
    ) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: `AVX` is true only in the walks compiled for AVX, on a CPU with it
            return unsafe { self.test_avx(n, lanes, t_max, hit, near) };
        }
        *hit = [0; WIDTH];
        let mut any = 0;
        for l in Lanes(lanes) {
            let (mask, d) = self.rays[l].hits(n, t_max[l]);
            any |= mask;
            for c in Lanes(mask) {
                hit[c] |= 1 << l;
                near[c][l] = d[c];
            }
        }
        any
    }

    /// [`Packet::test`] with AVX registers, a lane a ray.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn test_avx(
        &self,
        n: &WideNode,
        lanes: u32,
        t_max: &[f32; PACKET],
        hit: &mut [u32; WIDTH],
        near: &mut [[f32; PACKET]; WIDTH],
    ) -> u32 {
        use std::arch::x86_64::*;
        const _: () = assert!(PACKET == 8, "one AVX register holds a packet's lanes");
        let b = n.bounds().as_ptr();
        // (the lanes share an octant, so the planes each enters by and leaves by: the rows at
        // these offsets, whose `WIDTH` floats lie inside the node's bounds)
        let (e, x) = (&self.rays[0].entry, &self.rays[0].exit);
        let rows = [e[0], e[1], e[2], x[0], x[1], x[2]].map(|at| unsafe { b.add(at) });
        let ld = |v: &[f32; PACKET]| unsafe { _mm256_loadu_ps(v.as_ptr()) };
        let (o, inv) = (
            [ld(&self.o[0]), ld(&self.o[1]), ld(&self.o[2])],
            [ld(&self.inv[0]), ld(&self.inv[1]), ld(&self.inv[2])],
        );
        let tm = ld(t_max);
        let widen = _mm256_set1_ps(1.0 + 2.0 * GAMMA3);
        // the occupied slots: an empty one's box is `WideNode::EMPTY`'s, its minima infinite
        let occupied = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NEQ_UQ>(
            ld(&n.min[0]),
            _mm256_set1_ps(f32::INFINITY),
        )) as u32;
        // First the whole packet against all eight boxes at once, by interval arithmetic: per
        // axis, `plane - o` and its product with `1 / d` bounded over the lanes (each of the
        // correctly rounded operations is monotone in its operands, so every lane's value lies
        // between the bounds worked out from the extremes). A box whose least entry is past
        // its greatest exit (or the farthest reach) is missed by every lane; only the others
        // are tested lane by lane, and those tests alone decide, as a single ray's would.
        let maybe = {
            let bound = |k: usize, a: usize| {
                let row = _mm256_loadu_ps(rows[k]);
                let [o_lo, o_hi] = self.o_range[a];
                let [i_lo, i_hi] = self.inv_range[a];
                let (x_lo, x_hi) = (
                    _mm256_sub_ps(row, _mm256_set1_ps(o_hi)),
                    _mm256_sub_ps(row, _mm256_set1_ps(o_lo)),
                );
                let (i_lo, i_hi) = (_mm256_set1_ps(i_lo), _mm256_set1_ps(i_hi));
                let (p1, p2) = (_mm256_mul_ps(x_lo, i_lo), _mm256_mul_ps(x_lo, i_hi));
                let (p3, p4) = (_mm256_mul_ps(x_hi, i_lo), _mm256_mul_ps(x_hi, i_hi));
                (
                    _mm256_min_ps(_mm256_min_ps(p1, p2), _mm256_min_ps(p3, p4)),
                    _mm256_max_ps(_mm256_max_ps(p1, p2), _mm256_max_ps(p3, p4)),
                )
            };
            let (x0, y0, z0) = (bound(0, 0).0, bound(1, 1).0, bound(2, 2).0);
            let (x1, y1, z1) = (bound(3, 0).1, bound(4, 1).1, bound(5, 2).1);
            let reach = t_max.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let nr = _mm256_max_ps(
                _mm256_max_ps(_mm256_max_ps(x0, y0), z0),
                _mm256_setzero_ps(),
            );
            let far = _mm256_min_ps(
                _mm256_mul_ps(_mm256_min_ps(_mm256_min_ps(x1, y1), z1), widen),
                _mm256_set1_ps(reach),
            );
            _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(nr, far)) as u32
        };
        *hit = [0; WIDTH];
        let mut any = 0;
        for c in Lanes(occupied & maybe) {
            // SAFETY: `c < WIDTH`, inside each row
            let slab = |k: usize, a: usize| unsafe {
                _mm256_mul_ps(
                    _mm256_sub_ps(_mm256_broadcast_ss(&*rows[k].add(c)), o[a]),
                    inv[a],
                )
            };
            let (x0, y0, z0) = (slab(0, 0), slab(1, 1), slab(2, 2));
            let (x1, y1, z1) = (slab(3, 0), slab(4, 1), slab(5, 2));
            let nr = _mm256_max_ps(
                _mm256_max_ps(_mm256_max_ps(x0, y0), z0),
                _mm256_setzero_ps(),
            );
            let far = _mm256_min_ps(
                _mm256_mul_ps(_mm256_min_ps(_mm256_min_ps(x1, y1), z1), widen),
                tm,
            );
            hit[c] = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OS>(nr, far)) as u32 & lanes;
            any |= ((hit[c] != 0) as u32) << c;
            _mm256_storeu_ps(near[c].as_mut_ptr(), nr);
        }
        any
    }
}

/// Rays a stream walk ([`Bvh::closest_many`], [`Bvh::any_many`]) keeps in flight.
pub const IN_FLIGHT: usize = 8;

/// Where a closest-hit walk is: the node it is at and its children hit, sorted; the nearest hit
/// so far; the nodes still to visit.
struct Closest<'a> {
    cur: usize,
    order: [(f32, u32); WIDTH],
    m: usize,
    t_max: f32,
    found: Option<f32>,
    stack: Stack<'a, (u32, f32)>,
}

impl<'a> Closest<'a> {
    #[inline(always)]
    fn new(stack: Stack<'a, (u32, f32)>) -> Closest<'a> {
        Closest {
            cur: 0,
            order: [(0.0, 0); WIDTH],
            m: 0,
            t_max: 0.0,
            found: None,
            stack,
        }
    }
}

/// A ray in a stream walk, and where its walk is; `index` is `usize::MAX` when the lane is
/// idle. `sorted`: the walk's node has been tested, its children are to be taken next.
struct Lane<W> {
    ray: RayInv,
    index: usize,
    sorted: bool,
    walk: W,
}

/// The ray of an idle lane (never traced).
const IDLE: RayInv = RayInv {
    o: [Vec4::ZERO; 3],
    inv: [Vec4::ZERO; 3],
    entry: [0; 3],
    exit: [0; 3],
    order: 0,
    valid: false,
};

/// Where an any-hit walk is: its node, the children there the ray enters, the nodes still to
/// visit.
struct AnyWalk<'a> {
    cur: usize,
    mask: u32,
    stack: Stack<'a, u32>,
}

/// A traversal stack: `STACK` entries in a buffer on the caller's stack (no allocation per
/// ray), then the heap. The buffer is a separate local left uninitialised: zeroing 512 bytes per
/// ray cost 2% of a path tracer's time, and inside one struct with the zeroed fields LLVM merged
/// it into their memset.
struct Stack<'a, T: Copy> {
    inline: &'a mut std::mem::MaybeUninit<[T; STACK]>,
    len: usize,
    spill: Vec<T>,
}

impl<'a, T: Copy> Stack<'a, T> {
    #[inline(always)]
    fn new(inline: &'a mut std::mem::MaybeUninit<[T; STACK]>) -> Stack<'a, T> {
        Stack {
            inline,
            len: 0,
            spill: Vec::new(),
        }
    }

    #[inline]
    fn push(&mut self, v: T) {
        if self.len < STACK {
            // SAFETY: `len < STACK`, so the write stays inside the buffer
            unsafe { self.inline.as_mut_ptr().cast::<T>().add(self.len).write(v) };
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below `len` were written by `push`, and `len` only grows there
        Some(unsafe { self.inline.as_ptr().cast::<T>().add(self.len).read() })
    }
}

/// A primitive's box and index, 32 bytes: the build streams through these many times.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Prim {
    min: [f32; 3],
    index: u32,
    max: [f32; 3],
    _pad: u32,
}

impl Prim {
    #[inline]
    fn bounds(&self) -> Aabb {
        Aabb {
            min: Vec3::from(self.min),
            max: Vec3::from(self.max),
        }
    }

    /// Twice the centroid (the factor 2 does not change any comparison).
    #[inline]
    fn centroid2(&self) -> Vec3 {
        Vec3::from(self.min) + Vec3::from(self.max)
    }
}

/// The box of a set of primitives and the box of their (doubled) centroids.
#[derive(Clone, Copy, Debug)]
struct Span {
    bounds: Aabb,
    cbounds: Aabb,
}

impl Span {
    const EMPTY: Span = Span {
        bounds: Aabb::EMPTY,
        cbounds: Aabb::EMPTY,
    };

    #[inline]
    fn add(&mut self, p: &Prim) {
        self.bounds = self.bounds.union(p.bounds());
        self.cbounds = self.cbounds.grow(p.centroid2());
    }

    /// The span of two sets of primitives together.
    fn union(self, o: Span) -> Span {
        Span {
            bounds: self.bounds.union(o.bounds),
            cbounds: self.cbounds.union(o.cbounds),
        }
    }

    fn of(prims: &[Prim]) -> Span {
        let mut s = Span::EMPTY;
        for p in prims {
            s.add(p);
        }
        s
    }
}

fn half_area(b: &Aabb) -> f32 {
    let e = (b.max - b.min).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

fn leaf_node(b: &Aabb, first: usize, count: usize) -> Node {
    Node {
        min: b.min.to_array(),
        index: first as u32,
        max: b.max.to_array(),
        count: count as u32,
    }
}

/// The primitives of the boxes that are finite and not inverted, in the boxes' order, and their
/// span. Past the parallel threshold, in chunks on rayon's threads: each chunk counts the boxes
/// it keeps, the counts give each chunk its share of the array, and each chunk writes its share
/// and its span; the spans are united in the chunks' order. (Where two equal coordinates differ
/// in sign, `min` and `max` keep the last of them however the chunks group, so the span is the
/// one pass's to the bit.)
fn primitives(boxes: &[Aabb], opt: &BuildOptions) -> (Vec<Prim>, Span) {
    let keep = |b: &Aabb| b.is_finite() && b.min.cmple(b.max).all();
    let prim = |i: usize, b: &Aabb| Prim {
        min: b.min.to_array(),
        index: i as u32,
        max: b.max.to_array(),
        _pad: 0,
    };
    if boxes.len() <= opt.parallel_threshold.max(PARALLEL_CHUNK) {
        let prims: Vec<Prim> = (boxes.iter().enumerate())
            .filter(|(_, b)| keep(b))
            .map(|(i, b)| prim(i, b))
            .collect();
        let span = Span::of(&prims);
        return (prims, span);
    }
    let counts: Vec<usize> = boxes
        .par_chunks(PARALLEL_CHUNK)
        .map(|c| c.iter().filter(|b| keep(b)).count())
        .collect();
    let total = counts.iter().sum();
    let mut prims: Vec<Prim> = Vec::with_capacity(total);
    let mut shares = Vec::with_capacity(counts.len());
    let mut rest = &mut prims.spare_capacity_mut()[..total];
    for &c in &counts {
        let (share, tail) = rest.split_at_mut(c);
        shares.push(share);
        rest = tail;
    }
    let span = boxes
        .par_chunks(PARALLEL_CHUNK)
        .zip(shares)
        .enumerate()
        .map(|(k, (chunk, share))| {
            let (mut span, mut w) = (Span::EMPTY, 0);
            for (j, b) in chunk.iter().enumerate() {
                if keep(b) {
                    let p = prim(k * PARALLEL_CHUNK + j, b);
                    span.add(&p);
                    share[w].write(p);
                    w += 1;
                }
            }
            // (the count and the writes come from the same test; a share left short would
            // leave memory unwritten below `total`)
            assert_eq!(
                w,
                share.len(),
                "a chunk's kept boxes changed between passes"
            );
            span
        })
        .reduce(|| Span::EMPTY, Span::union);
    // SAFETY: the shares tile `..total` of the capacity, and each chunk wrote every slot of its
    // share (the assertion above), so the first `total` elements are initialised
    unsafe { prims.set_len(total) };
    (prims, span)
}

/// Primitives a rayon task takes at once where the build splits one pass over them between
/// threads (making the primitives' array, binning a node).
const PARALLEL_CHUNK: usize = 1 << 14;

/// Nodes with at least this many primitives bin them on several threads.
const PARALLEL_BINNING: usize = 4 * PARALLEL_CHUNK;

/// Per axis, the number of centroids in each bin and the box of their primitives.
#[derive(Clone, Copy)]
struct Bins {
    counts: [[u32; BINS]; 3],
    boxes: [[Aabb; BINS]; 3],
}

impl Bins {
    const EMPTY: Bins = Bins {
        counts: [[0; BINS]; 3],
        boxes: [[Aabb::EMPTY; BINS]; 3],
    };

    /// Drops each primitive's (doubled) centroid into its bin on all three axes in one pass:
    /// bin `(c - lo) * scale`, truncated, the last one `top`.
    #[inline]
    fn add(&mut self, prims: &[Prim], lo: Vec3, scale: Vec3, top: f32) {
        for p in prims {
            let b = (p.centroid2() - lo) * scale;
            let b = [bin(b.x, top), bin(b.y, top), bin(b.z, top)];
            let pb = p.bounds();
            for (a, &k) in b.iter().enumerate() {
                self.counts[a][k] += 1;
                self.boxes[a][k] = self.boxes[a][k].union(pb);
            }
        }
    }

    fn merge(mut self, o: Bins) -> Bins {
        for a in 0..3 {
            for b in 0..BINS {
                self.counts[a][b] += o.counts[a][b];
                self.boxes[a][b] = self.boxes[a][b].union(o.boxes[a][b]);
            }
        }
        self
    }
}

/// Builds the subtree over `prims` (which start at `offset` in the final order) into `nodes`, a
/// slice of `2 n - 1` slots whose first slot, at index `base` of the whole array, is the root.
///
/// `span` is the primitives' box and centroid box, which the parent computed while partitioning:
/// each level streams through its primitives twice, once to bin them and once to partition.
/// The bin of a centroid coordinate scaled to bins (`x`), the last bin being `top`: `x`
/// truncated and clamped to `[0, top]`, a NaN in bin 0. This is `(x as usize).min(top)` without
/// the saturating conversion's checks, which took a fifth of a mesh's build.
#[inline(always)]
fn bin(x: f32, top: f32) -> usize {
    // SAFETY: `max` returns 0 for a NaN and `min` caps at `top` (at most 15), so the value is in
    // `[0, top]`, which a u32 holds
    unsafe { x.max(0.0).min(top).to_int_unchecked::<u32>() as usize }
}

fn build_recursive(
    prims: &mut [Prim],
    span: Span,
    offset: usize,
    nodes: &mut [Node],
    base: usize,
    depth: usize,
    opt: BuildOptions,
) -> Costs {
    let n = prims.len();
    let Span { bounds, cbounds } = span;
    if n == 1 {
        nodes[0] = leaf_node(&bounds, offset, 1);
        return [0.0; WIDTH];
    }
    let extent = cbounds.max - cbounds.min;

    // Binned SAH: drop centroids into BINS bins per axis (all three axes in one pass), then sweep
    // to get the cost of every split plane between bins:
    // C = C_trav + (A_left N_left + A_right N_right) / A_parent.
    // small nodes use fewer bins: their cost is then the pass over the primitives, not the bins
    let nb = if n < 64 { 8 } else { BINS };
    let scale = Vec3::select(
        extent.cmpgt(Vec3::ZERO),
        Vec3::splat(nb as f32) / extent,
        Vec3::ZERO,
    );
    let top = (nb - 1) as f32;
    // (the top levels' primitives are binned in chunks on rayon's threads, and the chunks' bins
    // summed: counts add and boxes unite exactly, in any order, so the bins are the same)
    let mut bins = Bins::EMPTY;
    if n >= PARALLEL_BINNING && n > opt.parallel_threshold {
        bins = prims
            .par_chunks(PARALLEL_CHUNK)
            .map(|c| {
                let mut b = Bins::EMPTY;
                b.add(c, cbounds.min, scale, top);
                b
            })
            .reduce(|| Bins::EMPTY, Bins::merge);
    } else {
        bins.add(prims, cbounds.min, scale, top);
    }
    let Bins { counts, boxes } = &bins;
    // The best split so far: (cost, axis, last bin on the left), the first valid split and then
    // each one strictly cheaper. A side's count of block tests is a shift when the block is a
    // power of two (a mesh's four lanes), not a division.
    let (mut found, mut best_cost, mut best_axis, mut best_bin) = (false, 0.0f32, 0, 0);
    let shift = opt
        .block
        .is_power_of_two()
        .then(|| opt.block.trailing_zeros());
    let blocks = |n: u32| match shift {
        Some(s) => ((n + (1 << s) - 1) >> s) as f32,
        None => n.div_ceil(opt.block as u32) as f32,
    };
    for axis in 0..3 {
        if !(extent[axis] > 0.0) {
            continue;
        }
        let (counts, boxes) = (&counts[axis], &boxes[axis]);
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in (1..nb).rev() {
            acc = acc.union(boxes[b]);
            cnt += counts[b];
            right_area[b] = half_area(&acc);
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in 0..nb - 1 {
            acc = acc.union(boxes[b]);
            cnt += counts[b];
            let right = right_count[b + 1];
            let cost = half_area(&acc) * blocks(cnt) + right_area[b + 1] * blocks(right);
            let valid = (cnt != 0) & (right != 0);
            let better = valid & (!found | (cost < best_cost));
            best_cost = if better { cost } else { best_cost };
            best_axis = if better { axis } else { best_axis };
            best_bin = if better { b } else { best_bin };
            found |= valid;
        }
    }
    let best = found.then_some((best_cost, best_axis, best_bin));
    let parent_area = half_area(&bounds).max(f32::MIN_POSITIVE);
    let split = best.filter(|&(cost, _, _)| {
        let sah = opt.traversal_cost + cost / parent_area;
        sah < n.div_ceil(opt.block) as f32 || n > opt.max_leaf
    });
    let (mid, spans) = match split {
        Some((_, axis, last)) if depth < SAH_DEPTH => {
            let (lo, sc) = (cbounds.min[axis], scale[axis]);
            partition(prims, |p| {
                bin(((p.min[axis] + p.max[axis]) - lo) * sc, top) <= last
            })
        }
        None if n <= opt.max_leaf => {
            nodes[0] = leaf_node(&bounds, offset, n);
            return [0.0; WIDTH];
        }
        // all centroids coincide, or the tree is already deep: split in half
        _ => (n / 2, None),
    };
    let (mid, spans) = if mid == 0 || mid == n {
        (n / 2, None)
    } else {
        (mid, spans)
    };

    let (left, right) = prims.split_at_mut(mid);
    let (ls, rs) = spans.unwrap_or_else(|| (Span::of(left), Span::of(right)));
    let right_base = base + 2 * mid;
    let (node, below) = nodes.split_first_mut().expect("a slot for the node");
    let (l_nodes, r_nodes) = below.split_at_mut(2 * mid - 1);
    let (a, b) = if n > opt.parallel_threshold {
        rayon::join(
            || build_recursive(left, ls, offset, l_nodes, base + 1, depth + 1, opt),
            || build_recursive(right, rs, offset + mid, r_nodes, right_base, depth + 1, opt),
        )
    } else {
        (
            build_recursive(left, ls, offset, l_nodes, base + 1, depth + 1, opt),
            build_recursive(right, rs, offset + mid, r_nodes, right_base, depth + 1, opt),
        )
    };
    // the layout in wide nodes chosen as the subtrees finish (`costs`)
    let (c, chosen) = costs(half_area(&bounds), &a, &b);
    *node = Node {
        min: bounds.min.to_array(),
        index: right_base as u32,
        max: bounds.max.to_array(),
        count: INTERIOR | chosen,
    };
    c
}

/// Moves the primitives for which `left` holds to the front; returns how many there are, and the
/// spans of the two sides, gathered on the way.
///
/// Lomuto's partition: `prims[..i]` go left, `prims[i..j]` right; a primitive going left at `j`
/// swaps with the one at `i`. Written without a branch on the side: a centroid's side is a coin
/// toss to the branch predictor (under callgrind, that branch took 45% of the bunny's build's
/// mispredictions). Every step writes both slots: slot `i`'s primitive to `l` and slot `j`'s to
/// `k`, where `(k, l)` is `(i, j)` for a swap and `(j, i)`, each back where it was, for none;
/// and the span of the primitive's side grows. The result is the branching version's,
/// primitive for primitive.
fn partition(prims: &mut [Prim], left: impl Fn(&Prim) -> bool) -> (usize, Option<(Span, Span)>) {
    let mut sides = [Span::EMPTY; 2];
    let mut i = 0;
    for j in 0..prims.len() {
        let (p, q) = (prims[j], prims[i]);
        let go = left(&p);
        let k = if go { i } else { j };
        let l = i + j - k;
        prims[l] = q;
        prims[k] = p;
        i += go as usize;
        sides[!go as usize].add(&p);
    }
    let [ls, rs] = sides;
    (i, Some((ls, rs)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box of half size `h` around `c`.
    fn around(c: Vec3, h: Vec3) -> Aabb {
        Aabb {
            min: c - h,
            max: c + h,
        }
    }

    /// The collapse builds the tree whose cost its program found, the least over the ways of
    /// laying the binary tree out in wide nodes: every leaf once, every wide node with two
    /// children or more, and the sum of the wide nodes' half areas what `costs` says.
    /// (Checked on clustered and uniform boxes, leaves of one and of up to eight.)
    /// Each of the 48 visiting orders takes every slot once, the slots in the order of the
    /// ray's axes (the main axis's side it comes from first), and the table of masks moves
    /// each slot's bit to its place in that order.
    #[test]
    fn visiting_orders_are_permutations_from_the_side_the_ray_comes_from() {
        let dirs = [
            Vec3::new(1.0, 0.5, 0.2),
            Vec3::new(-0.3, 1.0, -0.6),
            Vec3::new(0.1, -0.4, -1.0),
            Vec3::new(-1.0, -0.9, 0.8),
        ];
        for d in dirs {
            let q = order_of(d) as usize;
            let (table, slot) = &ORDER[q];
            let mut seen = 0u32;
            for &s in slot {
                seen |= 1 << s;
            }
            assert_eq!(seen, (1 << WIDTH) - 1, "{d}: {slot:?}");
            // the first slot is the octant the ray comes from: negative where it runs forward
            let from = (d.x < 0.0) as u8 | ((d.y < 0.0) as u8) << 1 | ((d.z < 0.0) as u8) << 2;
            assert_eq!(slot[0], from, "{d}");
            // the first four share the main axis's side the ray comes from, the last four the other
            let main = (0..3)
                .max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))
                .unwrap();
            for (i, &s) in slot.iter().enumerate() {
                assert_eq!(
                    (s >> main) & 1 == (from >> main) & 1,
                    i < 4,
                    "{d}: {slot:?}"
                );
            }
            for (m, &t) in table.iter().enumerate() {
                let t = t as usize;
                for (i, &s) in slot.iter().enumerate() {
                    assert_eq!((t >> i) & 1, (m >> s) & 1);
                }
            }
        }
    }

    #[test]
    fn collapse_builds_the_tree_its_costs_promise() {
        fn walk(b: &Bvh, n: usize) -> (f64, usize) {
            let node = &b.nodes[n];
            let mut bx = Aabb::EMPTY;
            let (mut cost, mut nodes, mut kids) = (0.0, 1, 0);
            for c in 0..WIDTH {
                if node.count[c] == 0 {
                    continue;
                }
                kids += 1;
                bx = bx.union(node.child_box(c));
                if node.count[c] == INTERIOR {
                    let (k, m) = walk(b, node.child[c] as usize);
                    cost += k;
                    nodes += m;
                }
            }
            assert!(kids >= 2, "a wide node with {kids} children");
            (cost + half_area(&bx) as f64, nodes)
        }
        for (n, clustered, max_leaf) in [(3000, false, 1), (3000, true, 1), (20000, true, 8)] {
            let boxes: Vec<Aabb> = (0..n as u32)
                .map(|i| {
                    let u = |k| crate::sampler::uniform(11, i, k, 0, 0);
                    let c = if clustered {
                        Vec3::new((i % 7) as f32 * 10.0, (i % 3) as f32 * 5.0, 0.0)
                            + Vec3::new(u(0), u(1), u(2))
                    } else {
                        Vec3::new(u(0), u(1), u(2)) * 100.0
                    };
                    let h = Vec3::new(u(3), u(4), u(5)) * 0.5;
                    around(c, h)
                })
                .collect();
            let options = BuildOptions {
                max_leaf,
                ..BuildOptions::default()
            };
            let (_, _, cost) = binary(&boxes, options).unwrap();
            let (b, _) = Bvh::build(&boxes, options);
            let (total, nodes) = walk(&b, 0);
            assert_eq!(nodes, b.nodes.len());
            let want = cost[0] as f64;
            assert!(
                (total - want).abs() <= 1e-4 * want,
                "{total} against {want}"
            );
            // every primitive in one leaf
            let mut leaves = b.leaves();
            leaves.sort_by_key(|l| l.0);
            let mut next = 0;
            for (first, count, _) in leaves {
                assert_eq!(first, next);
                next += count;
            }
            assert_eq!(next as usize, n);
        }
    }

    /// The program's cost is the least over every way of laying a small binary tree out in
    /// wide nodes, found by trying them all: each wide node's children are a cut of the
    /// binary subtree below it, of at most [`WIDTH`] subtrees.
    #[test]
    fn collapse_costs_are_the_least_of_all_layouts() {
        // the cuts of the subtree at `s` of at most WIDTH members: itself, or a cut of each child
        fn cuts(slots: &[Node], s: usize) -> Vec<Vec<usize>> {
            let mut all = vec![vec![s]];
            if !slots[s].is_leaf() {
                let (a, b) = (cuts(slots, s + 1), cuts(slots, slots[s].index as usize));
                for x in &a {
                    for y in &b {
                        if x.len() + y.len() <= WIDTH {
                            all.push([x.clone(), y.clone()].concat());
                        }
                    }
                }
            }
            all
        }
        // the least cost of the subtree at `s` as a wide node of its own
        fn best(slots: &[Node], s: usize) -> f64 {
            let (a, b) = (cuts(slots, s + 1), cuts(slots, slots[s].index as usize));
            let mut least = f64::INFINITY;
            for x in &a {
                for y in &b {
                    if x.len() + y.len() <= WIDTH {
                        let c: f64 = x
                            .iter()
                            .chain(y)
                            .filter(|&&k| !slots[k].is_leaf())
                            .map(|&k| best(slots, k))
                            .sum();
                        least = least.min(c);
                    }
                }
            }
            half_area(&node_box(&slots[s])) as f64 + least
        }
        for seed in 0..6 {
            let boxes: Vec<Aabb> = (0..22u32)
                .map(|i| {
                    let u = |k| crate::sampler::uniform(seed, i, k, 0, 0);
                    let c = Vec3::new(u(0), u(1), u(2) * 0.2) * 10.0;
                    let h = Vec3::new(u(3), u(4), u(5)) * 0.7;
                    around(c, h)
                })
                .collect();
            let options = BuildOptions {
                max_leaf: 1,
                ..BuildOptions::default()
            };
            let (slots, _, cost) = binary(&boxes, options).unwrap();
            let got = cost[0] as f64;
            let want = best(&slots, 0);
            assert!(
                (got - want).abs() <= 1e-5 * want,
                "seed {seed}: {got} against {want}"
            );
        }
    }

    #[test]
    fn wide_nodes_are_whole_cache_lines() {
        assert_eq!(std::mem::size_of::<WideNode>(), 32 * WIDTH);
        assert_eq!(std::mem::align_of::<WideNode>(), 64);
    }

    fn boxes(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let c = Vec3::new(
                    crate::sampler::uniform(1, i as u32, 0, 0, 0),
                    crate::sampler::uniform(1, i as u32, 1, 0, 0),
                    crate::sampler::uniform(1, i as u32, 2, 0, 0),
                ) * 10.0;
                Aabb {
                    min: c - Vec3::splat(0.05),
                    max: c + Vec3::splat(0.05),
                }
            })
            .collect()
    }

    #[test]
    fn every_primitive_is_in_exactly_one_leaf() {
        for n in [1, 2, 3, 17, 1000, 10_000] {
            let b = boxes(n);
            let (bvh, order) = Bvh::build(&b, BuildOptions::default());
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..n as u32).collect::<Vec<_>>());
            let mut seen = vec![0; n];
            for (first, count, lb) in bvh.leaves() {
                for p in first..first + count {
                    seen[p as usize] += 1;
                    // the leaf's box holds the primitive's box
                    let pb = b[order[p as usize] as usize];
                    assert!(lb.min.cmple(pb.min).all() && lb.max.cmpge(pb.max).all());
                }
            }
            assert!(seen.iter().all(|&s| s == 1));
        }
    }

    /// `bin` gives the bins of the saturating conversion it replaced, `(x as usize).min(top)`,
    /// so the trees (and every image) stay the same.
    #[test]
    fn bins_are_the_saturating_conversions() {
        let mut xs = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            -1e-30,
            1e30,
            f32::MAX,
        ];
        for k in 0..=17 {
            let k = k as f32;
            xs.extend([k, k.next_down(), k.next_up(), k + 0.5]);
        }
        xs.extend((0..1000).map(|i| crate::sampler::uniform(9, i, 0, 0, 0) * 20.0 - 2.0));
        for nb in [8usize, BINS] {
            for &x in &xs {
                assert_eq!(bin(x, (nb - 1) as f32), (x as usize).min(nb - 1), "{x}");
            }
        }
    }

    /// The branch-free partition moves every primitive where Lomuto's branching partition does,
    /// and gathers the same spans, bit for bit (the index and padding bits too).
    #[test]
    fn branch_free_partition_is_lomutos() {
        fn lomuto(prims: &mut [Prim], left: impl Fn(&Prim) -> bool) -> (usize, Span, Span) {
            let (mut ls, mut rs) = (Span::EMPTY, Span::EMPTY);
            let mut i = 0;
            for j in 0..prims.len() {
                if left(&prims[j]) {
                    ls.add(&prims[j]);
                    prims.swap(i, j);
                    i += 1;
                } else {
                    rs.add(&prims[j]);
                }
            }
            (i, ls, rs)
        }
        let bits = |p: &Prim| {
            let b = |v: [f32; 3]| v.map(f32::to_bits);
            (b(p.min), p.index, b(p.max), p._pad)
        };
        let span_bits = |s: &Span| {
            [s.bounds.min, s.bounds.max, s.cbounds.min, s.cbounds.max]
                .map(|v| v.to_array().map(f32::to_bits))
        };
        for (n, seed) in [(0, 1), (1, 2), (2, 3), (7, 4), (100, 5), (1000, 6)] {
            let prims: Vec<Prim> = boxes(n)
                .iter()
                .enumerate()
                .map(|(i, b)| Prim {
                    min: b.min.to_array(),
                    index: i as u32 ^ 0xdead_0000,
                    max: b.max.to_array(),
                    _pad: i as u32 * 7,
                })
                .collect();
            for cut in [-1.0, 2.0, 5.0, 9.5, 11.0] {
                let left = |p: &Prim| p.min[seed % 3] + p.max[(seed + 1) % 3] < cut;
                let (mut a, mut b) = (prims.clone(), prims.clone());
                let (i, ls, rs) = lomuto(&mut a, left);
                let (j, spans) = partition(&mut b, left);
                let (ls2, rs2) = spans.unwrap();
                assert_eq!(i, j, "n {n} cut {cut}");
                assert!(
                    a.iter().zip(&b).all(|(p, q)| bits(p) == bits(q)),
                    "n {n} cut {cut}"
                );
                assert_eq!(span_bits(&ls), span_bits(&ls2));
                assert_eq!(span_bits(&rs), span_bits(&rs2));
            }
        }
    }

    /// A tree built on many threads, with its top levels binned in parallel, is the tree built
    /// on one: the same nodes to the bit and the same primitive order.
    #[test]
    fn parallel_build_is_the_serial_build() {
        let n = 3 * PARALLEL_BINNING;
        let mut bs = boxes(n);
        // clusters and coincident boxes, so that some splits fall back to halving; boxes that
        // are empty, infinite or NaN, which are left out; signed zeros
        for (i, b) in bs.iter_mut().enumerate().step_by(5) {
            let c = Vec3::splat((i % 7) as f32);
            *b = Aabb {
                min: c,
                max: c + Vec3::splat(0.01),
            };
        }
        for (i, b) in bs.iter_mut().enumerate().skip(3).step_by(1001) {
            *b = match i % 4 {
                0 => Aabb::EMPTY,
                1 => Aabb {
                    min: Vec3::splat(f32::NEG_INFINITY),
                    max: Vec3::ZERO,
                },
                2 => Aabb {
                    min: Vec3::splat(f32::NAN),
                    max: Vec3::ONE,
                },
                _ => Aabb {
                    min: Vec3::new(-0.0, 0.0, -0.0),
                    max: Vec3::new(0.0, -0.0, 0.5),
                },
            };
        }
        let opt = BuildOptions {
            block: 4,
            ..BuildOptions::default()
        };
        let serial = BuildOptions {
            parallel_threshold: usize::MAX,
            ..opt
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let (tree, order) = pool.install(|| Bvh::build(&bs, opt));
        let (tree1, order1) = Bvh::build(&bs, serial);
        assert!(tree.node_count() > n / 40);
        assert!(order.len() < n && order.len() > n - n / 1000);
        assert_eq!(order, order1);
        assert_eq!(tree, tree1);
    }

    #[test]
    fn stack_spills_instead_of_overflowing() {
        let mut buffer = std::mem::MaybeUninit::uninit();
        let mut st = Stack::<u32>::new(&mut buffer);
        for i in 0..(3 * STACK as u32) {
            st.push(i);
        }
        for i in (0..(3 * STACK as u32)).rev() {
            assert_eq!(st.pop(), Some(i));
        }
        assert_eq!(st.pop(), None);
    }

    #[test]
    fn identical_boxes_still_split_into_small_leaves() {
        let b = vec![
            Aabb {
                min: Vec3::ZERO,
                max: Vec3::ONE
            };
            100
        ];
        let (bvh, _) = Bvh::build(&b, BuildOptions::default());
        assert!(bvh.leaves().iter().all(|l| l.1 as usize <= 8));
    }

    /// The stream walks give what the single-ray walks give, ray by ray, when the leaves are
    /// boxes hit at their centre's distance.
    #[test]
    fn stream_walks_match_single_walks() {
        let b = boxes(2000);
        let (bvh, order) = Bvh::build(&b, BuildOptions::default());
        let rays: Vec<Ray> = (0..700u32)
            .map(|i| {
                let u = |k| crate::sampler::uniform(2, i, k, 0, 0);
                let o = Vec3::new(u(0), u(1), u(2)) * 12.0 - 1.0;
                let d = (Vec3::new(u(3), u(4), u(5)) - 0.5).normalize();
                Ray::new(o, d)
            })
            .collect();
        let reach: Vec<f32> = (0..rays.len())
            .map(|i| [f32::INFINITY, 4.0][i % 2])
            .collect();
        // a primitive is "hit" where the ray passes within 0.2 of its box's centre
        let t_of = |r: &Ray, p: u32, t_max: f32| {
            let bb = b[order[p as usize] as usize];
            let c = (bb.min + bb.max) * 0.5;
            let t = (c - r.o).dot(r.d);
            (t > 0.0 && t < t_max && (r.o + r.d * t - c).length() < 0.2).then_some(t)
        };
        let single: Vec<Option<f32>> = rays
            .iter()
            .zip(&reach)
            .map(|(r, &t)| bvh.closest(&RayInv::new(r), t, |p, t_max| t_of(r, p, t_max)))
            .collect();
        let mut many = vec![None; rays.len()];
        bvh.closest_many(
            &reach,
            |i| RayInv::new(&rays[i]),
            |i, first, count, t_max| {
                let mut t_max = t_max;
                let mut found = None;
                for p in first..first + count {
                    if let Some(t) = t_of(&rays[i], p, t_max) {
                        (t_max, found) = (t, Some(t));
                    }
                }
                found
            },
            |_, _| {},
            |i, t| many[i] = t,
        );
        assert_eq!(many, single);
        assert!(single.iter().filter(|t| t.is_some()).count() > 50);
        let single: Vec<bool> = rays
            .iter()
            .zip(&reach)
            .map(|(r, &t)| bvh.any(&RayInv::new(r), t, |p, t_max| t_of(r, p, t_max).is_some()))
            .collect();
        let mut many = vec![false; rays.len()];
        bvh.any_many(
            &reach,
            |i| RayInv::new(&rays[i]),
            |i, first, count, t_max| {
                (first..first + count).any(|p| t_of(&rays[i], p, t_max).is_some())
            },
            |_, _| {},
            &mut many,
        );
        assert_eq!(many, single);
    }

    /// The 8-wide AVX node test gives the 4-wide SSE test's bits: mask and entry distances, for
    /// nodes with empty slots and boxes the ray touches, misses or starts in, and rays with
    /// zero, negative-zero and tiny direction components. Both walks (single and stream) at
    /// both levels give the same answers.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_and_sse_node_tests_agree_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX on this CPU: only the SSE path runs here");
            return;
        }
        let b = boxes(3000);
        let (bvh, order) = Bvh::build(&b, BuildOptions::default());
        let mut checked = 0;
        for i in 0..4000u32 {
            let u = |k| crate::sampler::uniform(4, i, k, 0, 0);
            let o = Vec3::new(u(0), u(1), u(2)) * 12.0 - 1.0;
            let mut d = (Vec3::new(u(3), u(4), u(5)) - 0.5).normalize();
            match i % 5 {
                0 => d.x = 0.0,
                1 => d.y = -0.0,
                2 => d.z = 1e-35,
                // at a box's corner: the slabs' entries and exits meet there, and rounding
                // (and the exit's widening) decide whether the ray touches it
                _ => d = (b[i as usize % b.len()].max - o).normalize(),
            }
            let r = RayInv::new(&Ray::new(o, d));
            let t_max = [f32::INFINITY, 3.0, 0.0][i as usize % 3];
            for n in &bvh.nodes {
                let (m4, n4) = r.hits(n, t_max);
                // SAFETY: the CPU has AVX, as checked above
                let (m8, n8) = unsafe { r.hits_avx(n, t_max) };
                assert_eq!(m4, m8);
                assert_eq!(n4.map(f32::to_bits), n8.map(f32::to_bits));
                checked += m4.count_ones();
            }
            let leaf = |p: u32, t_max: f32| (order[p as usize] % 3 == 0).then_some(t_max * 0.5);
            let at = |avx: bool| {
                let mut found = None;
                let mut count = |first: u32, c: u32, t_max: f32| {
                    let mut t_max = t_max;
                    for p in first..first + c {
                        if let Some(t) = leaf(p, t_max) {
                            (t_max, found) = (t, Some((t, p)));
                        }
                    }
                    found.map(|f| f.0)
                };
                let t = if avx {
                    // SAFETY: the CPU has AVX
                    unsafe { bvh.closest_leaves_avx(&r, 50.0, &mut count) }
                } else {
                    bvh.closest_leaves_in::<false, _>(&r, 50.0, &mut count)
                };
                (t, found)
            };
            assert_eq!(at(false), at(true));
        }
        assert!(checked > 1000, "{checked} children hit");
    }

    #[test]
    fn nan_and_axis_parallel_rays() {
        let b = boxes(100);
        let (bvh, order) = Bvh::build(&b, BuildOptions::default());
        let target = b[0];
        let c = (target.min + target.max) * 0.5;
        // axis-parallel ray (zero components) through a box
        let r = Ray::new(Vec3::new(c.x, c.y, -5.0), Vec3::Z);
        let hit = bvh.closest(&RayInv::new(&r), f32::INFINITY, |i, _| {
            (order[i as usize] == 0).then_some(1.0)
        });
        assert_eq!(hit, Some(1.0));
        // negative zero components (as in -Vec3::Z) are backwards, like their reciprocal
        let r = Ray::new(Vec3::new(c.x, c.y, 5.0), -Vec3::Z);
        assert!(r.d.x.is_sign_negative());
        let hit = bvh.closest(&RayInv::new(&r), f32::INFINITY, |i, _| {
            (order[i as usize] == 0).then_some(1.0)
        });
        assert_eq!(hit, Some(1.0));
        // NaN anywhere: nothing
        for r in [
            Ray::new(Vec3::new(f32::NAN, c.y, -5.0), Vec3::Z),
            Ray::new(Vec3::new(c.x, c.y, -5.0), Vec3::new(0.0, f32::NAN, 1.0)),
        ] {
            assert!(bvh
                .closest(&RayInv::new(&r), f32::INFINITY, |_, _| Some(1.0))
                .is_none());
            assert!(!bvh.any(&RayInv::new(&r), f32::INFINITY, |_, _| true));
        }
    }
}
