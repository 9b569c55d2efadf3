//! Photon mapping as Jensen describes it ("Global illumination using photon maps", 1996;
//! "Realistic Image Synthesis Using Photon Mapping", 2001): a pass before the image traces
//! photons from the lights and keeps where they land in two maps, and the image is then
//! rendered by camera paths that read them.
//!
//! - The **caustic map** holds the photons that reached a diffuse or glossy surface by way of
//!   mirrors and glass only (light paths `L S+ D`): the light a camera path cannot find.
//! - The **global map** holds every photon landing on a diffuse or glossy surface (`L (S|D)* D`),
//!   for the light that reaches a surface from other surfaces.
//!
//! A camera path goes through mirrors and glass to the first surface `x` with a part that is not
//! a delta, and there adds: its emission; the direct light, by light sampling; the caustics, by a
//! density estimate from the caustic map at `x`; and the rest of the indirect light by **final
//! gathering**: a ray drawn from the BSDF at `x` (one a camera sample) to the surface `y` it meets
//! (through mirrors and glass), whose light toward `x` is the global map's density estimate at
//! `y`. (Light that the gather ray would find at a light, or through mirrors from a light, is
//! the direct light and the caustics, already counted: it is left out.)
//!
//! The density estimate. Photon `p` carries the power `Phi_p` (the lights' power over the photons
//! emitted for its map). The radiance leaving `x` toward `wo` is the flux arriving per unit area
//! through the BSDF, `L(x, wo) = integral f(x, wo, wi) d^2 Phi / (dA dwi)`; the `k` photons
//! nearest to `x`, within the distance `r` of the `k`-th (or the largest radius, if fewer are
//! that near), arrive on the disk of area `pi r^2`, so `L(x, wo) ~ sum_p f(x, wo, wi_p) Phi_p /
//! (pi r^2)`. It is biased (the light is blurred over the disk, and a disk that crosses a corner
//! counts area no photon can reach), and consistent as the photons grow in number and `r`
//! shrinks; the bias is where the light changes within `r`: caustic edges, corners.
//!
//! The maps are balanced kd-trees, each built (in parallel, its halves apart) from the photons in
//! the order they were emitted (traced in parallel, collected in order), so the maps and the
//! image are the same bytes on any number of threads.

use super::light::{trace_photon, Landing, Setup};
use super::{Integrator, Stats, Vertex};
use crate::material::Bsdf;
use crate::math::{offset_ray_origin, Color, Ray, Vec3};
use crate::sampler::{dims, SampleRef};
use crate::scene::Scene;
use rayon::prelude::*;

/// Most photons emitted for one map (2^24).
pub const MAX_EMITTED: u32 = 1 << 24;
/// Most photons a density estimate takes.
pub const MAX_K: u32 = 4096;
/// Photons a map holds at most (each about 36 bytes: 2^27 is 4.5 GiB).
pub const MAX_STORED: usize = 1 << 27;

/// Photons emitted for the global map where the scene does not say.
pub const DEFAULT_PHOTONS: u32 = 250_000;
/// Nearest photons a density estimate takes where the scene does not say.
pub const DEFAULT_K: u32 = 64;

/// Seeds of the two maps' photons, apart from each other and from the camera samples'.
const GLOBAL_STREAM: u64 = 0x474c_4f42_414c_5048;
const CAUSTIC_STREAM: u64 = 0x4341_5553_5449_4350;

/// A photon where it landed: the point, the direction back toward where it came from, its power.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Photon {
    p: [f32; 3],
    wi: [f32; 3],
    power: [f32; 3],
}

/// Whether a kd-tree range of `n` photons is worth handing to another thread.
fn ph_len_worth_splitting(n: usize) -> bool {
    n >= 1 << 14
}

/// A balanced kd-tree of photons in one array: the median of each range is its node, split on
/// the axis of the range's widest extent; the ranges before and after it its subtrees.
#[derive(Debug, Default)]
struct KdTree {
    photons: Vec<Photon>,
    axis: Vec<u8>,
}

impl KdTree {
    fn new(mut photons: Vec<Photon>) -> KdTree {
        let mut axis = vec![0u8; photons.len()];
        fn build(ph: &mut [Photon], axis: &mut [u8]) {
            if ph.len() <= 1 {
                return;
            }
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for p in ph.iter() {
                for k in 0..3 {
                    lo[k] = lo[k].min(p.p[k]);
                    hi[k] = hi[k].max(p.p[k]);
                }
            }
            let a = (0..3)
                .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
                .unwrap_or(0);
            let mid = ph.len() / 2;
            ph.select_nth_unstable_by(mid, |x, y| x.p[a].total_cmp(&y.p[a]));
            axis[mid] = a as u8;
            let (l, r) = ph.split_at_mut(mid);
            let (al, ar) = axis.split_at_mut(mid);
            // the two halves are apart: built in parallel where they are big enough to pay for
            // it (each the same whichever thread builds it)
            if ph_len_worth_splitting(l.len()) {
                rayon::join(|| build(l, al), || build(&mut r[1..], &mut ar[1..]));
            } else {
                build(l, al);
                build(&mut r[1..], &mut ar[1..]);
            }
        }
        build(&mut photons, &mut axis);
        KdTree { photons, axis }
    }

    /// The `k` photons nearest to `x` within `sqrt(r2)`, into `out` as (squared distance,
    /// index), farthest first once full; returns the squared radius searched at the end.
    fn nearest(&self, x: Vec3, k: usize, r2: f32, out: &mut Vec<(f32, u32)>) -> f32 {
        out.clear();
        let x = x.to_array();
        let mut r2 = r2;
        self.search(0, self.photons.len(), x, k, &mut r2, out);
        r2
    }

    fn search(
        &self,
        lo: usize,
        hi: usize,
        x: [f32; 3],
        k: usize,
        r2: &mut f32,
        heap: &mut Vec<(f32, u32)>,
    ) {
        if lo >= hi {
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let p = &self.photons[mid];
        let a = self.axis[mid] as usize;
        let d = x[a] - p.p[a];
        let (near, far) = if d < 0.0 {
            ((lo, mid), (mid + 1, hi))
        } else {
            ((mid + 1, hi), (lo, mid))
        };
        self.search(near.0, near.1, x, k, r2, heap);
        let d2 = (0..3)
            .map(|j| (x[j] - p.p[j]) * (x[j] - p.p[j]))
            .sum::<f32>();
        if d2 < *r2 {
            push_bounded(heap, (d2, mid as u32), k);
            if heap.len() == k {
                *r2 = heap[0].0;
            }
        }
        if d * d < *r2 {
            self.search(far.0, far.1, x, k, r2, heap);
        }
    }

    /// The radiance toward `wo` at `x` on a surface of BSDF `bsdf`, from the `k` nearest
    /// photons within `sqrt(r2_max)`: `sum f Phi / (pi r^2)`.
    fn radiance(
        &self,
        x: Vec3,
        wo: Vec3,
        bsdf: &Bsdf,
        k: usize,
        r2_max: f32,
        scratch: &mut Vec<(f32, u32)>,
    ) -> Color {
        if self.photons.is_empty() {
            return Color::ZERO;
        }
        let r2 = self.nearest(x, k, r2_max, scratch);
        let mut sum = Color::ZERO;
        for &(_, i) in scratch.iter() {
            let p = &self.photons[i as usize];
            sum += bsdf.eval(wo, Vec3::from(p.wi)) * Color::from(p.power);
        }
        if !(r2 > 0.0) {
            return Color::ZERO;
        }
        sum / (std::f32::consts::PI * r2)
    }
}

/// Adds `e` to the max-heap `heap` (by squared distance, then index: a total order, so the same
/// photons are kept whatever the order they are met in) of at most `k` entries.
fn push_bounded(heap: &mut Vec<(f32, u32)>, e: (f32, u32), k: usize) {
    let key = |e: &(f32, u32)| (e.0.to_bits(), e.1);
    if heap.len() == k {
        if key(&e) >= key(&heap[0]) {
            return;
        }
        // replace the root and sift down
        heap[0] = e;
        let mut i = 0;
        loop {
            let (l, r) = (2 * i + 1, 2 * i + 2);
            let mut m = i;
            if l < heap.len() && key(&heap[l]) > key(&heap[m]) {
                m = l;
            }
            if r < heap.len() && key(&heap[r]) > key(&heap[m]) {
                m = r;
            }
            if m == i {
                break;
            }
            heap.swap(i, m);
            i = m;
        }
    } else {
        heap.push(e);
        let mut i = heap.len() - 1;
        while i > 0 {
            let parent = (i - 1) / 2;
            if key(&heap[i]) <= key(&heap[parent]) {
                break;
            }
            heap.swap(i, parent);
            i = parent;
        }
    }
}

/// The two photon maps, and what the camera paths need to read them: the integrator of
/// `integrator = "photon"`.
pub struct PhotonMaps {
    global: KdTree,
    caustic: KdTree,
    k: usize,
    r2_max: f32,
    max_depth: u32,
    /// Photons emitted for each map, and stored in each (for the bench and the stats).
    pub counts: PhotonCounts,
}

/// How many photons each map was made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PhotonCounts {
    /// Photons emitted for the global map.
    pub global_emitted: u32,
    /// Photons the global map holds.
    pub global_stored: usize,
    /// Photons emitted for the caustic map.
    pub caustic_emitted: u32,
    /// Photons the caustic map holds.
    pub caustic_stored: usize,
}

impl PhotonMaps {
    /// Traces the photons of both maps and builds them, on `threads` threads; `bound` is the
    /// radius of the scene's bounding sphere (for the default largest radius).
    pub fn build(
        scene: &Scene,
        threads: Option<usize>,
        bound: f32,
    ) -> Result<PhotonMaps, crate::Error> {
        let s = scene.settings();
        // (the camera's side is the shared tile loop, which takes any camera)
        super::light::check_emitters(scene, "photon mapping")?;
        let global_n = if s.photons > 0 {
            s.photons
        } else {
            DEFAULT_PHOTONS
        };
        let caustic_n = if s.caustic_photons > 0 {
            s.caustic_photons
        } else {
            global_n
        };
        for (n, what) in [(global_n, "photons"), (caustic_n, "caustic_photons")] {
            if n > MAX_EMITTED {
                return Err(crate::Error::Options(format!(
                    "{what} {n} is out of range: photon mapping emits at most {MAX_EMITTED} for a map"
                )));
            }
        }
        let k = if s.photon_k > 0 {
            s.photon_k
        } else {
            DEFAULT_K
        };
        if k > MAX_K {
            return Err(crate::Error::Options(format!(
                "photon_k {k} is out of range: from 1 to {MAX_K}"
            )));
        }
        // the largest radius: where `k` photons of `N` spread over surfaces of area 16 r^2
        // (a box about the scene's bounding sphere) would lie
        let r_max = if s.photon_radius > 0.0 {
            s.photon_radius
        } else {
            bound * (16.0 * k as f32 / (std::f32::consts::PI * global_n as f32)).sqrt()
        };
        let setup = Setup::new(scene);
        let run = || -> Result<(KdTree, KdTree), crate::Error> {
            let g = trace(scene, &setup, global_n, GLOBAL_STREAM, false)?;
            let c = trace(scene, &setup, caustic_n, CAUSTIC_STREAM, true)?;
            Ok((KdTree::new(g), KdTree::new(c)))
        };
        let (global, caustic) = crate::render::on_threads(threads, run)??;
        let counts = PhotonCounts {
            global_emitted: global_n,
            global_stored: global.photons.len(),
            caustic_emitted: caustic_n,
            caustic_stored: caustic.photons.len(),
        };
        Ok(PhotonMaps {
            global,
            caustic,
            k: k as usize,
            r2_max: r_max * r_max,
            max_depth: s.max_depth,
            counts,
        })
    }
}

impl PhotonMaps {
    /// `n` density estimates (the `k` nearest photons) in the global map at its own photons'
    /// places (every `len / n`-th), in parallel: the photons they found, all told. What
    /// `raydiant bench photons` times.
    pub fn lookups(&self, n: usize) -> usize {
        let len = self.global.photons.len();
        if len == 0 || n == 0 {
            return 0;
        }
        (0..n)
            .into_par_iter()
            .map_init(Vec::new, |out, i| {
                let p = &self.global.photons[(i * len / n).min(len - 1)];
                self.global
                    .nearest(Vec3::from(p.p), self.k, self.r2_max, out);
                out.len()
            })
            .sum()
    }
}

/// `n` photons from the lights, where they land on surfaces that are not pure deltas: every
/// landing (`caustic` false), or only the first landing of photons that came by way of mirrors
/// and glass alone (`caustic` true). Each carries the lights' power over `n`.
fn trace(
    scene: &Scene,
    setup: &Setup,
    n: u32,
    stream: u64,
    caustic: bool,
) -> Result<Vec<Photon>, crate::Error> {
    let s = scene.settings();
    let seed = s.seed ^ stream;
    let max_depth = s.max_depth;
    let chunks: Vec<Vec<Photon>> = (0..n.div_ceil(4096))
        .into_par_iter()
        .map(|c| {
            let mut out = Vec::new();
            for j in c * 4096..((c + 1) * 4096).min(n) {
                // (photon mapping counts the camera's rays only)
                let mut untold = Stats::default();
                let scale = 1.0 / n as f32;
                let visit = |at: &Landing, _: &mut Stats| {
                    if !at.bsdf.has_smooth_part() {
                        return true;
                    }
                    if !caustic || (at.specular_only && at.q > 0) {
                        out.push(Photon {
                            p: at.hit.p.to_array(),
                            wi: at.wi.to_array(),
                            power: at.beta.to_array(),
                        });
                    }
                    // a caustic photon ends at its first surface that is not a mirror
                    !caustic
                };
                trace_photon(
                    scene,
                    setup,
                    (seed, 0, j),
                    max_depth,
                    false,
                    scale,
                    &mut untold,
                    visit,
                );
            }
            out
        })
        .collect();
    let total: usize = chunks.iter().map(Vec::len).sum();
    let mut all = Vec::new();
    if total > MAX_STORED || all.try_reserve_exact(total).is_err() {
        return Err(crate::Error::Options(format!(
            "a photon map of {total} photons does not fit in memory (at most {MAX_STORED}): fewer photons"
        )));
    }
    for c in chunks {
        all.extend(c);
    }
    Ok(all)
}

thread_local! {
    /// Each thread's list of nearest photons, kept between lookups.
    static NEAREST: std::cell::RefCell<Vec<(f32, u32)>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Integrator for PhotonMaps {
    fn li(&self, scene: &Scene, camera_ray: &Ray, sample: &SampleRef, stats: &mut Stats) -> Color {
        stats.camera_rays += 1;
        let lights = scene.light_power();
        let dim = |depth: u32, k: u32| dims::PATH.at(depth, k);
        let mut ray = *camera_ray;
        let mut beta = Color::ONE;
        let mut l = Color::ZERO;
        NEAREST.with(|scratch| {
            let scratch = &mut scratch.borrow_mut();
            for depth in 0..=self.max_depth {
                let Some(hit) = scene.intersect(&ray, ray.t_max) else {
                    l += beta * scene.background().eval(ray.d);
                    break;
                };
                let m = &scene.materials()[hit.material as usize];
                // emission seen directly or through mirrors and glass
                if m.emission != Color::ZERO && lights.emits_toward(hit.object, hit.front_face) {
                    l += beta * m.emitted(&hit.tex());
                }
                if depth == self.max_depth {
                    break;
                }
                let (sp, ng) = super::shading_point(m, &hit, -ray.d);
                let bsdf = Bsdf::new(scene.materials(), hit.material, &sp);
                let wo = -ray.d;
                let u_lobe = sample.get1(dim(depth, 2));
                let next = bsdf.sample(wo, u_lobe, sample.get2(dim(depth, 3)));
                if bsdf.has_smooth_part() {
                    let v = Vertex {
                        p: hit.p,
                        n: sp.n,
                        ng,
                        wo,
                        bsdf: &bsdf,
                        time: ray.time,
                    };
                    // the direct light
                    let drawn = lights.draw(
                        scene,
                        || sample.get1(dim(depth, 0)),
                        sample.get2(dim(depth, 1)),
                    );
                    v.add_direct(scene, drawn, false, beta, &mut l, stats);
                    // the caustics
                    l += beta
                        * self
                            .caustic
                            .radiance(hit.p, wo, &bsdf, self.k, self.r2_max, scratch);
                    // the rest of the indirect light: a final-gather ray to the global map
                    match next {
                        Some(bs) if !bs.delta => {
                            let g = beta * bs.weight;
                            let o = offset_ray_origin(hit.p, ng, bs.wi);
                            l += g * self.gather(
                                scene,
                                Ray::new(o, bs.wi).at_time(ray.time),
                                depth + 1,
                                sample,
                                scratch,
                                stats,
                            );
                            break;
                        }
                        // a delta lobe of this surface (a clear coat): followed as a mirror
                        Some(_) => {}
                        None => break,
                    }
                }
                // a mirror or glass: follow it
                let Some(bs) = next else {
                    break;
                };
                beta *= bs.weight;
                if beta == Color::ZERO || !beta.is_finite() {
                    break;
                }
                stats.secondary_rays += 1;
                ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
            }
        });
        l
    }
}

impl PhotonMaps {
    /// The light a final-gather ray brings back: the global map's estimate at the first
    /// surface it meets that is not a pure delta, through mirrors and glass (emission left out:
    /// it is direct light or a caustic, counted at the gathering point).
    fn gather(
        &self,
        scene: &Scene,
        mut ray: Ray,
        first: u32,
        sample: &SampleRef,
        scratch: &mut Vec<(f32, u32)>,
        stats: &mut Stats,
    ) -> Color {
        let mut beta = Color::ONE;
        for depth in first..self.max_depth.max(first + 1) {
            stats.secondary_rays += 1;
            let Some(hit) = scene.intersect(&ray, ray.t_max) else {
                return Color::ZERO;
            };
            let m = &scene.materials()[hit.material as usize];
            let (sp, ng) = super::shading_point(m, &hit, -ray.d);
            let bsdf = Bsdf::new(scene.materials(), hit.material, &sp);
            let wo = -ray.d;
            if bsdf.has_smooth_part() {
                return beta
                    * self
                        .global
                        .radiance(hit.p, wo, &bsdf, self.k, self.r2_max, scratch);
            }
            let d = dims::PATH.at(depth, 2);
            let Some(bs) = bsdf.sample(wo, sample.get1(d), sample.get2(d + 1)) else {
                return Color::ZERO;
            };
            beta *= bs.weight;
            ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
        }
        Color::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::uniform;

    #[test]
    fn the_kd_tree_finds_the_nearest_photons() {
        // against a brute-force search, for random points and radii, k below and above the count
        let ph: Vec<Photon> = (0..2000)
            .map(|i| Photon {
                p: [
                    uniform(1, i, 0, 0, 0),
                    uniform(1, i, 0, 0, 1),
                    uniform(1, i, 0, 0, 2) * 0.1,
                ],
                wi: [0.0, 0.0, 1.0],
                power: [1.0; 3],
            })
            .collect();
        let tree = KdTree::new(ph.clone());
        let mut out = Vec::new();
        for q in 0..200 {
            let x = Vec3::new(uniform(2, q, 0, 0, 0), uniform(2, q, 0, 0, 1), 0.05);
            for (k, r) in [(1usize, 1.0f32), (16, 0.05), (64, 0.2), (5000, 0.1)] {
                tree.nearest(x, k, r * r, &mut out);
                let mut brute: Vec<(u32, f32)> = ph
                    .iter()
                    .map(|p| (Vec3::from(p.p) - x).length_squared())
                    .enumerate()
                    .filter(|(_, d)| *d < r * r)
                    .map(|(i, d)| (i as u32, d))
                    .collect();
                brute.sort_by(|a, b| a.1.total_cmp(&b.1));
                brute.truncate(k);
                let mut got: Vec<f32> = out.iter().map(|e| e.0).collect();
                got.sort_by(f32::total_cmp);
                let want: Vec<f32> = brute.iter().map(|e| e.1).collect();
                assert_eq!(got, want, "query {q}, k {k}, r {r}");
            }
        }
    }

    #[test]
    fn the_global_map_gives_the_irradiance_under_a_point_light() {
        // a Lambertian plane (albedo 0.5) under a point light of intensity 8 at height 2: the
        // global map's estimate at points of the plane against (rho / pi) I cos / d^2, within
        // what k photons allow (a relative error about 1 / sqrt(k) each)
        let src = r#"
            [camera]
            position = [0, 1, -3]
            look_at = [0, 0, 0]
            fov = 40
            [render]
            photons = 400000
            photon_k = 64
            photon_radius = 0.3
            [material.floor]
            type = "diffuse"
            color = 0.5
            [[plane]]
            point = [0, 0, 0]
            normal = [0, 1, 0]
            material = "floor"
            [[point_light]]
            position = [0, 2, 0]
            intensity = 8
        "#;
        let scene = crate::scene::parse_scene(src, std::path::Path::new("plane.toml")).unwrap();
        let maps = PhotonMaps::build(&scene, Some(2), 10.0).unwrap();
        assert_eq!(maps.counts.caustic_stored, 0);
        let bsdf = Bsdf::Diffuse(crate::material::DiffuseBsdf::new(
            Color::splat(0.5),
            Vec3::Y,
        ));
        let mut scratch = Vec::new();
        let (mut sum, mut sq, mut n) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..15 {
            for j in 0..15 {
                let q = Vec3::new(-0.7 + 0.1 * i as f32, 0.0, -0.7 + 0.1 * j as f32);
                let got =
                    maps.global
                        .radiance(q, Vec3::Y, &bsdf, maps.k, maps.r2_max, &mut scratch);
                let d = (Vec3::new(0.0, 2.0, 0.0) - q).length();
                let want = 0.5 / std::f32::consts::PI * 8.0 * (2.0 / d) / (d * d);
                let r = (got.y / want) as f64;
                sum += r;
                sq += (r - 1.0) * (r - 1.0);
                n += 1.0;
            }
        }
        let (mean, rms) = (sum / n, (sq / n).sqrt());
        assert!((mean - 1.0).abs() < 0.03, "mean ratio {mean}");
        assert!(
            rms < 2.0 / (maps.k as f64).sqrt(),
            "rms relative error {rms}"
        );
    }
}
