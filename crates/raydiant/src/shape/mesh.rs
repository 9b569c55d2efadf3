//! Triangle meshes: a vertex buffer, triangles, optional vertex normals and uv, and a BVH over
//! the triangles. A mesh is shared (`Arc`) by every object that places it: instancing costs one
//! transform per instance, not a copy of the triangles.

#[cfg(doc)]
use super::triangle::moller_trumbore_edges;
use super::triangle::uv_frame;
use super::{Candidate, LocalHit};
use crate::accel::bvh::{BuildOptions, Bvh, Packet, RayInv, PACKET};
use crate::math::{Aabb, Ray, Vec2, Vec3};
use glam::Vec4;
use rayon::prelude::*;

/// Four triangles prepared for intersection together, one per SIMD lane: `A`, `E1 = B - A`,
/// `E2 = C - A`, each coordinate a row of four (144 bytes, 36 per triangle). A leaf of the BVH is
/// one or more blocks; lanes past its last triangle have zero edges and are never hit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct Tri4 {
    a: [[f32; 4]; 3],
    e1: [[f32; 4]; 3],
    e2: [[f32; 4]; 3],
}

impl Tri4 {
    pub(crate) const EMPTY: Tri4 = Tri4 {
        a: [[0.0; 4]; 3],
        e1: [[0.0; 4]; 3],
        e2: [[0.0; 4]; 3],
    };

    pub(crate) fn set(&mut self, lane: usize, a: Vec3, e1: Vec3, e2: Vec3) {
        for k in 0..3 {
            self.a[k][lane] = a[k];
            self.e1[k][lane] = e1[k];
            self.e2[k][lane] = e2[k];
        }
    }

    fn lane(&self, lane: usize) -> (Vec3, Vec3, Vec3) {
        let g = |m: &[[f32; 4]; 3]| Vec3::new(m[0][lane], m[1][lane], m[2][lane]);
        (g(&self.a), g(&self.e1), g(&self.e2))
    }

    /// Möller-Trumbore ([`moller_trumbore_edges`]) on four triangles at once, with the same
    /// operations in the same order, so each lane's `t`, `u`, `v` are bit for bit the scalar
    /// test's. Returns the lanes hit in `(0, t_max)` as a bit mask, and `t`, `u`, `v` per lane.
    #[inline]
    pub(crate) fn hit(&self, r: &Ray4, t_max: f32) -> (u32, Vec4, Vec4, Vec4) {
        let row = |m: &[[f32; 4]; 3]| [Vec4::from(m[0]), Vec4::from(m[1]), Vec4::from(m[2])];
        let (a, e1, e2) = (row(&self.a), row(&self.e1), row(&self.e2));
        let d = &r.d;
        // p = d x E2, det = p . E1
        let p = [
            d[1] * e2[2] - e2[1] * d[2],
            d[2] * e2[0] - e2[2] * d[0],
            d[0] * e2[1] - e2[0] * d[1],
        ];
        let det = p[0] * e1[0] + p[1] * e1[1] + p[2] * e1[2];
        let f = Vec4::ONE / det;
        let s = [r.o[0] - a[0], r.o[1] - a[1], r.o[2] - a[2]];
        let u = f * (p[0] * s[0] + p[1] * s[1] + p[2] * s[2]);
        // q = s x E1
        let q = [
            s[1] * e1[2] - e1[1] * s[2],
            s[2] * e1[0] - e1[2] * s[0],
            s[0] * e1[1] - e1[0] * s[1],
        ];
        let v = f * (q[0] * d[0] + q[1] * d[1] + q[2] * d[2]);
        let t = f * (q[0] * e2[0] + q[1] * e2[1] + q[2] * e2[2]);
        let ok = det.cmpne(Vec4::ZERO)
            & det.is_finite_mask()
            & u.cmpge(Vec4::ZERO)
            & u.cmple(Vec4::ONE)
            & v.cmpge(Vec4::ZERO)
            & (u + v).cmple(Vec4::ONE)
            & t.cmpgt(Vec4::ZERO)
            & t.cmplt(Vec4::splat(t_max));
        (ok.bitmask(), t, u, v)
    }

    /// The nearest lane hit in `(0, t_max)`, with its `t, u, v`; on a tie the first lane, as a
    /// scalar loop over the four would keep.
    #[inline]
    pub(crate) fn nearest(&self, r: &Ray4, t_max: f32) -> Option<(usize, f32, f32, f32)> {
        let (mask, t, u, v) = self.hit(r, t_max);
        if mask == 0 {
            return None;
        }
        let mut lane = mask.trailing_zeros() as usize;
        let mut m = mask & (mask - 1);
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            if t[k] < t[lane] {
                lane = k;
            }
            m &= m - 1;
        }
        Some((lane, t[lane], u[lane], v[lane]))
    }
}

/// A ray's origin and direction, each coordinate in all four lanes.
pub(crate) struct Ray4 {
    o: [Vec4; 3],
    d: [Vec4; 3],
}

impl Ray4 {
    #[inline]
    pub(crate) fn new(ray: &Ray) -> Ray4 {
        Ray4 {
            o: [0, 1, 2].map(|k| Vec4::splat(ray.o[k])),
            d: [0, 1, 2].map(|k| Vec4::splat(ray.d[k])),
        }
    }
}

/// Eight rays, a lane each: their origins' and directions' coordinates (for a packet's leaf
/// tests, [`Mesh::hit_packets`]).
pub(crate) struct Ray8 {
    #[cfg(target_arch = "x86_64")]
    o: [std::arch::x86_64::__m256; 3],
    #[cfg(target_arch = "x86_64")]
    d: [std::arch::x86_64::__m256; 3],
}

impl Ray8 {
    #[inline(always)]
    fn new(rays: [&Ray; PACKET]) -> Ray8 {
        #[cfg(target_arch = "x86_64")]
        {
            let mut rows = [[0.0f32; PACKET]; 6];
            for (l, r) in rays.iter().enumerate() {
                for a in 0..3 {
                    rows[a][l] = r.o[a];
                    rows[3 + a][l] = r.d[a];
                }
            }
            // SAFETY: `__m256` is eight `f32` lanes, the array's size, and any bits are a
            // valid value of it (no instruction is run: the value is moved as it is)
            let v = |k: usize| unsafe {
                std::mem::transmute::<[f32; PACKET], std::arch::x86_64::__m256>(rows[k])
            };
            Ray8 {
                o: [v(0), v(1), v(2)],
                d: [v(3), v(4), v(5)],
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = rays;
            Ray8 {}
        }
    }
}

/// A per-triangle array in stored order from one indexed by input triangle (`original` maps
/// the first to the second), `pad` in the empty lanes.
fn per_slot<T: Copy>(original: &[u32], pad: T, f: impl Fn(usize) -> T) -> Vec<T> {
    original
        .iter()
        .map(|&t| if t == PADDING { pad } else { f(t as usize) })
        .collect()
}

/// Triangles per block.
const LANES: u32 = 4;
/// A `original` entry for a block's empty lane.
const PADDING: u32 = u32::MAX;

/// A mesh ready to be intersected. Triangles are stored in BVH order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The triangles in blocks of four, in BVH order: triangle `i` is lane `i % 4` of block
    /// `i / 4` (a leaf starts a new block, so some lanes are empty).
    tris: Vec<Tri4>,
    /// Vertex indices per triangle, in BVH order; kept only when there are vertex normals or uv.
    indices: Vec<[u32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    /// A second set of uv, vertex colours (RGBA) and tangents (xyz, and w the sign of the
    /// bitangent, glTF's convention), one per vertex each or empty.
    uvs1: Vec<[f32; 2]>,
    colors: Vec<[f32; 4]>,
    tangents: Vec<[f32; 4]>,
    /// Material slot per triangle, in BVH order; empty when the whole mesh has one material.
    materials: Vec<u32>,
    /// The one material slot of every triangle, when the file gave slots that are all the same.
    uniform_material: Option<u32>,
    /// For each stored triangle, its index among the triangles given to [`Mesh::new`]
    /// ([`PADDING`] for an empty lane).
    original: Vec<u32>,
    /// Triangles kept (not counting empty lanes).
    triangles: usize,
    bvh: Bvh,
    vertex_count: usize,
    /// Triangles dropped because they had no area (or a bad vertex index).
    pub degenerate: usize,
}

/// What a mesh is made of, as a loader reads it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex indices of each triangle.
    pub indices: Vec<[u32; 3]>,
    /// One per vertex, or empty.
    pub normals: Vec<[f32; 3]>,
    /// One per vertex, or empty.
    pub uvs: Vec<[f32; 2]>,
    /// A second set of uv: one per vertex, or empty.
    pub uvs1: Vec<[f32; 2]>,
    /// Vertex colours, RGBA (linear): one per vertex, or empty.
    pub colors: Vec<[f32; 4]>,
    /// Tangents along increasing u, with `w = +-1` the side of the bitangent (`B = w N x T`,
    /// glTF's convention): one per vertex, or empty (then they follow from the uv).
    pub tangents: Vec<[f32; 4]>,
    /// One material slot per triangle, or empty.
    pub materials: Vec<u32>,
}

impl Mesh {
    /// Builds the mesh: drops degenerate triangles (counted in `degenerate`), builds the BVH with
    /// the surface area heuristic (in parallel), and stores the triangles in BVH order.
    pub fn new(data: MeshData) -> Mesh {
        let MeshData {
            positions,
            indices,
            normals,
            uvs,
            uvs1,
            colors,
            tangents,
            materials,
        } = data;
        let n_v = positions.len();
        fn per_vertex<T>(v: Vec<T>, n: usize) -> Vec<T> {
            if v.len() == n {
                v
            } else {
                Vec::new()
            }
        }
        let normals = per_vertex(normals, n_v);
        let uvs = per_vertex(uvs, n_v);
        let uvs1 = per_vertex(uvs1, n_v);
        let colors = per_vertex(colors, n_v);
        let tangents = per_vertex(tangents, n_v);
        let per_tri_material =
            materials.len() == indices.len() && materials.iter().any(|&m| m != materials[0]);
        let pos = |i: u32| Vec3::from(positions[i as usize]);

        // Each triangle's box, on rayon's threads; a degenerate triangle (or one naming a vertex
        // the file lacks) gets the empty box, which the build leaves out of the tree, so that
        // the order it returns holds the kept triangles' numbers in the file.
        let boxes: Vec<Aabb> = indices
            .par_iter()
            .map(|idx| {
                if idx.iter().any(|&i| i as usize >= n_v) {
                    return Aabb::EMPTY;
                }
                let [a, b, c] = idx.map(pos);
                let area2 = (b - a).cross(c - a).length_squared();
                if !(area2 > 0.0) || !area2.is_finite() {
                    return Aabb::EMPTY;
                }
                Aabb::from_points([a, b, c])
            })
            .collect();

        // SAH in units of four-triangle block tests, a node test costing about one block:
        // leaves up to 8 (two blocks). Measured on the bunny and the dragon against leaves of 8
        // single triangles: ~53 instead of ~72 bytes per triangle, and faster; leaves of 12
        // and traversal costs 0.5 and 1.5 were no better.
        let opt = BuildOptions {
            max_leaf: 8,
            traversal_cost: 1.0,
            block: LANES as usize,
            ..BuildOptions::default()
        };
        let (mut bvh, order) = Bvh::build(&boxes, opt);
        drop(boxes);
        let degenerate = indices.len() - order.len();
        // Each leaf's triangles go into blocks of four of their own: a leaf's `first` becomes its
        // first block, and the stored order gains empty lanes.
        // The leaves tile the order in runs: each leaf's count is noted at its first position,
        // the runs are walked in order (giving each its first block, which replaces the count),
        // and every leaf then looks its block up: no list of leaves to sort and search.
        let mut at = vec![0u32; order.len()];
        bvh.map_leaves(|first, count| {
            at[first as usize] = count;
            first
        });
        let mut original = Vec::with_capacity(order.len() + order.len() / 2);
        let mut first = 0;
        while first < order.len() {
            // (a count of at least one: a walk that met no leaf start could not move on)
            let count = (at[first] as usize).max(1);
            at[first] = original.len() as u32 / LANES;
            original.extend_from_slice(&order[first..(first + count).min(order.len())]);
            while original.len() % LANES as usize != 0 {
                original.push(PADDING);
            }
            first += count;
        }
        bvh.map_leaves(|first, _| at[first as usize]);
        // (on rayon's threads, each block written once, straight into the vector)
        let tris: Vec<Tri4> = original
            .par_chunks(LANES as usize)
            .map(|slots| {
                let mut block = Tri4::EMPTY;
                for (lane, &t) in slots.iter().enumerate() {
                    if t != PADDING {
                        let [a, b, c] = indices[t as usize].map(pos);
                        block.set(lane, a, b - a, c - a);
                    }
                }
                block
            })
            .collect();
        let keep_indices = !normals.is_empty()
            || !uvs.is_empty()
            || !uvs1.is_empty()
            || !colors.is_empty()
            || !tangents.is_empty();
        Mesh {
            tris,
            indices: if keep_indices {
                per_slot(&original, [0; 3], |t| indices[t])
            } else {
                Vec::new()
            },
            normals,
            uvs,
            uvs1,
            colors,
            tangents,
            materials: if per_tri_material {
                per_slot(&original, 0, |t| materials[t])
            } else {
                Vec::new()
            },
            uniform_material: if materials.len() == indices.len() && !per_tri_material {
                materials.first().copied()
            } else {
                None
            },
            triangles: order.len(),
            original,
            bvh,
            vertex_count: n_v,
            degenerate,
        }
    }

    /// Triangles kept (degenerate ones are dropped).
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// Vertices in the file.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// True when the mesh interpolates vertex normals.
    pub fn has_normals(&self) -> bool {
        !self.normals.is_empty()
    }

    /// Bytes of acceleration and triangle data: BVH nodes, prepared triangles (empty lanes
    /// included), and the index and material arrays kept for shading (not the vertex attributes,
    /// nor `original`, which only maps hits back to the file's triangle numbers).
    pub fn accel_bytes(&self) -> usize {
        self.bvh.bytes()
            + self.tris.len() * std::mem::size_of::<Tri4>()
            + self.indices.len() * 12
            + self.materials.len() * 4
    }

    /// The corners of stored triangle `i`.
    pub fn triangle(&self, i: u32) -> [Vec3; 3] {
        let (a, e1, e2) = self.tris[(i / LANES) as usize].lane((i % LANES) as usize);
        [a, a + e1, a + e2]
    }

    /// The corners of every triangle (in stored order, empty lanes left out).
    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        (0..self.original.len() as u32)
            .filter(|&i| self.original[i as usize] != PADDING)
            .map(|i| self.triangle(i))
    }

    /// The edges that an odd number of triangles share, by vertex position (0 for a closed
    /// surface, where every edge has a triangle on each side; a seam of uv or normals, where
    /// the file splits a vertex, still counts as shared).
    pub fn boundary_edges(&self) -> usize {
        let key = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut count: std::collections::HashMap<([u32; 3], [u32; 3]), u32> =
            std::collections::HashMap::new();
        for t in self.triangles() {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (a, b) = (key(a), key(b));
                *count
                    .entry(if a < b { (a, b) } else { (b, a) })
                    .or_default() += 1;
            }
        }
        count.values().filter(|&&n| n % 2 == 1).count()
    }

    /// The file's triangle number of stored triangle `i` (as a hit's `part` reports it).
    pub fn original_index(&self, i: u32) -> u32 {
        self.original[i as usize]
    }

    /// Material slot of stored triangle `i`, when the file gave the mesh material slots.
    pub fn material_slot(&self, i: u32) -> Option<u32> {
        self.materials
            .get(i as usize)
            .copied()
            .or(self.uniform_material)
    }

    /// The box around every triangle.
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// Nearest triangle hit: `part` is the stored triangle, `(u, v)` its barycentrics.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        self.nearest(ray, t_max, false)
    }

    /// Nearest triangle hit by the walk packets take ([`Bvh::closest_in_order`]): what
    /// [`Mesh::hit_packets`] finds for the ray in any packet. (The same triangle as
    /// [`Mesh::hit`] but where two are hit at the same distance.)
    #[inline]
    pub fn hit_in_order(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        self.nearest(ray, t_max, true)
    }

    /// The nearest triangle hit by the nearest-first walk, or by the walk in order.
    #[inline(always)]
    fn nearest(&self, ray: &Ray, t_max: f32, in_order: bool) -> Option<Candidate> {
        let r4 = Ray4::new(ray);
        let mut best = None;
        let leaf = |first, count, t_max| {
            let c = self.search_leaf(&r4, first, count, t_max)?;
            best = Some(c);
            Some(c.t)
        };
        if in_order {
            self.bvh
                .closest_in_order(&RayInv::in_order(ray), t_max, leaf)?;
        } else {
            self.bvh.closest_leaves(&RayInv::new(ray), t_max, leaf)?;
        }
        best
    }

    /// [`Mesh::hit_in_order`] for each of `rays` (each up to its `t_max`), walked through the
    /// BVH [`PACKET`] at a time: of each [`PACKET`] consecutive rays, those that share the first
    /// valid one's direction octant and main axis go as one packet ([`Bvh::closest_packet`]),
    /// the others alone. `out[i]` is bit for bit `hit_in_order(&rays[i], t_max[i])`, however
    /// the rays fall into packets.
    pub fn hit_packets(&self, rays: &[Ray], t_max: &[f32], out: &mut [Option<Candidate>]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len());
        #[cfg(target_arch = "x86_64")]
        if crate::accel::simd::avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.hit_packets_avx(rays, t_max, out) };
        }
        self.hit_packets_in::<false>(rays, t_max, out)
    }

    /// [`Mesh::hit_packets`] compiled for AVX, its leaves searched for all lanes at once.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn hit_packets_avx(&self, rays: &[Ray], t_max: &[f32], out: &mut [Option<Candidate>]) {
        self.hit_packets_in::<true>(rays, t_max, out)
    }

    #[inline(always)]
    fn hit_packets_in<const AVX: bool>(
        &self,
        rays: &[Ray],
        t_max: &[f32],
        out: &mut [Option<Candidate>],
    ) {
        for ((rays, t_max), out) in rays
            .chunks(PACKET)
            .zip(t_max.chunks(PACKET))
            .zip(out.chunks_mut(PACKET))
        {
            let ray = |l: usize| rays.get(l).unwrap_or(&rays[0]);
            let inv: [RayInv; PACKET] = std::array::from_fn(|l| RayInv::in_order(ray(l)));
            let packet = Packet::new(&inv[..rays.len()]);
            let r8 = Ray8::new(std::array::from_fn(ray));
            let mut reach = [0.0f32; PACKET];
            reach[..rays.len()].copy_from_slice(t_max);
            out.fill(None);
            self.bvh
                .closest_packet_in::<AVX, _>(&packet, &mut reach, |first, count, lanes, t| {
                    #[cfg(target_arch = "x86_64")]
                    if AVX {
                        // SAFETY: `AVX` is true only on a CPU with AVX
                        return unsafe { self.search_leaf_avx(&r8, first, count, lanes, t, out) };
                    }
                    let _ = &r8;
                    let mut m = lanes;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if let Some(c) = self.search_leaf(&Ray4::new(ray(l)), first, count, t[l]) {
                            t[l] = c.t;
                            out[l] = Some(c);
                        }
                    }
                });
            // the rays of another order than the packet's, alone
            for l in 0..rays.len() {
                if packet.lanes & (1 << l) == 0 {
                    out[l] = self.hit_in_order(&rays[l], t_max[l]);
                }
            }
        }
    }

    /// A leaf searched for the lanes `lanes` of a packet, each up to its `t[l]`, a triangle at
    /// a time for all eight rays ([`Tri4::hit`]'s operations lane for lane, so each ray's `t`,
    /// `u`, `v` are bit for bit the block test's): a lane takes a triangle nearer than its
    /// nearest so far, which is the block test's choice (the nearest lane of a block, the first
    /// of equal ones, if nearer than the blocks before).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn search_leaf_avx(
        &self,
        r: &Ray8,
        first: u32,
        count: u32,
        lanes: u32,
        t: &mut [f32; PACKET],
        out: &mut [Option<Candidate>],
    ) {
        use std::arch::x86_64::*;
        let mut tm = _mm256_loadu_ps(t.as_ptr());
        let (zero, one) = (_mm256_setzero_ps(), _mm256_set1_ps(1.0));
        let inf = _mm256_set1_ps(f32::INFINITY);
        let abs = _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX));
        let d = &r.d;
        for k in 0..count {
            let part = first * LANES + k;
            let b = &self.tris[(part / LANES) as usize];
            let lane = (part % LANES) as usize;
            let g = |m: &[[f32; 4]; 3]| m.map(|row| _mm256_set1_ps(row[lane]));
            let (a, e1, e2) = (g(&b.a), g(&b.e1), g(&b.e2));
            let (sub, mul, add) = (_mm256_sub_ps, _mm256_mul_ps, _mm256_add_ps);
            // (each operation as `Tri4::hit` writes it, its operands in the same order)
            let p = [
                sub(mul(d[1], e2[2]), mul(e2[1], d[2])),
                sub(mul(d[2], e2[0]), mul(e2[2], d[0])),
                sub(mul(d[0], e2[1]), mul(e2[0], d[1])),
            ];
            let det = add(add(mul(p[0], e1[0]), mul(p[1], e1[1])), mul(p[2], e1[2]));
            let f = _mm256_div_ps(one, det);
            let s = [sub(r.o[0], a[0]), sub(r.o[1], a[1]), sub(r.o[2], a[2])];
            let u = mul(
                f,
                add(add(mul(p[0], s[0]), mul(p[1], s[1])), mul(p[2], s[2])),
            );
            let q = [
                sub(mul(s[1], e1[2]), mul(e1[1], s[2])),
                sub(mul(s[2], e1[0]), mul(e1[2], s[0])),
                sub(mul(s[0], e1[1]), mul(e1[0], s[1])),
            ];
            let v = mul(
                f,
                add(add(mul(q[0], d[0]), mul(q[1], d[1])), mul(q[2], d[2])),
            );
            let tt = mul(
                f,
                add(add(mul(q[0], e2[0]), mul(q[1], e2[1])), mul(q[2], e2[2])),
            );
            let and = _mm256_and_ps;
            let ok = and(
                and(
                    and(
                        _mm256_cmp_ps::<_CMP_NEQ_UQ>(det, zero),
                        _mm256_cmp_ps::<_CMP_LT_OS>(and(det, abs), inf),
                    ),
                    and(
                        _mm256_cmp_ps::<_CMP_GE_OS>(u, zero),
                        _mm256_cmp_ps::<_CMP_LE_OS>(u, one),
                    ),
                ),
                and(
                    and(
                        _mm256_cmp_ps::<_CMP_GE_OS>(v, zero),
                        _mm256_cmp_ps::<_CMP_LE_OS>(add(u, v), one),
                    ),
                    and(
                        _mm256_cmp_ps::<_CMP_GT_OS>(tt, zero),
                        _mm256_cmp_ps::<_CMP_LT_OS>(tt, tm),
                    ),
                ),
            );
            let m = _mm256_movemask_ps(ok) as u32 & lanes;
            if m == 0 {
                continue;
            }
            let mut tv = [0.0f32; PACKET];
            let mut uv = [[0.0f32; PACKET]; 2];
            _mm256_storeu_ps(tv.as_mut_ptr(), tt);
            _mm256_storeu_ps(uv[0].as_mut_ptr(), u);
            _mm256_storeu_ps(uv[1].as_mut_ptr(), v);
            let mut bits = m;
            while bits != 0 {
                let l = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                t[l] = tv[l];
                out[l] = Some(Candidate {
                    t: tv[l],
                    u: uv[0][l],
                    v: uv[1][l],
                    part,
                });
            }
            tm = _mm256_loadu_ps(t.as_ptr());
        }
    }

    /// The nearest triangle hit in a leaf's blocks before `t_max`.
    #[inline(always)]
    fn search_leaf(&self, r4: &Ray4, first: u32, count: u32, t_max: f32) -> Option<Candidate> {
        let mut t_best = t_max;
        let mut found = None;
        for b in first..first + count.div_ceil(LANES) {
            if let Some((lane, t, u, v)) = self.tris[b as usize].nearest(r4, t_best) {
                t_best = t;
                found = Some(Candidate {
                    t,
                    u,
                    v,
                    part: b * LANES + lane as u32,
                });
            }
        }
        found
    }

    /// Is any triangle in a leaf's blocks hit before `t_max`?
    #[inline(always)]
    fn leaf_blocked(&self, r4: &Ray4, first: u32, count: u32, t_max: f32) -> bool {
        (first..first + count.div_ceil(LANES)).any(|b| self.tris[b as usize].hit(r4, t_max).0 != 0)
    }

    /// Is any triangle hit before `t_max`? Stops at the first one found.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let inv = RayInv::new(ray);
        let r4 = Ray4::new(ray);
        self.bvh.any_leaves(&inv, t_max, |first, count, t_max| {
            self.leaf_blocked(&r4, first, count, t_max)
        })
    }

    /// [`Mesh::hit`] for many rays at once (each up to its `t_max`), walked through the BVH
    /// together ([`Bvh::closest_many`]) so that one ray's cache misses overlap the others' work.
    /// `out[i]` is bit for bit what `hit(&rays[i], t_max[i])` returns.
    pub fn hit_many(&self, rays: &[Ray], t_max: &[f32], out: &mut [Option<Candidate>]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len());
        out.fill(None);
        self.bvh.closest_many(
            t_max,
            |i| RayInv::new(&rays[i]),
            |i, first, count, t_max| {
                let c = self.search_leaf(&Ray4::new(&rays[i]), first, count, t_max)?;
                out[i] = Some(c);
                Some(c.t)
            },
            |first, count| self.prefetch_leaf(first, count),
            |_, _| {},
        );
    }

    /// [`Mesh::occluded`] for many rays at once, as [`Mesh::hit_many`]: `out[i]` is whether
    /// `rays[i]` is blocked before `t_max[i]`.
    pub fn occluded_many(&self, rays: &[Ray], t_max: &[f32], out: &mut [bool]) {
        self.bvh.any_many(
            t_max,
            |i| RayInv::new(&rays[i]),
            |i, first, count, t_max| self.leaf_blocked(&Ray4::new(&rays[i]), first, count, t_max),
            |first, count| self.prefetch_leaf(first, count),
            out,
        );
    }

    /// Asks for a leaf's triangle blocks ahead of its test.
    #[inline(always)]
    fn prefetch_leaf(&self, first: u32, count: u32) {
        crate::math::prefetch_lines(&self.tris[first as usize], count.div_ceil(LANES) as usize);
    }

    /// Point, face normal, interpolated vertex normal (or the face normal), and uv (interpolated,
    /// or the barycentrics).
    pub fn surface(&self, _ray: &Ray, c: &Candidate) -> LocalHit {
        let (a, e1, e2) = self.tris[(c.part / LANES) as usize].lane((c.part % LANES) as usize);
        let p = a + e1 * c.u + e2 * c.v;
        let ng = e1.cross(e2).normalize();
        let w = 1.0 - c.u - c.v;
        let (mut ns, mut uv, mut dpdu, mut dpdv) = (ng, Vec2::new(c.u, c.v), e1, e2);
        if let Some(idx) = self.indices.get(c.part as usize) {
            if !self.normals.is_empty() {
                let n = idx.map(|i| Vec3::from(self.normals[i as usize]));
                let s = (n[0] * w + n[1] * c.u + n[2] * c.v).normalize_or_zero();
                if s != Vec3::ZERO && s.is_finite() {
                    ns = if s.dot(ng) < 0.0 { -s } else { s };
                }
            }
            if !self.uvs.is_empty() {
                let t = idx.map(|i| Vec2::from(self.uvs[i as usize]));
                uv = t[0] * w + t[1] * c.u + t[2] * c.v;
                let (d, dv) = uv_frame([a, a + e1, a + e2], t);
                if d != Vec3::ZERO {
                    dpdu = d;
                }
                if dv != Vec3::ZERO {
                    dpdv = dv;
                }
            }
            if !self.tangents.is_empty() {
                let t = idx.map(|i| Vec3::from_slice(&self.tangents[i as usize][..3]));
                let d = t[0] * w + t[1] * c.u + t[2] * c.v;
                if d != Vec3::ZERO && d.is_finite() {
                    dpdu = d;
                }
            }
        }
        LocalHit {
            t: c.t,
            p,
            ng,
            ns,
            uv,
            dpdu,
            dpdv,
        }
    }
}

impl Mesh {
    /// True when a hit has more to say than its uv: a second uv set, vertex colours, or a
    /// tangent frame from uv or tangents.
    pub fn has_attributes(&self) -> bool {
        !self.uvs.is_empty()
            || !self.uvs1.is_empty()
            || !self.colors.is_empty()
            || !self.tangents.is_empty()
    }

    /// At hit `c`: the second uv set (the first where there is none), the vertex colour (white
    /// where there is none), and the side of the bitangent, `+1` where `(dp/du, dp/dv, n)` is
    /// right-handed with the face normal `e1 x e2`, `-1` where the uv are mirrored (a
    /// tangent's `w`, or the sign of the uv's orientation).
    pub fn attributes(&self, c: &Candidate) -> (Option<Vec2>, [f32; 4], f32) {
        let Some(idx) = self.indices.get(c.part as usize) else {
            return (None, [1.0; 4], 1.0);
        };
        let w = 1.0 - c.u - c.v;
        let uv1 = (!self.uvs1.is_empty()).then(|| {
            let t = idx.map(|i| Vec2::from(self.uvs1[i as usize]));
            t[0] * w + t[1] * c.u + t[2] * c.v
        });
        let color = if self.colors.is_empty() {
            [1.0; 4]
        } else {
            let k = idx.map(|i| glam::Vec4::from(self.colors[i as usize]));
            (k[0] * w + k[1] * c.u + k[2] * c.v).to_array()
        };
        let sign = if let Some(t) = idx.first().and_then(|&i| self.tangents.get(i as usize)) {
            if t[3] < 0.0 {
                -1.0
            } else {
                1.0
            }
        } else if self.uvs.is_empty() {
            1.0
        } else {
            let t = idx.map(|i| Vec2::from(self.uvs[i as usize]));
            let (d1, d2) = (t[1] - t[0], t[2] - t[0]);
            if d1.x * d2.y - d1.y * d2.x < 0.0 {
                -1.0
            } else {
                1.0
            }
        };
        (uv1, color, sign)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::bvh::IN_FLIGHT;
    use crate::shape::Triangle;

    /// A random soup of triangles.
    pub fn soup(n: usize, seed: u64) -> MeshData {
        let r = |i: usize, k: u32| crate::sampler::uniform(seed, i as u32, k, 0, 0);
        let mut d = MeshData::default();
        for i in 0..n {
            let c = Vec3::new(r(i, 0), r(i, 1), r(i, 2)) * 4.0;
            for k in 0..3 {
                let off = Vec3::new(r(i, 3 + 3 * k), r(i, 4 + 3 * k), r(i, 5 + 3 * k)) - 0.5;
                d.positions.push((c + off * 0.6).to_array());
            }
            let b = 3 * i as u32;
            d.indices.push([b, b + 1, b + 2]);
        }
        d
    }

    #[test]
    fn closest_hit_equals_brute_force() {
        let data = soup(500, 3);
        let mesh = Mesh::new(data.clone());
        assert_eq!(mesh.triangle_count(), 500);
        let tris: Vec<Triangle> = data
            .indices
            .iter()
            .map(|i| {
                let [a, b, c] = i.map(|k| Vec3::from(data.positions[k as usize]));
                Triangle::new(a, b, c)
            })
            .collect();
        let mut hits = 0;
        for i in 0..2000u32 {
            let u = |k| crate::sampler::uniform(11, i, k, 0, 0);
            let o = Vec3::new(u(0), u(1), u(2)) * 8.0 - 2.0;
            let d = (Vec3::new(u(3), u(4), u(5)) - 0.5).normalize();
            let ray = Ray::new(o, d);
            let brute = tris
                .iter()
                .enumerate()
                .filter_map(|(k, t)| t.hit(&ray, f32::INFINITY).map(|c| (c.t, k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = mesh.hit(&ray, f32::INFINITY);
            match (brute, got) {
                (None, None) => assert!(!mesh.occluded(&ray, f32::INFINITY)),
                (Some((t, k)), Some(c)) => {
                    hits += 1;
                    assert_eq!(t, c.t, "same t");
                    assert_eq!(k as u32, mesh.original_index(c.part), "same triangle");
                    assert!(mesh.occluded(&ray, f32::INFINITY));
                    assert!(!mesh.occluded(&ray, t * 0.999));
                }
                (b, g) => panic!("brute {b:?} vs bvh {g:?}"),
            }
        }
        assert!(hits > 100, "{hits}");
    }

    /// Streams ([`Mesh::hit_many`], [`Mesh::occluded_many`]) answer every ray bit for bit as
    /// the single-ray walks do: a big mesh (many nodes, stacks), a tiny one (a leaf root),
    /// rays that miss, start inside, carry NaN or are cut short, in batches of every length
    /// around the number of rays kept in flight.
    #[test]
    fn streams_answer_as_single_rays() {
        for (n, seed) in [(3000, 5), (3, 7)] {
            let mesh = Mesh::new(soup(n, seed));
            let rays: Vec<(Ray, f32)> = (0..1500u32)
                .map(|i| {
                    let u = |k| crate::sampler::uniform(13, i, k, 0, 0);
                    let o = Vec3::new(u(0), u(1), u(2)) * 8.0 - 2.0;
                    // aimed near a triangle, so that most rays hit even three of them
                    let [a, b, c] = mesh.triangle(i % n as u32);
                    let p = a + (b - a) * u(3) + (c - a) * (1.0 - u(3)) * u(4);
                    let mut d = (p - o + Vec3::splat(0.1 * (u(5) - 0.5))).normalize();
                    if i % 97 == 0 {
                        d.y = f32::NAN;
                    }
                    let reach = match i % 3 {
                        0 => f32::INFINITY,
                        _ => 0.5 + 6.0 * u(6),
                    };
                    (Ray::new(o, d), reach)
                })
                .collect();
            let mut hits = 0;
            let mut blocked = 0;
            let mut at = 0;
            for len in (0..=2 * IN_FLIGHT + 1).cycle() {
                if at >= rays.len() {
                    break;
                }
                let batch = &rays[at..(at + len).min(rays.len())];
                at += batch.len();
                let (r, t): (Vec<Ray>, Vec<f32>) = batch.iter().copied().unzip();
                let mut found = vec![None; r.len()];
                let mut occluded = vec![true; r.len()];
                mesh.hit_many(&r, &t, &mut found);
                mesh.occluded_many(&r, &t, &mut occluded);
                for (k, ray) in r.iter().enumerate() {
                    let one = mesh.hit(ray, t[k]);
                    assert_eq!(
                        found[k].map(|c| (c.t.to_bits(), c.u.to_bits(), c.v.to_bits(), c.part)),
                        one.map(|c| (c.t.to_bits(), c.u.to_bits(), c.v.to_bits(), c.part))
                    );
                    assert_eq!(occluded[k], mesh.occluded(ray, t[k]));
                    hits += one.is_some() as usize;
                    blocked += occluded[k] as usize;
                }
            }
            assert!(
                hits > 50 && blocked > 50,
                "{n}: {hits} hits, {blocked} blocked"
            );
        }
    }

    /// Packets ([`Mesh::hit_packets`]) answer each ray bit for bit as the walk in order does
    /// for it alone ([`Mesh::hit_in_order`]), whichever rays share its packet: with the AVX
    /// tests and with the SSE ones; camera rays from several eyes (packets of one order, and
    /// packets whose rays run into several octants), rays that miss, carry NaN or are cut
    /// short, in runs of every length up to two packets. The walk in order finds the nearest
    /// hit: the distance the brute force finds, to the bit.
    #[test]
    fn packets_answer_as_each_ray_alone_in_order() {
        for (n, seed) in [(3000, 5), (3, 7)] {
            let data = soup(n, seed);
            let mesh = Mesh::new(data.clone());
            let tris: Vec<Triangle> = data
                .indices
                .iter()
                .map(|i| {
                    let [a, b, c] = i.map(|k| Vec3::from(data.positions[k as usize]));
                    Triangle::new(a, b, c)
                })
                .collect();
            let mut rays = Vec::new();
            // camera rays: a 24 x 24 image from each of three eyes, in raster order
            for (e, eye) in [
                Vec3::new(2.0, 2.0, 12.0),
                Vec3::new(-6.0, 3.0, -5.0),
                Vec3::new(2.1, 9.0, 1.9),
            ]
            .into_iter()
            .enumerate()
            {
                let fwd = (Vec3::splat(2.0) - eye).normalize();
                let right = fwd.cross(Vec3::Y + Vec3::X * 0.01).normalize();
                let up = right.cross(fwd);
                for j in 0..24 {
                    for i in 0..24 {
                        let (x, y) = ((i as f32 - 11.5) / 24.0, (j as f32 - 11.5) / 24.0);
                        let d = (fwd + right * x + up * y).normalize();
                        let reach = if (i + j + e) % 5 == 0 {
                            9.0
                        } else {
                            f32::INFINITY
                        };
                        rays.push((Ray::new(eye, d), reach));
                    }
                }
            }
            // rays every which way, aimed near a triangle
            for i in 0..600u32 {
                let u = |k| crate::sampler::uniform(17, i, k, 0, 0);
                let o = Vec3::new(u(0), u(1), u(2)) * 8.0 - 2.0;
                let [a, b, c] = mesh.triangle(i % n as u32);
                let p = a + (b - a) * u(3) + (c - a) * (1.0 - u(3)) * u(4);
                let mut d = (p - o + Vec3::splat(0.1 * (u(5) - 0.5))).normalize();
                if i % 97 == 0 {
                    d.z = f32::NAN;
                }
                rays.push((Ray::new(o, d), if i % 3 == 0 { 2.0 } else { f32::INFINITY }));
            }
            let bits = |c: Option<Candidate>| {
                c.map(|c| (c.t.to_bits(), c.u.to_bits(), c.v.to_bits(), c.part))
            };
            let (mut hits, mut at) = (0, 0);
            for len in (1..=2 * PACKET + 1).cycle() {
                if at >= rays.len() {
                    break;
                }
                let batch = &rays[at..(at + len).min(rays.len())];
                at += batch.len();
                let (r, t): (Vec<Ray>, Vec<f32>) = batch.iter().copied().unzip();
                let mut sse = vec![None; r.len()];
                mesh.hit_packets_in::<false>(&r, &t, &mut sse);
                let mut avx = vec![None; r.len()];
                mesh.hit_packets(&r, &t, &mut avx);
                for (k, ray) in r.iter().enumerate() {
                    let alone = mesh.hit_in_order(ray, t[k]);
                    assert_eq!(bits(sse[k]), bits(alone), "ray {}", at - r.len() + k);
                    assert_eq!(bits(avx[k]), bits(alone), "ray {}", at - r.len() + k);
                    let brute = tris
                        .iter()
                        .filter_map(|tri| tri.hit(ray, t[k]).map(|c| c.t))
                        .min_by(f32::total_cmp);
                    assert_eq!(alone.map(|c| c.t.to_bits()), brute.map(f32::to_bits));
                    hits += alone.is_some() as usize;
                }
            }
            assert!(hits > 100, "{n}: {hits} hits");
        }
    }

    #[test]
    fn degenerate_triangles_are_skipped_and_counted() {
        let mut d = soup(10, 1);
        d.positions.push([0.0; 3]);
        let z = d.positions.len() as u32 - 1;
        d.indices.push([z, z, z]);
        d.indices.push([0, 1, 999]);
        let m = Mesh::new(d);
        assert_eq!((m.triangle_count(), m.degenerate), (10, 2));
    }

    #[test]
    fn memory_per_triangle() {
        let m = Mesh::new(soup(20_000, 2));
        let per = m.accel_bytes() as f64 / m.triangle_count() as f64;
        // 44.9 with the wide nodes laid out by the dynamic program, 45.9 with the greedy
        // collapse before it (the soup and the build are deterministic)
        assert!(per < 45.5, "{per} bytes per triangle");
    }
}
