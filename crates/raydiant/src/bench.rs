//! Ray-throughput measurements on a single mesh, for `raydiant bench mesh`: the BVH build time,
//! its memory, and closest-hit rays per second for coherent (camera) and incoherent rays, the same
//! experiment as `../shared/bench/embree_rays.py`, and agreement with Embree's hits on its rays.

use crate::error::Error;
use crate::math::{Aabb, Ray, Vec3};
use crate::sampler::uniform;
use crate::shape::{Mesh, MeshData};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// A set of rays as flat arrays (float32 xyz per ray).
#[derive(Clone, Debug, Default)]
pub struct RaySet {
    pub origins: Vec<[f32; 3]>,
    pub dirs: Vec<[f32; 3]>,
}

/// Closest hits: triangle (the file's numbering) and `t`, or `None`.
pub type Hits = Vec<Option<(u32, f32)>>;

/// The pinhole camera of `embree_rays.py`: `side x side` pixel-centre rays, 40 degree fov, from the
/// +z side looking at the centre of the box, far enough that the box's larger x/y half-extent at
/// its near face fills the view.
pub fn camera_rays(bounds: &Aabb, side: usize) -> RaySet {
    let fov = 40f64.to_radians();
    let lo = bounds.min.as_dvec3();
    let hi = bounds.max.as_dvec3();
    let c = (lo + hi) * 0.5;
    let half = (hi - lo) * 0.5;
    let dist = half.z + half.x.max(half.y) / (fov / 2.0).tan() * 1.02;
    let eye = c + glam::DVec3::Z * dist;
    let fwd = (c - eye).normalize();
    let right = fwd.cross(glam::DVec3::Y).normalize();
    let up = right.cross(fwd);
    let h = (fov / 2.0).tan();
    let mut set = RaySet::default();
    for j in 0..side {
        for i in 0..side {
            let sx = ((i as f64 + 0.5) / side as f64 * 2.0 - 1.0) * h;
            let sy = -((j as f64 + 0.5) / side as f64 * 2.0 - 1.0) * h;
            let d = (fwd + right * sx + up * sy).normalize();
            set.origins.push(eye.as_vec3().to_array());
            set.dirs.push(d.as_vec3().to_array());
        }
    }
    set
}

/// `n` rays with origins uniform on the bounding sphere, aimed at uniform points in the box.
pub fn incoherent_rays(bounds: &Aabb, n: usize, seed: u64) -> RaySet {
    let c = (bounds.min + bounds.max) * 0.5;
    let r = (bounds.max - bounds.min).length() * 0.5;
    let mut set = RaySet::default();
    for i in 0..n as u32 {
        let u = |k| uniform(seed, i, 0, 0, k);
        // uniform direction: z uniform in [-1, 1], angle uniform
        let z = 1.0 - 2.0 * u(0);
        let phi = 2.0 * std::f32::consts::PI * u(1);
        let s = (1.0 - z * z).max(0.0).sqrt();
        let o = c + Vec3::new(s * phi.cos(), s * phi.sin(), z) * r;
        let target = bounds.min + (bounds.max - bounds.min) * Vec3::new(u(2), u(3), u(4));
        set.origins.push(o.to_array());
        set.dirs.push((target - o).normalize().to_array());
    }
    set
}

/// Traces every ray (closest hit, `t` in `(0, inf)`) on the current rayon pool; returns the hits
/// and the seconds taken.
pub fn trace(mesh: &Mesh, rays: &RaySet) -> (Hits, f64) {
    let start = Instant::now();
    let hits: Hits = rays
        .origins
        .par_iter()
        .zip(rays.dirs.par_iter())
        .with_min_len(4096)
        .map(|(o, d)| {
            let ray = Ray::new(Vec3::from(*o), Vec3::from(*d));
            mesh.hit(&ray, f32::INFINITY)
                .map(|c| (mesh.original_index(c.part), c.t))
        })
        .collect();
    (hits, start.elapsed().as_secs_f64())
}

/// Share of rays on which two tracers agree: both miss, or both hit the same triangle, or both
/// hit with `t` within `1e-4` relative.
pub fn agreement(ours: &Hits, theirs: &Hits) -> f64 {
    let same = ours
        .iter()
        .zip(theirs)
        .filter(|(a, b)| match (a, b) {
            (None, None) => true,
            (Some((pa, ta)), Some((pb, tb))) => pa == pb || (ta - tb).abs() <= 1e-4 * tb.abs(),
            _ => false,
        })
        .count();
    same as f64 / ours.len().max(1) as f64
}

/// The first `n` triangles of a mesh (all when `n` is `None`).
pub fn truncate(mut data: MeshData, n: Option<usize>) -> MeshData {
    if let Some(n) = n {
        data.indices.truncate(n);
        data.materials.truncate(n);
    }
    data
}

fn read_words(path: &Path) -> Result<Vec<[u8; 4]>, Error> {
    let b = std::fs::read(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    if b.len() % 4 != 0 {
        return Err(Error::Mesh {
            path: path.to_path_buf(),
            message: format!("{} bytes is not a whole number of 4-byte values", b.len()),
        });
    }
    Ok(b.chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect())
}

fn read_f32s(path: &Path) -> Result<Vec<f32>, Error> {
    Ok(read_words(path)?
        .into_iter()
        .map(f32::from_le_bytes)
        .collect())
}

/// Reads one ray set written by `embree_rays.py --dump DIR`: `DIR/{mesh}_{set}_org.f32`,
/// `_dir.f32` (n x 3 float32), `_primid.i32` (-1 for a miss) and `_t.f32`.
pub fn read_embree_dump(dir: &Path, mesh: &str, set: &str) -> Result<(RaySet, Hits), Error> {
    let base = |s: &str| dir.join(format!("{mesh}_{set}_{s}"));
    let org = read_f32s(&base("org.f32"))?;
    let dirs = read_f32s(&base("dir.f32"))?;
    let prim: Vec<i32> = read_words(&base("primid.i32"))?
        .into_iter()
        .map(i32::from_le_bytes)
        .collect();
    let t = read_f32s(&base("t.f32"))?;
    let n = prim.len();
    if org.len() != 3 * n || dirs.len() != 3 * n || t.len() != n {
        return Err(Error::Mesh {
            path: base("org.f32"),
            message: format!("ray dump files disagree on the number of rays ({n} hits)"),
        });
    }
    let v3 = |v: &[f32]| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let rays = RaySet {
        origins: v3(&org),
        dirs: v3(&dirs),
    };
    let hits = prim
        .iter()
        .zip(&t)
        .map(|(&p, &t)| (p >= 0).then_some((p as u32, t)))
        .collect();
    Ok((rays, hits))
}
