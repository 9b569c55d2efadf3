//! Triangle meshes: a vertex buffer, triangles, optional vertex normals and uv, and a BVH over
//! the triangles. A mesh is shared (`Arc`) by every object that places it: instancing costs one
//! transform per instance, not a copy of the triangles.

use super::triangle::moller_trumbore_edges;
use super::{Candidate, LocalHit};
use crate::accel::bvh::{BuildOptions, Bvh, RayInv};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// A triangle prepared for intersection: `A`, `E1 = B - A`, `E2 = C - A` (36 bytes).
#[derive(Clone, Copy, Debug, PartialEq)]
struct TriAccel {
    a: [f32; 3],
    e1: [f32; 3],
    e2: [f32; 3],
}

/// A mesh ready to be intersected. Triangles are stored in BVH order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    tris: Vec<TriAccel>,
    /// Vertex indices per triangle, in BVH order; kept only when there are vertex normals or uv.
    indices: Vec<[u32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    /// Material slot per triangle, in BVH order; empty when the whole mesh has one material.
    materials: Vec<u32>,
    /// For each stored triangle, its index among the triangles given to [`Mesh::new`].
    original: Vec<u32>,
    bvh: Bvh,
    vertex_count: usize,
    /// Triangles dropped because they had no area (or a bad vertex index).
    pub degenerate: usize,
}

/// What a mesh is made of, as a loader reads it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub indices: Vec<[u32; 3]>,
    /// One per vertex, or empty.
    pub normals: Vec<[f32; 3]>,
    /// One per vertex, or empty.
    pub uvs: Vec<[f32; 2]>,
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
            materials,
        } = data;
        let n_v = positions.len();
        let normals = if normals.len() == n_v {
            normals
        } else {
            Vec::new()
        };
        let uvs = if uvs.len() == n_v { uvs } else { Vec::new() };
        let per_tri_material =
            materials.len() == indices.len() && materials.iter().any(|&m| m != materials[0]);
        let pos = |i: u32| Vec3::from(positions[i as usize]);

        let mut kept: Vec<u32> = Vec::with_capacity(indices.len());
        let mut boxes: Vec<Aabb> = Vec::with_capacity(indices.len());
        for (t, idx) in indices.iter().enumerate() {
            if idx.iter().any(|&i| i as usize >= n_v) {
                continue;
            }
            let [a, b, c] = idx.map(pos);
            let area2 = (b - a).cross(c - a).length_squared();
            if !(area2 > 0.0) || !area2.is_finite() {
                continue;
            }
            kept.push(t as u32);
            boxes.push(Aabb::from_points([a, b, c]));
        }
        let degenerate = indices.len() - kept.len();
        let (bvh, order) = Bvh::build(&boxes, BuildOptions::default());
        let original: Vec<u32> = order.iter().map(|&k| kept[k as usize]).collect();
        let tris = original
            .iter()
            .map(|&t| {
                let [a, b, c] = indices[t as usize].map(pos);
                TriAccel {
                    a: a.to_array(),
                    e1: (b - a).to_array(),
                    e2: (c - a).to_array(),
                }
            })
            .collect();
        let keep_indices = !normals.is_empty() || !uvs.is_empty();
        Mesh {
            tris,
            indices: if keep_indices {
                original.iter().map(|&t| indices[t as usize]).collect()
            } else {
                Vec::new()
            },
            normals,
            uvs,
            materials: if per_tri_material {
                original.iter().map(|&t| materials[t as usize]).collect()
            } else {
                Vec::new()
            },
            original,
            bvh,
            vertex_count: n_v,
            degenerate,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    pub fn has_normals(&self) -> bool {
        !self.normals.is_empty()
    }

    /// Bytes of acceleration and triangle data: BVH nodes, prepared triangles, and the index and
    /// material arrays kept for shading (not the vertex attributes, nor `original`, which only
    /// maps hits back to the file's triangle numbers).
    pub fn accel_bytes(&self) -> usize {
        self.bvh.bytes()
            + self.tris.len() * std::mem::size_of::<TriAccel>()
            + self.indices.len() * 12
            + self.materials.len() * 4
    }

    /// The corners of stored triangle `i`.
    pub fn triangle(&self, i: u32) -> [Vec3; 3] {
        let t = &self.tris[i as usize];
        let a = Vec3::from(t.a);
        [a, a + Vec3::from(t.e1), a + Vec3::from(t.e2)]
    }

    /// The file's triangle number of stored triangle `i` (as a hit's `part` reports it).
    pub fn original_index(&self, i: u32) -> u32 {
        self.original[i as usize]
    }

    /// Material slot of stored triangle `i`, when the mesh has more than one.
    pub fn material_slot(&self, i: u32) -> Option<u32> {
        self.materials.get(i as usize).copied()
    }

    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    #[inline]
    fn tri_hit(&self, ray: &Ray, i: u32, t_max: f32) -> Option<(f32, f32, f32)> {
        let t = &self.tris[i as usize];
        moller_trumbore_edges(
            ray,
            Vec3::from(t.a),
            Vec3::from(t.e1),
            Vec3::from(t.e2),
            t_max,
        )
    }

    /// Nearest triangle hit: `part` is the stored triangle, `(u, v)` its barycentrics.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let inv = RayInv::new(ray);
        let mut best = None;
        self.bvh.closest(&inv, t_max, |i, t_max| {
            let (t, u, v) = self.tri_hit(ray, i, t_max)?;
            best = Some(Candidate { t, u, v, part: i });
            Some(t)
        })?;
        best
    }

    /// Is any triangle hit before `t_max`? Stops at the first one found.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let inv = RayInv::new(ray);
        self.bvh.any(&inv, t_max, |i, t_max| {
            self.tri_hit(ray, i, t_max).is_some()
        })
    }

    /// Point, face normal, interpolated vertex normal (or the face normal), and uv (interpolated,
    /// or the barycentrics).
    pub fn surface(&self, _ray: &Ray, c: &Candidate) -> LocalHit {
        let tri = &self.tris[c.part as usize];
        let (a, e1, e2) = (Vec3::from(tri.a), Vec3::from(tri.e1), Vec3::from(tri.e2));
        let p = a + e1 * c.u + e2 * c.v;
        let ng = e1.cross(e2).normalize();
        let w = 1.0 - c.u - c.v;
        let (mut ns, mut uv) = (ng, Vec2::new(c.u, c.v));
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
            }
        }
        LocalHit {
            t: c.t,
            p,
            ng,
            ns,
            uv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        assert!(per < 64.0, "{per} bytes per triangle");
    }
}
