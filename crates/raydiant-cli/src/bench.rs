//! Ray-throughput measurements. On a single mesh, for `raydiant bench mesh`: the BVH build time,
//! its memory, and closest-hit rays per second for coherent (camera) and incoherent rays, the same
//! experiment as `../shared/bench/embree_rays.py`, and agreement with Embree's hits on its rays.
//! On a whole scene, for `raydiant bench scene`: the cost of a nearest hit and of a shadow feeler
//! for rays that start inside the scene, as a path tracer's bounces do.

use raydiant::error::Error;
use raydiant::math::{Aabb, Ray, Vec3};
use raydiant::sampler::uniform;
use raydiant::scene::Scene;
use raydiant::shape::{Candidate, Mesh, MeshData};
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

/// `f` of every ray, in order, on the current rayon pool, and the seconds taken.
fn timed_map<T: Send>(rays: &RaySet, f: impl Fn(&Ray) -> T + Sync) -> (Vec<T>, f64) {
    let start = Instant::now();
    let out = rays
        .origins
        .par_iter()
        .zip(rays.dirs.par_iter())
        .with_min_len(4096)
        .map(|(o, d)| f(&Ray::new(Vec3::from(*o), Vec3::from(*d))))
        .collect();
    (out, start.elapsed().as_secs_f64())
}

/// `f` over the rays in chunks of [`CHUNK`], in order, on the current rayon pool (a chunk's
/// results written to its slice of the output), and the seconds taken.
fn timed_chunks<T: Send + Clone + Default>(
    rays: &RaySet,
    f: impl Fn(usize, &[Ray], &mut [T]) + Sync,
) -> (Vec<T>, f64) {
    let start = Instant::now();
    let mut out = vec![T::default(); rays.origins.len()];
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        let at = c * CHUNK;
        let batch: Vec<Ray> = (at..at + out.len())
            .map(|i| Ray::new(Vec3::from(rays.origins[i]), Vec3::from(rays.dirs[i])))
            .collect();
        f(at, &batch, out);
    });
    (out, start.elapsed().as_secs_f64())
}

/// Rays handed to [`Mesh::hit_many`] and [`Mesh::occluded_many`] at once.
pub const CHUNK: usize = 4096;

/// A square image's rays (raster order) reordered as blocks of 4 x 2 pixels, and for each ray
/// of the image its place in the new order. Other sets are left as they are.
fn blocks(rays: &RaySet) -> (RaySet, Vec<usize>) {
    let n = rays.origins.len();
    let side = (n as f64).sqrt().round() as usize;
    if side * side != n || !side.is_multiple_of(4) {
        return (rays.clone(), (0..n).collect());
    }
    let mut order = Vec::with_capacity(n);
    for by in (0..side).step_by(2) {
        for bx in (0..side).step_by(4) {
            for y in by..by + 2 {
                for x in bx..bx + 4 {
                    order.push(y * side + x);
                }
            }
        }
    }
    let mut back = vec![0; n];
    for (k, &i) in order.iter().enumerate() {
        back[i] = k;
    }
    let set = RaySet {
        origins: order.iter().map(|&i| rays.origins[i]).collect(),
        dirs: order.iter().map(|&i| rays.dirs[i]).collect(),
    };
    (set, back)
}

/// How [`trace`] walks the rays through the mesh's BVH.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Walk {
    /// One at a time, children nearest first ([`Mesh::hit`]).
    Single,
    /// As streams ([`Mesh::hit_many`]): the single walk's answers.
    Streams,
    /// One at a time in the packets' order ([`Mesh::hit_in_order`]).
    InOrder,
    /// Eight consecutive rays at a time as packets ([`Mesh::hit_packets`]): the walk in
    /// order's answers.
    Packets,
}

/// Traces every ray (closest hit, `t` in `(0, inf)`) on the current rayon pool by `walk`;
/// returns the hits and the seconds taken.
pub fn trace(mesh: &Mesh, rays: &RaySet, walk: Walk) -> (Hits, f64) {
    let hit = |c: Candidate| (mesh.original_index(c.part), c.t);
    match walk {
        Walk::Single => timed_map(rays, |ray| mesh.hit(ray, f32::INFINITY).map(hit)),
        Walk::InOrder => timed_map(rays, |ray| mesh.hit_in_order(ray, f32::INFINITY).map(hit)),
        Walk::Packets => {
            // (camera rays in raster order go as blocks of 4 x 2 pixels, which lie closer
            // together than rows of 8; put back in raster order outside the timing)
            let (set, back) = blocks(rays);
            let (h, s) = timed_chunks(&set, |_, batch, out| {
                let mut found = vec![None; batch.len()];
                mesh.hit_packets(batch, &vec![f32::INFINITY; batch.len()], &mut found);
                for (o, c) in out.iter_mut().zip(found) {
                    *o = c.map(hit);
                }
            });
            (back.iter().map(|&i| h[i]).collect(), s)
        }
        Walk::Streams => timed_chunks(rays, |_, batch, out| {
            let mut found = vec![None; batch.len()];
            let t_max = vec![f32::INFINITY; batch.len()];
            mesh.hit_many(batch, &t_max, &mut found);
            for (o, c) in out.iter_mut().zip(found) {
                *o = c.map(hit);
            }
        }),
    }
}

/// Whether each ray is blocked before its length (any hit in `(0, len)`), on the current rayon
/// pool, one at a time ([`Mesh::occluded`]) or as streams ([`Mesh::occluded_many`]); and the
/// seconds taken.
pub fn occluded(mesh: &Mesh, rays: &RaySet, lengths: &[f32], stream: bool) -> (Vec<bool>, f64) {
    if stream {
        return timed_chunks(rays, |at, batch, out| {
            mesh.occluded_many(batch, &lengths[at..at + batch.len()], out)
        });
    }
    let start = Instant::now();
    let out = rays
        .origins
        .par_iter()
        .zip(rays.dirs.par_iter())
        .zip(lengths.par_iter())
        .with_min_len(4096)
        .map(|((o, d), &len)| mesh.occluded(&Ray::new(Vec3::from(*o), Vec3::from(*d)), len))
        .collect();
    (out, start.elapsed().as_secs_f64())
}

/// Feelers along a ray set: each ray's length, and whether Embree found it blocked.
pub struct Feelers {
    /// How far each ray reaches.
    pub lengths: Vec<f32>,
    /// Embree's answer for each: blocked before its length.
    pub blocked: Vec<bool>,
}

/// The feelers' lengths and Embree's answers that `bench/embree_occluded.py` wrote beside a ray
/// dump (`DIR/{mesh}_incoherent_dist.f32`, `_occluded.u8`), if it did, for `n` rays.
pub fn read_feelers(dir: &Path, mesh: &str, n: usize) -> Result<Option<Feelers>, Error> {
    let base = |s: &str| dir.join(format!("{mesh}_incoherent_{s}"));
    if !base("dist.f32").exists() {
        return Ok(None);
    }
    let lengths = read_f32s(&base("dist.f32"))?;
    let path = base("occluded.u8");
    let blocked: Vec<bool> = std::fs::read(&path)
        .map_err(|e| Error::Mesh {
            path: path.clone(),
            message: e.to_string(),
        })?
        .into_iter()
        .map(|b| b != 0)
        .collect();
    if lengths.len() != n || blocked.len() != n {
        return Err(Error::Mesh {
            path,
            message: format!(
                "{} lengths and {} answers for {n} rays",
                lengths.len(),
                blocked.len()
            ),
        });
    }
    if let Some((k, v)) = lengths
        .iter()
        .enumerate()
        .find(|(_, v)| !(**v > 0.0 && v.is_finite()))
    {
        return Err(Error::Mesh {
            path: base("dist.f32"),
            message: format!("ray {k}: length {v} is not a positive number"),
        });
    }
    Ok(Some(Feelers { lengths, blocked }))
}

/// The finite bounds of a scene's objects (infinite planes left out); `None` when there are none.
pub fn scene_bounds(scene: &Scene) -> Option<Aabb> {
    let b = scene
        .objects()
        .iter()
        .map(|o| o.bounds())
        .filter(Aabb::is_finite)
        .fold(Aabb::EMPTY, Aabb::union);
    b.is_finite().then_some(b)
}

/// `n` rays from inside a scene, as a path's bounces start: origins uniform in the middle half of
/// `bounds` (the box shrunk to half its size about its centre), directions uniform on the sphere.
pub fn interior_rays(bounds: &Aabb, n: usize, seed: u64) -> RaySet {
    let c = (bounds.min + bounds.max) * 0.5;
    let half = (bounds.max - bounds.min) * 0.25;
    let mut set = RaySet::default();
    for i in 0..n as u32 {
        let u = |k| uniform(seed, i, 1, 0, k);
        let o = c + half * Vec3::new(2.0 * u(0) - 1.0, 2.0 * u(1) - 1.0, 2.0 * u(2) - 1.0);
        let z = 1.0 - 2.0 * u(3);
        let phi = 2.0 * std::f32::consts::PI * u(4);
        let s = (1.0 - z * z).max(0.0).sqrt();
        set.origins.push(o.to_array());
        set.dirs.push([s * phi.cos(), s * phi.sin(), z]);
    }
    set
}

/// Nearest hits of every ray through the scene ([`Scene::intersect`], `t` in `(0, inf)`) on the
/// current rayon pool: each hit's `t`, and the seconds taken.
pub fn trace_scene(scene: &Scene, rays: &RaySet) -> (Vec<Option<f32>>, f64) {
    timed_map(rays, |ray| scene.intersect(ray, f32::INFINITY).map(|h| h.t))
}

/// Shadow feelers ([`Scene::occluded`]) along the rays that hit something, each stopping just
/// short of its ray's nearest hit (`0.999 t`), so that nothing should block it: the number
/// blocked, the number traced, and the seconds taken. (A feeler from a path vertex to a light
/// that nothing hides costs the same: it must look at everything on the way.)
pub fn feelers(scene: &Scene, rays: &RaySet, ts: &[Option<f32>]) -> (usize, usize, f64) {
    let start = Instant::now();
    let (blocked, traced) = rays
        .origins
        .par_iter()
        .zip(rays.dirs.par_iter())
        .zip(ts.par_iter())
        .with_min_len(4096)
        .filter_map(|((o, d), t)| {
            let ray = Ray::new(Vec3::from(*o), Vec3::from(*d));
            t.map(|t| (scene.occluded(&ray, 0.999 * t, None) as usize, 1))
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    (blocked, traced, start.elapsed().as_secs_f64())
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
    if n == 0 {
        return Err(Error::Mesh {
            path: base("primid.i32"),
            message: "the ray dump holds no rays".into(),
        });
    }
    let bad = |what: &str, k: usize, v: &[f32]| Error::Mesh {
        path: base(what),
        message: format!("ray {k}: {v:?} is not finite"),
    };
    for (k, (o, d)) in org.chunks_exact(3).zip(dirs.chunks_exact(3)).enumerate() {
        if !o.iter().all(|x| x.is_finite()) {
            return Err(bad("org.f32", k, o));
        }
        let len2: f32 = d.iter().map(|x| x * x).sum();
        if !(len2 > 0.0 && len2.is_finite()) {
            return Err(Error::Mesh {
                path: base("dir.f32"),
                message: format!("ray {k}: direction {d:?} is zero or not finite"),
            });
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use raydiant::scene::{Location, ObjectSpec, SceneBuilder};
    use raydiant::shape::{Shape, Sphere};

    #[test]
    fn interior_rays_inside_a_sphere_all_hit_it_where_the_formula_says() {
        // every origin lies within the middle half of the sphere's box, so inside the sphere:
        // each ray leaves it at t = -o.d + sqrt((o.d)^2 - |o|^2 + r^2), and no feeler short of
        // that is blocked
        let cam = || raydiant::Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap();
        let builder = || {
            let mut b = SceneBuilder::new(Location::in_code());
            b.camera = Some(cam());
            b
        };
        let mut b = builder();
        let sphere = Shape::Sphere(Sphere::new(Vec3::ZERO, 2.0));
        b.object(ObjectSpec::new(sphere), &Location::in_code())
            .unwrap();
        let scene = b.build().unwrap();
        let b = scene_bounds(&scene).unwrap();
        let rays = interior_rays(&b, 2000, 7);
        let (ts, _) = trace_scene(&scene, &rays);
        for ((o, d), t) in rays.origins.iter().zip(&rays.dirs).zip(&ts) {
            let (o, d) = (Vec3::from(*o), Vec3::from(*d));
            assert!(o.length() < 2.0 && (d.length() - 1.0).abs() < 1e-5);
            let od = o.dot(d);
            let want = -od + (od * od - o.length_squared() + 4.0).sqrt();
            let t = t.expect("a ray from inside a sphere hits it");
            assert!((t - want).abs() < 1e-4 * want, "{t} vs {want}");
        }
        assert_eq!(feelers(&scene, &rays, &ts).0, 0);
        assert_eq!(feelers(&scene, &rays, &ts).1, 2000);
        assert!(scene_bounds(&builder().build().unwrap()).is_none());
    }
}
