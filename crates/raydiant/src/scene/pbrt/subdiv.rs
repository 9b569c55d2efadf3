//! Loop subdivision (Charles Loop, 1987), as pbrt-v4's `loopsubdiv` shape: each level splits
//! every triangle into four, moving the old vertices ("even") and placing a new one on every
//! edge ("odd") by Loop's weights; after the last level every vertex is moved to its place on the
//! limit surface. Boundaries follow the cubic B-spline of the boundary curve.
//!
//! - even interior vertex of valence `n`: `(1 - n beta) v + beta sum(neighbours)`, with
//!   `beta = 3/16` for `n = 3` and `3 / (8 n)` otherwise;
//! - even boundary vertex: `3/4 v + 1/8 (b0 + b1)` (its two boundary neighbours);
//! - odd vertex of an interior edge `ab` with opposite vertices `c, d`: `3/8 (a + b) + 1/8 (c + d)`;
//!   of a boundary edge: its midpoint;
//! - limit of an interior vertex: `(1 - n chi) v + chi sum(neighbours)` with
//!   `chi = 1 / (n + 3 / (8 beta))`; of a boundary vertex: `3/5 v + 1/5 (b0 + b1)`.
//!
//! Vertex normals are the area-weighted means of the faces' normals around each vertex of the
//! final mesh.

use crate::math::Vec3;
use crate::shape::MeshData;
use std::collections::HashMap;

fn beta(n: usize) -> f32 {
    if n == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * n as f32)
    }
}

/// Each vertex's neighbours (by shared edge) and, for a vertex on the boundary, its two boundary
/// neighbours.
struct Topology {
    neighbours: Vec<Vec<u32>>,
    boundary: Vec<Vec<u32>>,
    /// For each edge (lower index first): the vertices opposite it in its faces.
    edges: HashMap<(u32, u32), Vec<u32>>,
}

fn topology(n: usize, faces: &[[u32; 3]]) -> Topology {
    let mut edges: HashMap<(u32, u32), Vec<u32>> = HashMap::with_capacity(faces.len() * 3 / 2);
    for f in faces {
        for k in 0..3 {
            let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
            edges.entry((a.min(b), a.max(b))).or_default().push(c);
        }
    }
    let mut neighbours = vec![Vec::new(); n];
    let mut boundary = vec![Vec::new(); n];
    // in a fixed order (not the hash map's, which differs from run to run): the sums over the
    // neighbours must come out the same bits every time
    let mut keys: Vec<(u32, u32)> = edges.keys().copied().collect();
    keys.sort_unstable();
    for (a, b) in keys {
        let opp = &edges[&(a, b)];
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
        if opp.len() == 1 {
            boundary[a as usize].push(b);
            boundary[b as usize].push(a);
        }
    }
    Topology {
        neighbours,
        boundary,
        edges,
    }
}

/// The mesh subdivided `levels` times and pushed to the limit surface, with normals.
pub fn loop_subdivide(positions: &[[f32; 3]], faces: &[[u32; 3]], levels: u32) -> MeshData {
    let mut p: Vec<Vec3> = positions.iter().map(|v| Vec3::from(*v)).collect();
    let mut f: Vec<[u32; 3]> = faces.to_vec();
    for _ in 0..levels {
        let t = topology(p.len(), &f);
        let mut next: Vec<Vec3> = Vec::with_capacity(p.len() + t.edges.len());
        // even vertices
        for (i, v) in p.iter().enumerate() {
            let b = &t.boundary[i];
            next.push(match b.len() {
                0 => {
                    let nb = &t.neighbours[i];
                    if nb.is_empty() {
                        *v
                    } else {
                        let s: Vec3 = nb.iter().map(|&j| p[j as usize]).sum();
                        let w = beta(nb.len());
                        *v * (1.0 - nb.len() as f32 * w) + s * w
                    }
                }
                2 => *v * 0.75 + (p[b[0] as usize] + p[b[1] as usize]) * 0.125,
                // a corner where boundaries meet (or a non-manifold vertex) stays put
                _ => *v,
            });
        }
        // odd vertices, one per edge (in a fixed order: the result does not depend on hashing)
        let mut keys: Vec<(u32, u32)> = t.edges.keys().copied().collect();
        keys.sort_unstable();
        let mut edge_vertex: HashMap<(u32, u32), u32> = HashMap::with_capacity(keys.len());
        for k in keys {
            let (a, b) = (p[k.0 as usize], p[k.1 as usize]);
            let opp = &t.edges[&k];
            let v = if opp.len() == 2 {
                (a + b) * 0.375 + (p[opp[0] as usize] + p[opp[1] as usize]) * 0.125
            } else {
                (a + b) * 0.5
            };
            edge_vertex.insert(k, next.len() as u32);
            next.push(v);
        }
        let e = |a: u32, b: u32| edge_vertex[&(a.min(b), a.max(b))];
        let mut nf = Vec::with_capacity(f.len() * 4);
        for &[a, b, c] in &f {
            let (ab, bc, ca) = (e(a, b), e(b, c), e(c, a));
            nf.push([a, ab, ca]);
            nf.push([b, bc, ab]);
            nf.push([c, ca, bc]);
            nf.push([ab, bc, ca]);
        }
        p = next;
        f = nf;
    }
    // the limit surface
    let t = topology(p.len(), &f);
    let limit: Vec<Vec3> = (0..p.len())
        .map(|i| {
            let b = &t.boundary[i];
            match b.len() {
                0 => {
                    let nb = &t.neighbours[i];
                    if nb.is_empty() {
                        return p[i];
                    }
                    let n = nb.len() as f32;
                    let chi = 1.0 / (n + 3.0 / (8.0 * beta(nb.len())));
                    let s: Vec3 = nb.iter().map(|&j| p[j as usize]).sum();
                    p[i] * (1.0 - n * chi) + s * chi
                }
                2 => p[i] * 0.6 + (p[b[0] as usize] + p[b[1] as usize]) * 0.2,
                _ => p[i],
            }
        })
        .collect();
    let mut normals = vec![Vec3::ZERO; limit.len()];
    for &[a, b, c] in &f {
        let (pa, pb, pc) = (limit[a as usize], limit[b as usize], limit[c as usize]);
        let n = (pb - pa).cross(pc - pa); // twice the area, along the normal
        for i in [a, b, c] {
            normals[i as usize] += n;
        }
    }
    MeshData {
        positions: limit.iter().map(|v| v.to_array()).collect(),
        indices: f,
        normals: normals
            .iter()
            .map(|n| n.normalize_or(Vec3::Z).to_array())
            .collect(),
        ..MeshData::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A regular octahedron: every vertex of valence 4.
    fn octahedron() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
        let p = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let f = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        (p, f)
    }

    #[test]
    fn each_level_splits_every_face_in_four_and_the_surface_shrinks_toward_a_sphere() {
        let (p, f) = octahedron();
        for levels in 0..4 {
            let m = loop_subdivide(&p, &f, levels);
            assert_eq!(m.indices.len(), 8 * 4usize.pow(levels));
            // a closed mesh: V - E + F = 2
            let e = m.indices.len() * 3 / 2;
            assert_eq!(m.positions.len() + m.indices.len() - e, 2);
            // the limit surface does not depend on the level it is reached from: the control
            // vertex (1, 0, 0) keeps its index, and its limit point is the same at every level
            // (valence 4: beta = 3/32, chi = 1/8, so 1/2 v + 1/8 of its four neighbours, which
            // sum to zero: (0.5, 0, 0))
            assert!(
                (Vec3::from(m.positions[0]) - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-5,
                "level {levels}: {:?}",
                m.positions[0]
            );
            // and it lies inside the control mesh's hull, nearer the centre than its corners
            for v in &m.positions {
                let r = Vec3::from(*v).length();
                assert!(
                    (0.4..=0.5 + 1e-5).contains(&r),
                    "level {levels}: radius {r}"
                );
            }
            // normals point away from the centre
            for (v, n) in m.positions.iter().zip(&m.normals) {
                assert!(Vec3::from(*v).dot(Vec3::from(*n)) > 0.0);
            }
        }
    }

    #[test]
    fn the_same_mesh_subdivides_to_the_same_bits() {
        // (each hash map has its own random order: the result must not follow it)
        let (p, f) = octahedron();
        let a = loop_subdivide(&p, &f, 3);
        for _ in 0..4 {
            let b = loop_subdivide(&p, &f, 3);
            assert_eq!(a.positions, b.positions);
            assert_eq!(a.normals, b.normals);
        }
    }

    #[test]
    fn a_flat_patch_stays_flat_and_keeps_its_straight_boundary() {
        // two triangles of the unit square: the boundary is a B-spline of the edges
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let f = vec![[0, 1, 2], [0, 2, 3]];
        let m = loop_subdivide(&p, &f, 3);
        assert_eq!(m.indices.len(), 2 * 64);
        for v in &m.positions {
            assert!(v[2].abs() < 1e-6, "flat");
            assert!((0.0..=1.0).contains(&v[0]) && (0.0..=1.0).contains(&v[1]));
        }
        for n in &m.normals {
            assert!((Vec3::from(*n) - Vec3::Z).length() < 1e-5);
        }
    }
}
