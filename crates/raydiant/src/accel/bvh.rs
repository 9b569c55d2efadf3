//! A bounding volume hierarchy built with the surface area heuristic (SAH), binned, in parallel.
//!
//! The BVH knows only boxes. It is generic over what its leaves hold: the caller gives one box per
//! primitive, gets back the order in which to store its primitives, and passes a closure that
//! intersects primitive `i` (in that order) during traversal. One type serves the instance level
//! (objects of a scene) and the triangle level (a mesh).
//!
//! Layout: nodes are 32 bytes, in depth-first order, so a node's first child is the next node and
//! only the second child's index is stored. Traversal visits the child on the near side of the
//! split axis first, and keeps a fixed-size stack: no allocation per ray.

use crate::math::{Aabb, Ray, Vec3};

/// A flattened node: 32 bytes, two to a cache line.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Node {
    min: [f32; 3],
    /// Leaf: first primitive. Interior: index of the second child (the first is the next node).
    index: u32,
    max: [f32; 3],
    /// Leaf: number of primitives (at least 1). Interior: `INTERIOR | split axis`.
    count: u32,
}

const INTERIOR: u32 = 1 << 31;

impl Node {
    #[inline]
    fn is_leaf(&self) -> bool {
        self.count & INTERIOR == 0
    }
}

/// A ray prepared for slab tests: its reciprocal direction, with zero components replaced by a
/// tiny number of the same sign so that `0 * inf` (a NaN) cannot arise, and the sign of each
/// component for near-child-first traversal.
#[derive(Clone, Copy, Debug)]
pub struct RayInv {
    pub o: Vec3,
    pub inv_d: Vec3,
    pub neg: [bool; 3],
    /// False for a ray with a NaN or infinite component: it hits nothing.
    pub valid: bool,
}

impl RayInv {
    #[inline]
    pub fn new(ray: &Ray) -> RayInv {
        let tiny = |x: f32| {
            if x.abs() < 1e-30 {
                1e-30f32.copysign(x)
            } else {
                x
            }
        };
        let d = Vec3::new(tiny(ray.d.x), tiny(ray.d.y), tiny(ray.d.z));
        RayInv {
            o: ray.o,
            inv_d: d.recip(),
            neg: [ray.d.x < 0.0, ray.d.y < 0.0, ray.d.z < 0.0],
            valid: ray.o.is_finite() && ray.d.is_finite() && ray.d != Vec3::ZERO,
        }
    }

    /// Slab test against a node's box for `t` in `[0, t_max]`. The far distance is widened by
    /// `1 + 2 gamma_3` (pbrt's bound on the rounding error of the three operations that make it),
    /// so that rounding never makes a ray that touches a box miss it.
    #[inline]
    fn hits(&self, n: &Node, t_max: f32) -> Option<f32> {
        let t0 = (Vec3::from(n.min) - self.o) * self.inv_d;
        let t1 = (Vec3::from(n.max) - self.o) * self.inv_d;
        let t_near = t0.min(t1).max_element().max(0.0);
        let t_far = t0.max(t1).min_element() * (1.0 + 2.0 * GAMMA3);
        (t_near <= t_far.min(t_max)).then_some(t_near)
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
}

impl Default for BuildOptions {
    fn default() -> BuildOptions {
        BuildOptions {
            max_leaf: 8,
            traversal_cost: 1.0,
            parallel_threshold: 4096,
        }
    }
}

/// The hierarchy: nodes only. Primitives are stored by the caller in the order `build` returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
}

const BINS: usize = 16;
const STACK: usize = 128;
/// Below this depth the SAH decides; beyond it subtrees are halved, which adds at most 32 levels
/// for 2^32 primitives, so traversal never needs more than `STACK` entries.
const SAH_DEPTH: usize = 64;

impl Bvh {
    /// Builds over one box per primitive. Returns the BVH and the order in which the primitives
    /// must be stored: leaf ranges index into that order. Empty input gives an empty BVH.
    pub fn build(boxes: &[Aabb], options: BuildOptions) -> (Bvh, Vec<u32>) {
        let mut prims: Vec<Prim> = boxes
            .iter()
            .enumerate()
            .filter(|(_, b)| b.is_finite() && b.min.cmple(b.max).all())
            .map(|(i, b)| Prim {
                index: i as u32,
                bounds: *b,
                centroid: (b.min + b.max) * 0.5,
            })
            .collect();
        if prims.is_empty() {
            return (Bvh::default(), Vec::new());
        }
        let nodes = build_recursive(&mut prims, 0, 0, options);
        let order = prims.iter().map(|p| p.index).collect();
        (Bvh { nodes }, order)
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held by the nodes.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The box around everything.
    pub fn bounds(&self) -> Aabb {
        match self.nodes.first() {
            None => Aabb::EMPTY,
            Some(n) => Aabb {
                min: Vec3::from(n.min),
                max: Vec3::from(n.max),
            },
        }
    }

    /// Nearest hit: `leaf(i, t_max)` intersects primitive `i` (in build order) and returns the
    /// ray parameter of a hit closer than `t_max`, if any. Returns the nearest `t` found.
    #[inline]
    pub fn closest<F: FnMut(u32, f32) -> Option<f32>>(
        &self,
        ray: &RayInv,
        mut t_max: f32,
        mut leaf: F,
    ) -> Option<f32> {
        if self.nodes.is_empty() || !ray.valid {
            return None;
        }
        let mut found = None;
        let mut stack = [0u32; STACK];
        let mut sp = 0usize;
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if ray.hits(n, t_max).is_some() {
                if n.is_leaf() {
                    for p in n.index..n.index + n.count {
                        if let Some(t) = leaf(p, t_max) {
                            t_max = t;
                            found = Some(t);
                        }
                    }
                } else {
                    let axis = (n.count & 3) as usize;
                    let (near, far) = if ray.neg[axis] {
                        (n.index as usize, i + 1)
                    } else {
                        (i + 1, n.index as usize)
                    };
                    // the build bounds the depth (SAH_DEPTH + 32 < STACK), so this cannot overflow
                    stack[sp] = far as u32;
                    sp += 1;
                    i = near;
                    continue;
                }
            }
            if sp == 0 {
                return found;
            }
            sp -= 1;
            i = stack[sp] as usize;
        }
    }

    /// Any hit: true as soon as `leaf(i, t_max)` reports a hit (early exit, for shadow rays).
    #[inline]
    pub fn any<F: FnMut(u32, f32) -> bool>(&self, ray: &RayInv, t_max: f32, mut leaf: F) -> bool {
        if self.nodes.is_empty() || !ray.valid {
            return false;
        }
        let mut stack = [0u32; STACK];
        let mut sp = 0usize;
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if ray.hits(n, t_max).is_some() {
                if n.is_leaf() {
                    for p in n.index..n.index + n.count {
                        if leaf(p, t_max) {
                            return true;
                        }
                    }
                } else {
                    let axis = (n.count & 3) as usize;
                    let (near, far) = if ray.neg[axis] {
                        (n.index as usize, i + 1)
                    } else {
                        (i + 1, n.index as usize)
                    };
                    stack[sp] = far as u32;
                    sp += 1;
                    i = near;
                    continue;
                }
            }
            if sp == 0 {
                return false;
            }
            sp -= 1;
            i = stack[sp] as usize;
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Prim {
    index: u32,
    bounds: Aabb,
    centroid: Vec3,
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

/// Builds the subtree over `prims` (which start at `offset` in the final order) and returns its
/// nodes in depth-first order, with second-child indices relative to the subtree's first node.
fn build_recursive(
    prims: &mut [Prim],
    offset: usize,
    depth: usize,
    opt: BuildOptions,
) -> Vec<Node> {
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
    let n = prims.len();
    if n == 1 {
        return vec![leaf_node(&bounds, offset, 1)];
    }
    let cbounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.grow(p.centroid));
    let extent = cbounds.max - cbounds.min;

    // Binned SAH: for each axis, drop centroids into BINS bins, sweep to get the cost of every
    // split plane between bins: C = C_trav + (A_left N_left + A_right N_right) / A_parent.
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, split bin)
    for axis in 0..3 {
        if !(extent[axis] > 0.0) {
            continue;
        }
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3| (((c[axis] - cbounds.min[axis]) * scale) as usize).min(BINS - 1);
        let mut counts = [0usize; BINS];
        let mut boxes = [Aabb::EMPTY; BINS];
        for p in prims.iter() {
            let b = bin_of(p.centroid);
            counts[b] += 1;
            boxes[b] = boxes[b].union(p.bounds);
        }
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = acc.union(boxes[b]);
            cnt += counts[b];
            right_area[b] = half_area(&acc);
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
            acc = acc.union(boxes[b]);
            cnt += counts[b];
            if cnt == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = half_area(&acc) * cnt as f32 + right_area[b + 1] * right_count[b + 1] as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b));
            }
        }
    }
    let parent_area = half_area(&bounds).max(f32::MIN_POSITIVE);
    let leaf_cost = n as f32;
    let split = match best {
        Some((cost, axis, bin)) => {
            let sah = opt.traversal_cost + cost / parent_area;
            if sah >= leaf_cost && n <= opt.max_leaf {
                None
            } else {
                Some((axis, bin))
            }
        }
        None => None,
    };
    let mid = match split {
        Some((axis, bin)) => {
            let scale = BINS as f32 / extent[axis];
            let min = cbounds.min[axis];
            partition(prims, |p| {
                ((((p.centroid[axis] - min) * scale) as usize).min(BINS - 1)) <= bin
            })
        }
        None if n <= opt.max_leaf => return vec![leaf_node(&bounds, offset, n)],
        // all centroids coincide (or SAH found nothing) but too many for one leaf: split in half
        None => n / 2,
    };
    let mid = if mid == 0 || mid == n || depth >= SAH_DEPTH {
        n / 2
    } else {
        mid
    };
    let widest = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let axis = split.map_or(widest, |(a, _)| a);

    let (left, right) = prims.split_at_mut(mid);
    let (l_nodes, r_nodes) = if n > opt.parallel_threshold {
        rayon::join(
            || build_recursive(left, offset, depth + 1, opt),
            || build_recursive(right, offset + mid, depth + 1, opt),
        )
    } else {
        (
            build_recursive(left, offset, depth + 1, opt),
            build_recursive(right, offset + mid, depth + 1, opt),
        )
    };
    let mut nodes = Vec::with_capacity(1 + l_nodes.len() + r_nodes.len());
    nodes.push(Node {
        min: bounds.min.to_array(),
        index: (1 + l_nodes.len()) as u32,
        max: bounds.max.to_array(),
        count: INTERIOR | axis as u32,
    });
    let base_l = 1u32;
    nodes.extend(l_nodes.into_iter().map(|mut nd| {
        if !nd.is_leaf() {
            nd.index += base_l;
        }
        nd
    }));
    let base_r = nodes.len() as u32;
    nodes.extend(r_nodes.into_iter().map(|mut nd| {
        if !nd.is_leaf() {
            nd.index += base_r;
        }
        nd
    }));
    nodes
}

/// Moves the primitives for which `left` holds to the front; returns how many there are.
fn partition(prims: &mut [Prim], left: impl Fn(&Prim) -> bool) -> usize {
    let mut i = 0;
    for j in 0..prims.len() {
        if left(&prims[j]) {
            prims.swap(i, j);
            i += 1;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_are_32_bytes() {
        assert_eq!(std::mem::size_of::<Node>(), 32);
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
            for nd in &bvh.nodes {
                if nd.is_leaf() {
                    for p in nd.index..nd.index + nd.count {
                        seen[p as usize] += 1;
                        // the leaf's box holds the primitive's box
                        let pb = b[order[p as usize] as usize];
                        assert!(
                            Vec3::from(nd.min).cmple(pb.min).all()
                                && Vec3::from(nd.max).cmpge(pb.max).all()
                        );
                    }
                }
            }
            assert!(seen.iter().all(|&s| s == 1));
        }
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
        assert!(bvh
            .nodes
            .iter()
            .filter(|n| n.is_leaf())
            .all(|n| n.count as usize <= 8));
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
