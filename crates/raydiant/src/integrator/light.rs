//! The light tracer (Mitsuba's `ptracer`, pbrt-v4's `lighttracer`): paths start at the lights
//! and every vertex is joined to the camera, its light splatted onto the pixel it reaches. It
//! finds what a camera path finds only by luck: a caustic seen on a diffuse surface (light
//! focused by glass onto a floor is one connection from the floor to the camera).
//!
//! A light path starts with a light chosen in proportion to its power, `p_light`, and a ray
//! from it ([`Light::sample_le`]): its throughput is `beta = L_e |cos| / (p_light pdf_pos
//! pdf_dir)`, the power it stands for. At a vertex `x` with the BSDF `f`, the camera seen from
//! `x` ([`Camera::sample_importance`]) adds `beta f(x -> camera) |cos| W_e / pdf` to its pixel,
//! when nothing is in between; then the path goes on in a direction drawn from the BSDF,
//! `beta *= f |cos| / pdf`. Light paths carry importance, so the BSDF is evaluated and sampled
//! in [`TransportMode::Importance`]: a refraction does not compress them by `1 / eta^2`
//! (radiance's solid-angle compression), and a shading normal that differs from the surface's
//! scales each step by Veach's correction `|wo.n_s| |wi.n_g| / (|wo.n_g| |wi.n_s|)`.
//!
//! The film contract (see `docs/architecture.md`): light path `k` is sample `k mod spp` of the
//! pixel `k div spp` (its numbers come from that pixel's sample pattern); paths are traced in
//! batches of whole image rows, and their splats summed on a [`SplatFilm`] in fixed point, so
//! that neither the threads nor the batches nor a split of the rows and samples into parts
//! ([`LightTracer::render_part`]) changes a bit. A pixel is its splats' filter-weighted sum over `spp` (the filter normalised to
//! integrate to one): each of the `w h spp` paths estimates the light over the whole image, so
//! a pixel gathers `spp` paths' worth.

use super::Stats;
use crate::camera::Camera;
use crate::film::{Film, Part, SplatFilm};
use crate::light::{EmissionSample, Light};
use crate::material::{Bsdf, TransportMode};
use crate::math::{offset_ray_origin, Color, Ray, Vec3};
use crate::sampler::{dims, Cdf, SampleRef};
use crate::scene::{Background, Scene};
use rayon::prelude::*;

/// One splat: a pixel's index in the image and the filter-weighted light it receives.
pub(crate) type Splat = (u32, [f32; 3]);

/// Rows traced between two applications of their splats to the image (bounds the memory
/// the splat lists take).
const ROWS_PER_ROUND: u32 = 16;

/// The light tracer: paths of at most `max_depth` bounces, as the path tracer counts them (1:
/// direct lighting; the lights seen directly always).
pub struct LightTracer {
    /// Longest path, in segments.
    pub max_depth: u32,
}

/// What every light path of one render shares: which light to start from and the scene's
/// bounds (the light tracer's and the photon tracers').
pub(crate) struct Setup {
    /// The lights that emit (point and spot lights that do not dim with distance do not), the
    /// environment last, by power.
    pub(crate) choice: Option<Cdf>,
    /// Index into the scene's lights of each entry of `choice` (`None`: the environment).
    pub(crate) emitters: Vec<Option<usize>>,
    /// Each entry's probability.
    pub(crate) prob: Vec<f32>,
    /// The scene's bounding sphere (centre, radius), which light from afar enters through.
    pub(crate) bounds: (Vec3, f32),
    /// `1 / (int f)^2`: the pixel filter normalised over the plane.
    filter_norm: f32,
    /// The summed power of the lights (luminance), what the choice is in proportion to.
    pub(crate) total_power: f32,
}

/// What integrators that trace paths from the lights (`what` names one) cannot render yet is
/// an error, not a picture missing it: a point or spot light that does not dim with distance
/// (no physical emission to start from), a moving camera, and where `to_camera` (light paths
/// joined to the camera) an orthographic one.
pub(crate) fn check_light_paths(
    scene: &Scene,
    what: &str,
    to_camera: bool,
) -> Result<(), crate::Error> {
    let cam = scene.camera();
    if cam.motion_end.is_some() && cam.shutter[1] > cam.shutter[0] {
        return Err(crate::Error::Options(format!(
            "{what} does not take a moving camera yet"
        )));
    }
    if to_camera && cam.projection != crate::camera::Projection::Perspective {
        return Err(crate::Error::Options(format!(
            "{what} needs a perspective camera (no light path can reach an orthographic one)"
        )));
    }
    check_emitters(scene, what)
}

/// An error where a light emits no physical light (a point or spot light that does not dim with
/// distance): no light path can start from it. `what` names the integrator.
pub(crate) fn check_emitters(scene: &Scene, what: &str) -> Result<(), crate::Error> {
    if let Some(k) = scene.lights().iter().position(|l| {
        matches!(
            l,
            Light::Point {
                falloff: crate::light::Falloff::None,
                ..
            } | Light::Spot {
                falloff: crate::light::Falloff::None,
                ..
            }
        )
    }) {
        return Err(crate::Error::Options(format!(
            "{what} needs lights that dim with distance: light {k} has falloff = \"none\", which emits no physical light"
        )));
    }
    Ok(())
}

/// Where a photon landed, as [`trace_photon`] shows it: on its `q`-th surface (0 the first),
/// the hit and the BSDF there, the direction back toward where it came from, the power it
/// carries, and whether every bounce before was off a delta lobe (a mirror, glass).
pub(crate) struct Landing<'a> {
    pub(crate) q: u32,
    pub(crate) hit: &'a crate::scene::Hit,
    pub(crate) bsdf: &'a Bsdf,
    pub(crate) wi: Vec3,
    pub(crate) beta: Color,
    pub(crate) specular_only: bool,
}

/// Photon `j` of stream `(seed, y)` from the lights (chosen by power, its power scaled by
/// `scale`): each surface it meets, up to `max_depth`, shown to `visit`, which says whether it
/// goes on; it scatters as importance does (no `1 / eta^2` through glass), with Russian
/// roulette on the throughput's change (pbrt's rule: the photons keep about equal powers). Its
/// moment is drawn in the shutter where `moving`. The photon tracers' one walk (SPPM's, photon
/// mapping's).
#[allow(clippy::too_many_arguments)]
pub(crate) fn trace_photon(
    scene: &Scene,
    setup: &Setup,
    (seed, y, j): (u64, u32, u32),
    max_depth: u32,
    moving: bool,
    scale: f32,
    st: &mut Stats,
    mut visit: impl FnMut(&Landing, &mut Stats) -> bool,
) {
    let u1 = |d: u32| crate::sampler::uniform(seed, j, y, 0, d);
    let u2 = |d: u32| {
        (
            crate::sampler::uniform(seed, j, y, 1, 2 * d),
            crate::sampler::uniform(seed, j, y, 1, 2 * d + 1),
        )
    };
    // (a ray's time is its place in the shutter, 0 to 1)
    let time = if moving { u1(dims::LIGHT_TIME) } else { 0.0 };
    let Some(PathStart { beta, ray, .. }) = setup.start(
        scene,
        u1(dims::LIGHT_CHOICE),
        u2(dims::LIGHT_POS),
        u2(dims::LIGHT_DIR),
        time,
    ) else {
        return;
    };
    let (mut beta, mut ray) = (beta * scale, ray);
    let mut specular_only = true;
    for q in 0..max_depth {
        st.secondary_rays += 1;
        let Some(hit) = scene.intersect(&ray, ray.t_max) else {
            break;
        };
        let m = &scene.materials()[hit.material as usize];
        let (sp, ng) = super::shading_point(m, &hit, -ray.d);
        let bsdf = Bsdf::new(scene.materials(), hit.material, &sp);
        let wi = -ray.d;
        let landing = Landing {
            q,
            hit: &hit,
            bsdf: &bsdf,
            wi,
            beta,
            specular_only,
        };
        if !visit(&landing, st) || q + 1 == max_depth {
            break;
        }
        let block = dims::LIGHT_PATH.at(q + 1, 0);
        let Some(bs) = bsdf.sample_mode(
            wi,
            u1(block + 1),
            u2(block + 2),
            TransportMode::Importance { ng },
        ) else {
            break;
        };
        specular_only &= bs.delta;
        let next = beta * bs.weight;
        let keep = (next.max_element() / beta.max_element()).min(1.0);
        if !(keep > 0.0) || u1(block + 3) >= keep {
            break;
        }
        beta = next / keep;
        if !beta.is_finite() {
            break;
        }
        ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(time);
    }
}

/// The radius of the scene's bounding sphere (of its bounded objects; 1 for none): the scale
/// that photon mapping's default radii are taken from.
pub fn scene_bound(scene: &Scene) -> f32 {
    // (a scene of huge extent: clamped, so that a radius from it and its square stay finite)
    bounding_sphere(scene).1.min(1e18)
}

/// The sphere (centre, radius) about the box of the scene's bounded objects; the unit sphere
/// for a scene without any.
fn bounding_sphere(scene: &Scene) -> (Vec3, f32) {
    let b = scene
        .objects()
        .iter()
        .map(|o| o.bounds())
        .filter(|b| b.is_finite())
        .fold(crate::math::Aabb::EMPTY, |a, b| a.union(b));
    if b.is_finite() && b.max.cmpge(b.min).all() {
        let c = (b.min + b.max) * 0.5;
        (c, ((b.max - b.min).length() * 0.5).max(1e-3))
    } else {
        (Vec3::ZERO, 1.0)
    }
}

/// The start of a light path: the light's emission sample and the throughput leaving it.
pub(crate) struct PathStart {
    /// Which entry of the setup's choice it came from.
    pub(crate) k: usize,
    /// The probability of that choice.
    pub(crate) p_light: f32,
    /// The light's emission sample.
    pub(crate) es: EmissionSample,
    /// `L_e |cos| / (p_light pdf_pos pdf_dir)`: the power the path stands for.
    pub(crate) beta: Color,
    /// The first ray, off the light's surface, at `time`.
    pub(crate) ray: Ray,
}

impl Setup {
    pub(crate) fn new(scene: &Scene) -> Setup {
        let bounds = bounding_sphere(scene);
        let pi = std::f32::consts::PI;
        let mut power = Vec::new();
        let mut emitters = Vec::new();
        for (i, l) in scene.lights().iter().enumerate() {
            let lum = |c: Color| crate::math::luminance(c).max(0.0);
            let p = match l {
                Light::Point {
                    intensity,
                    falloff: crate::light::Falloff::InverseSquare,
                    ..
                } => 4.0 * pi * lum(*intensity),
                Light::Spot {
                    intensity,
                    falloff: crate::light::Falloff::InverseSquare,
                    cos_outer,
                    cos_inner,
                    ..
                } => 2.0 * pi * lum(*intensity) * (1.0 - 0.5 * (cos_outer + cos_inner)),
                Light::Point { .. } | Light::Spot { .. } => 0.0,
                Light::Directional { radiance, .. } => lum(*radiance) * pi * bounds.1 * bounds.1,
                Light::Area {
                    emitter,
                    radiance,
                    two_sided,
                    ..
                } => {
                    let sides = if *two_sided { 2.0 } else { 1.0 };
                    lum(*radiance) * pi * emitter.area() * sides
                }
            };
            if p > 0.0 && p.is_finite() {
                power.push(p);
                emitters.push(Some(i));
            }
        }
        if let Background::Environment(env) = scene.background() {
            let p = env.power() * 4.0 * pi * pi * bounds.1 * bounds.1;
            if p > 0.0 && p.is_finite() {
                power.push(p);
                emitters.push(None);
            }
        }
        let total: f32 = power.iter().sum();
        let filter = &scene.settings().filter;
        let r = filter.radius();
        let n = 4096;
        let integral: f64 = (0..n)
            .map(|k| {
                let x = -r + 2.0 * r * (k as f32 + 0.5) / n as f32;
                filter.eval(x) as f64 * (2.0 * r / n as f32) as f64
            })
            .sum();
        Setup {
            choice: (total > 0.0).then(|| Cdf::new(&power)),
            prob: power.iter().map(|p| p / total).collect(),
            emitters,
            bounds,
            filter_norm: (1.0 / (integral * integral)) as f32,
            total_power: total,
        }
    }

    /// A light chosen by `u_choice` in proportion to power and a ray leaving it for `u_pos`
    /// and `u_dir`, at `time`; `None` where there is no light or the sample carries nothing.
    pub(crate) fn start(
        &self,
        scene: &Scene,
        u_choice: f32,
        u_pos: (f32, f32),
        u_dir: (f32, f32),
        time: f32,
    ) -> Option<PathStart> {
        let (k, _) = self.choice.as_ref()?.sample(u_choice);
        let p_light = self.prob[k];
        let es: EmissionSample = match self.emitters[k] {
            Some(li) => scene.lights()[li].sample_le(u_pos, u_dir, self.bounds),
            None => match scene.background() {
                Background::Environment(env) => env.sample_le(u_pos, u_dir, self.bounds),
                _ => None,
            },
        }?;
        if !(es.pdf_pos > 0.0 && es.pdf_dir > 0.0) {
            return None;
        }
        let cos0 = es.normal.map_or(1.0, |n| n.dot(es.ray.d).abs());
        let beta = es.le * (cos0 / (p_light * es.pdf_pos * es.pdf_dir));
        let mut ray = es.ray.at_time(time);
        if let Some(n) = es.normal {
            ray = Ray::new(offset_ray_origin(ray.o, n, ray.d), ray.d).at_time(time);
        }
        Some(PathStart {
            k,
            p_light,
            es,
            beta,
            ray,
        })
    }
}

impl LightTracer {
    /// One part of the render: the light paths of the pixels in `part.crop` (light path `k`
    /// belongs to pixel `k div spp`) and, of each, the sample indices `part.samples`; their
    /// splats, which land anywhere on the image, on a film of the whole image. Parts that cover
    /// every pixel and sample once, merged ([`Film::merge`]) in any order, are the same bits
    /// as the whole render's film: the unit a farm or a pass splits the work into.
    pub fn render_part(
        &self,
        scene: &Scene,
        part: &Part,
        threads: Option<usize>,
        progress: Option<crate::render::Progress>,
    ) -> Result<(Film, Stats), crate::Error> {
        let s = scene.settings();
        let (w, h) = (s.width, s.height);
        part.check(w, h, s.spp)?;
        let [x0, y0, x1, y1] = part.crop;
        let (rows, samples) = (y0..y1, part.samples.clone());
        // what light paths cannot render yet is an error, not a picture missing it
        check_light_paths(scene, "the light tracer", true)?;
        let setup = Setup::new(scene);
        let mut film = Film::new(w, h)?;
        let splat_film = film.splats_mut()?;
        let mut stats = Stats::default();
        let rounds = (rows.end - rows.start).div_ceil(ROWS_PER_ROUND);
        let run = |film: &mut SplatFilm, stats: &mut Stats| {
            for round in 0..rounds {
                let first = rows.start + round * ROWS_PER_ROUND;
                let batch: Vec<u32> = (first..(first + ROWS_PER_ROUND).min(rows.end)).collect();
                let batches: Vec<(Vec<Splat>, Stats)> = batch
                    .par_iter()
                    .map(|&y| {
                        let mut splats = Vec::new();
                        let mut st = Stats::default();
                        for x in x0..x1 {
                            let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
                            for i in samples.clone() {
                                sample.set_index(i);
                                self.path(scene, &setup, &sample, &mut splats, &mut st);
                            }
                        }
                        (splats, st)
                    })
                    .collect();
                // (fixed-point sums: the order they are added in changes no bit)
                for (splats, st) in batches {
                    stats.add(&st);
                    for (k, c) in splats {
                        film.add(k as usize, c);
                    }
                }
                if let Some(p) = progress {
                    p(round as usize + 1, rounds as usize);
                }
            }
        };
        crate::render::on_threads(threads, || run(splat_film, &mut stats))?;
        Ok((film, stats))
    }

    /// Adds `c`, arriving at raster position `raster`, to the pixels the filter reaches (the
    /// filter normalised to integrate to one), as `(pixel, light)`.
    pub(crate) fn splat(
        scene: &Scene,
        setup: &Setup,
        raster: (f32, f32),
        c: Color,
        out: &mut Vec<Splat>,
        stats: &mut Stats,
    ) {
        if !c.is_finite() {
            stats.bad_samples += 1;
            return;
        }
        if c.max_element() <= 0.0 {
            return;
        }
        let s = scene.settings();
        let f = &s.filter;
        let r = f.radius();
        let (x0, x1) = (
            (raster.0 - r - 0.5).ceil().max(0.0) as i64,
            (raster.0 + r - 0.5).floor() as i64,
        );
        let (y0, y1) = (
            (raster.1 - r - 0.5).ceil().max(0.0) as i64,
            (raster.1 + r - 0.5).floor() as i64,
        );
        for py in y0..=y1.min(s.height as i64 - 1) {
            let fy = f.eval(py as f32 + 0.5 - raster.1);
            if fy == 0.0 {
                continue;
            }
            for px in x0..=x1.min(s.width as i64 - 1) {
                let wgt = f.eval(px as f32 + 0.5 - raster.0) * fy * setup.filter_norm;
                if wgt != 0.0 {
                    let v = c * wgt;
                    out.push(((py as u32) * s.width + px as u32, v.to_array()));
                }
            }
        }
    }

    /// One light path: sample `sample`'s numbers.
    fn path(
        &self,
        scene: &Scene,
        setup: &Setup,
        sample: &SampleRef,
        out: &mut Vec<Splat>,
        stats: &mut Stats,
    ) {
        let s = scene.settings();
        let (w, h) = (s.width, s.height);
        let cam: &Camera = scene.camera();
        let time = if cam.shutter[1] > cam.shutter[0] {
            sample.get1(dims::LIGHT_TIME)
        } else {
            0.0
        };
        let Some(PathStart {
            k,
            p_light,
            es,
            beta,
            ray,
        }) = setup.start(
            scene,
            sample.get1(dims::LIGHT_CHOICE),
            sample.get2(dims::LIGHT_POS),
            sample.get2(dims::LIGHT_DIR),
            time,
        )
        else {
            return;
        };
        // the light seen directly: an area light's point joined to the camera
        if let Some(n) = es.normal {
            if let Some(cs) = cam.sample_importance(w, h, es.ray.o, sample.get2(dims::LIGHT_LENS)) {
                let two_sided = matches!(
                    setup.emitters[k].map(|i| &scene.lights()[i]),
                    Some(Light::Area {
                        two_sided: true,
                        ..
                    })
                );
                let cos = if two_sided {
                    cs.wi.dot(n).abs()
                } else {
                    cs.wi.dot(n)
                };
                if cos > 0.0 && self.visible(scene, es.ray.o, n, cs.near_point, time, stats) {
                    let c = es.le * (cos * cs.we / (p_light * es.pdf_pos * cs.pdf));
                    Self::splat(scene, setup, cs.raster, c, out, stats);
                }
            }
        }
        let (mut beta, mut ray) = (beta, ray);
        let beta0 = beta.max_element();
        // vertex `depth` (from 1) joined to the camera is a path with `depth` bounces, which
        // the path tracer's max_depth allows up to max_depth of (1: direct lighting)
        for depth in 1..=self.max_depth {
            stats.secondary_rays += 1;
            let Some(hit) = scene.intersect(&ray, ray.t_max) else {
                break;
            };
            let m = &scene.materials()[hit.material as usize];
            let (sp, ng) = super::shading_point(m, &hit, -ray.d);
            let n = sp.n;
            let bsdf = Bsdf::new(scene.materials(), hit.material, &sp);
            // wo points back along the light's way, to where it came from; the path carries
            // importance's adjoint of radiance (no 1 / eta^2, the shading-normal correction)
            let wo = -ray.d;
            let mode = TransportMode::Importance { ng };
            let block = dims::LIGHT_PATH.at(depth, 0);
            if bsdf.has_smooth_part() {
                if let Some(cs) = cam.sample_importance(w, h, hit.p, sample.get2(block)) {
                    let f = bsdf.eval_mode(wo, cs.wi, mode);
                    if f != Color::ZERO
                        && self.visible(scene, hit.p, ng, cs.near_point, time, stats)
                    {
                        let c = beta * f * (cs.wi.dot(n).abs() * cs.we / cs.pdf);
                        Self::splat(scene, setup, cs.raster, c, out, stats);
                    }
                }
            }
            let u_lobe = sample.get1(block + 1);
            let Some(bs) = bsdf.sample_mode(wo, u_lobe, sample.get2(block + 2), mode) else {
                break;
            };
            beta *= bs.weight;
            if beta.max_element() <= 0.0 || !beta.is_finite() {
                break;
            }
            // Russian roulette from the second vertex on, on the throughput against the start's
            if depth >= 2 {
                let q = (beta.max_element() / beta0).clamp(0.05, 1.0);
                if sample.get1(block + 3) >= q {
                    break;
                }
                beta /= q;
            }
            ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(time);
        }
    }

    /// Whether the segment from `p` (on a surface of geometric normal `ng`) to the lens point
    /// is clear.
    fn visible(
        &self,
        scene: &Scene,
        p: Vec3,
        ng: Vec3,
        lens: Vec3,
        time: f32,
        stats: &mut Stats,
    ) -> bool {
        stats.shadow_rays += 1;
        let to = lens - p;
        let o = offset_ray_origin(p, ng, to);
        let d = lens - o;
        let dist = d.length();
        if !(dist > 0.0) {
            return false;
        }
        let ray = Ray::new(o, d / dist).at_time(time);
        scene.shadow_transmittance(&ray, dist * (1.0 - 1e-4), None) != Color::ZERO
    }
}
