//! Bidirectional path tracing (Veach and Guibas 1994; Veach's thesis, 1997, chapter 10; pbrt's
//! `bdpt`): for each camera sample a **camera subpath** `z_0 z_1 ...` (the lens, then what the
//! camera ray and its bounces meet) and a **light subpath** `y_0 y_1 ...` (a point on a light
//! chosen by power, then what its ray meets), and every way of joining a prefix of one to a
//! prefix of the other: the strategy `(s, t)` takes `s` light vertices and `t` camera vertices.
//! `s = 0` is a camera path that hits a light, `s = 1` light sampling at a camera vertex, `t = 1`
//! a light vertex joined to the camera (a splat, as the light tracer makes), and the rest join
//! `y_{s-1}` to `z_{t-1}` through the geometry term `G = |cos| |cos| / d^2` and a shadow ray.
//!
//! Each strategy is weighted by multiple importance sampling over all the strategies that could
//! have made the same path, with the power heuristic: `w_s = p_s^2 / sum_i p_i^2`. The densities
//! `p_i` are products of each vertex's density of being sampled from its neighbour on either
//! side (forward, along the subpath that made it, and reverse, as the other subpath would have),
//! kept per vertex in area measure, so that the ratios `p_i / p_s` are running products of
//! `pdf_rev / pdf_fwd` along the path (Veach's recursive formulation, as pbrt writes it).
//!
//! [`vcm`] adds one more technique to these, merging (photon mapping's density estimate), for
//! the paths that no connection can make; both weigh through `technique_weight`.
//!
//! What it renders: area, point and spot lights (not the sky or directional lights yet), a
//! pinhole or thin-lens perspective camera that does not move. A pixel is the filter-weighted
//! mean of its camera samples (their offsets drawn from the pixel filter), plus the light vertices
//! joined to the camera, splatted through the same filter normalised (as the light tracer
//! splats), summed in fixed point: the same bytes on any number of threads.

use super::light::{PathStart, Setup};
use super::Stats;
use crate::camera::Camera;
use crate::film::{Film, Part, SplatFilm};
use crate::light::Light;
use crate::material::{Bsdf, TransportMode};
use crate::math::{offset_ray_origin, Color, Ray, Vec3};
use crate::sampler::{dims, SampleRef};
use crate::scene::Scene;
use rayon::prelude::*;

pub mod vcm;

/// Bidirectional path tracing with multiple importance sampling over all strategies.
pub struct Bdpt {
    /// The most bounces of a path, as the path tracer counts them.
    pub max_depth: u32,
}

/// What a vertex is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// The lens point.
    Camera,
    /// A point on a light that starts a light subpath (or is sampled for `s = 1`): the light's
    /// entry in the setup's choice.
    Light(usize),
    /// A surface point.
    Surface,
}

/// One vertex of a subpath.
struct Vertex {
    kind: Kind,
    p: Vec3,
    /// The geometric normal (zero for a point light and the camera).
    ng: Vec3,
    /// The shading normal.
    ns: Vec3,
    /// The direction back toward the vertex before it on its subpath.
    wo: Vec3,
    /// The subpath's throughput up to this vertex.
    beta: Color,
    bsdf: Option<Bsdf>,
    /// The object hit (surfaces), to find an area light, and its material (which the tests
    /// rebuild a path's BSDFs from).
    object: u32,
    #[cfg_attr(not(test), allow(dead_code))]
    material: u32,
    /// A surface hit on its front (for a one-sided area light).
    front: bool,
    /// The radiance the surface gives off here (its material's, textured).
    le: Color,
    /// Sampled from a delta lobe (a mirror, glass): no connection can end here.
    delta: bool,
    /// Density of being sampled by its own subpath (area measure).
    pdf_fwd: f32,
    /// Density of being sampled by the other subpath (area measure).
    pdf_rev: f32,
}

impl Vertex {
    /// A subpath's end that is not a surface: the lens point or a point on a light, of normal
    /// `n` (zero for the camera and a point light), throughput `beta` and forward density
    /// `pdf_fwd`.
    fn endpoint(kind: Kind, p: Vec3, n: Vec3, beta: Color, pdf_fwd: f32) -> Vertex {
        Vertex {
            kind,
            p,
            ng: n,
            ns: n,
            wo: Vec3::ZERO,
            beta,
            bsdf: None,
            object: 0,
            material: 0,
            front: true,
            le: Color::ZERO,
            delta: false,
            pdf_fwd,
            pdf_rev: 0.0,
        }
    }

    fn on_surface(&self) -> bool {
        self.ng != Vec3::ZERO
    }

    /// Whether a connection can end here (a surface with a part that is not a delta, a light,
    /// the lens).
    fn connectible(&self) -> bool {
        match self.kind {
            Kind::Surface => self.bsdf.as_ref().is_some_and(|b| b.has_smooth_part()),
            _ => true,
        }
    }

    /// A solid-angle density of going from this vertex to `next`, as an area density at `next`.
    fn convert_density(&self, pdf: f32, next: &Vertex) -> f32 {
        let w = next.p - self.p;
        let d2 = w.length_squared();
        if !(d2 > 0.0) {
            return 0.0;
        }
        let mut pdf = pdf / d2;
        if next.on_surface() {
            pdf *= next.ng.dot(w / d2.sqrt()).abs();
        }
        pdf
    }

    /// The BSDF at this surface vertex for the connection toward `next`, for a path carrying
    /// `mode` (the vertex's `wo` is its own subpath's).
    fn f(&self, next: &Vertex, mode: TransportMode) -> Color {
        let Some(b) = &self.bsdf else {
            return Color::ZERO;
        };
        let wi = (next.p - self.p).normalize_or_zero();
        if wi == Vec3::ZERO {
            return Color::ZERO;
        }
        b.eval_mode(self.wo, wi, mode)
    }
}

/// The scene-dependent part shared by every path of a render.
struct Ctx<'a> {
    scene: &'a Scene,
    setup: Setup,
    /// For each of the scene's lights, its entry in the setup's choice.
    entry_of_light: Vec<Option<usize>>,
    cam: &'a Camera,
    w: u32,
    h: u32,
    /// The pixel filter's sampling table (camera samples' offsets drawn from it).
    filter: crate::film::FilterSampler,
}

impl<'a> Ctx<'a> {
    fn new(scene: &'a Scene) -> Ctx<'a> {
        let settings = scene.settings();
        let setup = Setup::new(scene);
        let mut entry_of_light = vec![None; scene.lights().len()];
        for (k, e) in setup.emitters.iter().enumerate() {
            if let Some(i) = e {
                entry_of_light[*i] = Some(k);
            }
        }
        Ctx {
            scene,
            setup,
            entry_of_light,
            cam: scene.camera(),
            w: settings.width,
            h: settings.height,
            filter: settings.filter.sampler(),
        }
    }

    /// The scene's light of a choice entry.
    fn light(&self, k: usize) -> &Light {
        &self.scene.lights()[self.setup.emitters[k].expect("no sky in bdpt")]
    }

    /// The choice entry of the area light that a surface vertex lies on, if any.
    fn light_at(&self, v: &Vertex) -> Option<usize> {
        if v.kind != Kind::Surface {
            return None;
        }
        let lp = self.scene.light_power();
        let k = lp.index_of(v.object)?;
        self.entry_of_light[lp.light_index(k)]
    }

    /// The density with which the vertex `v` (a light vertex or a surface of an area light,
    /// emitting) sends its light toward `to`, as an area density at `to`.
    fn pdf_light(&self, k: usize, v: &Vertex, to: &Vertex) -> f32 {
        let w = to.p - v.p;
        let d2 = w.length_squared();
        if !(d2 > 0.0) {
            return 0.0;
        }
        let dir = w / d2.sqrt();
        let (_, pdf_dir) =
            self.light(k)
                .pdf_le(&Ray::new(v.p, dir), emit_normal(v, dir), self.setup.bounds);
        let mut pdf = pdf_dir / d2;
        if to.on_surface() {
            pdf *= to.ng.dot(dir).abs();
        }
        pdf
    }

    /// The density with which a light subpath starts at `v` (choosing its light, then the point).
    fn pdf_light_origin(&self, k: usize, v: &Vertex, to: &Vertex) -> f32 {
        let dir = (to.p - v.p).normalize_or_zero();
        let (pdf_pos, _) =
            self.light(k)
                .pdf_le(&Ray::new(v.p, dir), emit_normal(v, dir), self.setup.bounds);
        pdf_pos * self.setup.prob[k]
    }

    /// The density (area measure at `next`) with which the vertex `v`'s subpath would go on from
    /// `v` to `next`, having come from `prev`.
    fn pdf(&self, v: &Vertex, prev: Option<&Vertex>, next: &Vertex) -> f32 {
        let pdf = match v.kind {
            Kind::Light(k) => return self.pdf_light(k, v, next),
            Kind::Camera => {
                let d = (next.p - v.p).normalize_or_zero();
                self.cam.pdf_we(self.w, self.h, d).1
            }
            Kind::Surface => {
                let (Some(b), Some(prev)) = (&v.bsdf, prev) else {
                    return 0.0;
                };
                let wp = (prev.p - v.p).normalize_or_zero();
                let wn = (next.p - v.p).normalize_or_zero();
                b.pdf(wp, wn)
            }
        };
        v.convert_density(pdf, next)
    }

    /// The light an emitting surface vertex `v` sends back along its subpath: an area light on
    /// its front only (both sides if two-sided), other glowing surfaces on both.
    fn le(&self, v: &Vertex) -> Color {
        if v.kind != Kind::Surface {
            return Color::ZERO;
        }
        if v.le == Color::ZERO {
            return Color::ZERO;
        }
        if !self.scene.light_power().emits_toward(v.object, v.front) {
            return Color::ZERO;
        }
        v.le
    }

    /// The camera ray of a sample of pixel `(x, y)`, its place about the pixel's centre drawn
    /// from the pixel filter, and the sample's filter weight.
    fn camera_ray(&self, x: u32, y: u32, sample: &SampleRef) -> (Ray, f32) {
        let (dx, dy, wt) = if self.scene.settings().spp == 1 {
            (0.0, 0.0, 1.0)
        } else {
            let (u, v) = sample.get2(dims::PIXEL);
            self.filter.sample(u, v)
        };
        let (px, py) = (x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
        (crate::render::camera_ray(self.scene, sample, px, py), wt)
    }

    /// Whether the segment between two vertices is clear.
    fn visible(&self, a: &Vertex, b: &Vertex, time: f32, stats: &mut Stats) -> bool {
        stats.shadow_rays += 1;
        let to = b.p - a.p;
        let o = if a.on_surface() {
            offset_ray_origin(a.p, a.ng, to)
        } else {
            a.p
        };
        let target = if b.on_surface() {
            offset_ray_origin(b.p, b.ng, -to)
        } else {
            b.p
        };
        let d = target - o;
        let dist = d.length();
        if !(dist > 0.0) {
            return false;
        }
        let ray = Ray::new(o, d / dist).at_time(time);
        self.scene
            .shadow_transmittance(&ray, dist * (1.0 - 1e-4), None)
            != Color::ZERO
    }
}

/// The normal a light vertex emits about (zero for a point light), turned toward `dir` for a
/// two-sided light's back.
fn emit_normal(v: &Vertex, dir: Vec3) -> Vec3 {
    if v.ng == Vec3::ZERO {
        return Vec3::ZERO;
    }
    if v.ng.dot(dir) < 0.0 {
        -v.ng
    } else {
        v.ng
    }
}

/// The strategies `(s, t)` BDPT uses up to `max_depth` bounces, by depth and then `t`: every
/// split of every path length but `(1, 1)` (a light vertex joined to the lens, which pbrt also
/// leaves out: the camera seeing a light is `(0, 2)`).
pub fn strategies(max_depth: u32) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for d in 0..=max_depth {
        for t in 1..=d + 2 {
            let s = d + 2 - t;
            if !(s == 1 && t == 1) {
                out.push((s, t));
            }
        }
    }
    out
}

/// The position of strategy `(s, t)` in [`strategies`]: the strategies of the shorter depths
/// (one at depth 0, `d + 2` at depth `d`), then `t`.
fn strategy_index(s: usize, t: usize) -> usize {
    let d = s + t - 2;
    let before: usize = (0..d).map(|e| e + 2 - (e == 0) as usize).sum();
    before + t - 1 - (d == 0 && t > 1) as usize
}

/// Most bounces with which each strategy's image can be written (151 images).
pub const MAX_STRATEGY_DEPTH: u32 = 15;

/// The image of each strategy's weighted contribution, named by its `(s, t)`; they sum to the
/// image.
pub type StrategyImages = Vec<((u32, u32), Vec<[f32; 3]>)>;

impl Bdpt {
    /// A part of the render (`part`): the film of its pixels' camera samples (each pixel's
    /// samples' mean) and of the splats of their light subpaths joined to the camera, which
    /// merges with the other parts' into the whole render's; and the rays traced. With
    /// `strategies` (whole renders only) also the image of each strategy (at most
    /// [`MAX_STRATEGY_DEPTH`] bounces): its weighted contribution (`Some(true)`; they sum to the
    /// image) or its own estimate of the light it can carry, without its weight (`Some(false)`).
    pub fn render_all(
        &self,
        scene: &Scene,
        part: &Part,
        threads: Option<usize>,
        progress: Option<crate::render::Progress>,
        strategies: Option<bool>,
    ) -> Result<(Film, Stats, StrategyImages), crate::Error> {
        let s = scene.settings();
        part.check(s.width, s.height, s.spp)?;
        if strategies.is_some() && !part.is_whole(s.width, s.height, s.spp) {
            return Err(crate::Error::Options(
                "strategy_images are made by a whole render, not by a part of one".into(),
            ));
        }
        if strategies.is_some() && self.max_depth > MAX_STRATEGY_DEPTH {
            return Err(crate::Error::Options(format!(
                "strategy_images needs max_depth at most {MAX_STRATEGY_DEPTH} (an image for each of the strategies), not {}",
                self.max_depth
            )));
        }
        check(scene, "bdpt")?;
        let ctx = Ctx::new(scene);
        let engine = Engine {
            max_depth: self.max_depth,
            eta: 0.0,
            strategy_weights: strategies.unwrap_or(true),
        };
        let run = || engine.rows(&ctx, part, progress, strategies.is_some());
        crate::render::on_threads(threads, run)?
    }
}

/// What the bidirectional integrators (`what`: BDPT, VCM) cannot render: a scene whose light
/// paths cannot reach the camera, the sky, a directional light.
fn check(scene: &Scene, what: &str) -> Result<(), crate::Error> {
    super::light::check_light_paths(scene, what, true)?;
    if matches!(scene.background(), crate::scene::Background::Environment(_))
        || scene
            .lights()
            .iter()
            .any(|l| matches!(l, Light::Directional { .. }))
    {
        return Err(crate::Error::Options(format!(
            "{what} does not take an environment or a directional light yet: area, point and spot lights only"
        )));
    }
    Ok(())
}

/// Splats: (pixel, strategy, light for the image, light for the strategy's image).
type Splats = Vec<(u32, u32, [f32; 3], [f32; 3])>;

/// Where [`Engine::join`] puts what is not the pixel's own light: the splats, each strategy's
/// part of the pixel (when its images are asked for), and the sample's filter weight.
type Sink<'a> = (&'a mut Splats, &'a mut [[f64; 3]], f32);

/// Which strategies [`Engine::join`] makes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Joins {
    /// All of them.
    All,
    /// Those that join a light vertex to the camera (`t = 1`: splats).
    Camera,
    /// Those that add to the camera sample's own pixel (`t >= 2`).
    Pixel,
}

/// The subpaths, connections and weights that BDPT and VCM share: `eta` is VCM's
/// vertex-merging density factor, `pi r^2 N` (0: connections only, BDPT).
struct Engine {
    max_depth: u32,
    eta: f64,
    /// Strategy images: weighted, or each strategy's own estimate.
    strategy_weights: bool,
}

impl Engine {
    fn rows(
        &self,
        ctx: &Ctx,
        part: &Part,
        progress: Option<crate::render::Progress>,
        by_strategy: bool,
    ) -> Result<(Film, Stats, StrategyImages), crate::Error> {
        let s = ctx.scene.settings();
        let (w, h) = (s.width, s.height);
        let [x0, y0, x1, y1] = part.crop;
        let list = if by_strategy {
            strategies(self.max_depth)
        } else {
            Vec::new()
        };
        let ns = list.len();
        let mut film = Film::new(w, h)?;
        let splats = std::sync::Mutex::new(SplatFilm::new(w, h)?);
        // (each strategy's splats apart, when its image is asked for)
        let strategy_splats = std::sync::Mutex::new(
            (0..ns)
                .map(|_| SplatFilm::new(w, h))
                .collect::<Result<Vec<_>, _>>()?,
        );
        let done = std::sync::atomic::AtomicUsize::new(0);
        type Row = (Vec<[crate::film::Fixed; 4]>, Vec<[f32; 3]>, Stats);
        let rows: Vec<Row> = (y0..y1)
            .into_par_iter()
            .map(|y| {
                let mut st = Stats::default();
                let mut row = vec![[0 as crate::film::Fixed; 4]; (x1 - x0) as usize];
                let mut row_strat = vec![[0.0f32; 3]; (x1 - x0) as usize * ns];
                let mut film = Vec::new();
                let mut per = vec![[0.0f64; 3]; ns];
                for x in x0..x1 {
                    let i = (x - x0) as usize;
                    let (mut sum, mut wsum) = ([0 as crate::film::Fixed; 4], 0.0f64);
                    per.iter_mut().for_each(|p| *p = [0.0; 3]);
                    let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
                    for k in part.samples.clone() {
                        sample.set_index(k);
                        let (c, wt) = self.sample(ctx, x, y, &sample, &mut film, &mut per, &mut st);
                        wsum += wt as f64;
                        // (the filter-weighted sums of the samples, as the importance-sampled
                        // filter makes them: weights of 1, or of the sign for Mitchell's lobes)
                        let c = if c.is_finite() {
                            c.max(Color::ZERO)
                        } else {
                            st.bad_samples += 1;
                            Color::ZERO
                        };
                        let v = crate::film::weighted(c.to_array(), wt);
                        for q in 0..4 {
                            sum[q] += v[q];
                        }
                    }
                    row[i] = sum;
                    let norm = if wsum > 0.0 { 1.0 / wsum } else { 0.0 };
                    for (k, p) in per.iter().enumerate() {
                        row_strat[i * ns + k] = p.map(|v| (v * norm) as f32);
                    }
                }
                {
                    let mut f = splats.lock().expect("a splat film");
                    for (k, _, c, _) in &film {
                        f.add(*k as usize, *c);
                    }
                }
                if ns > 0 {
                    let mut f = strategy_splats.lock().expect("the strategies' films");
                    for (k, j, _, c) in &film {
                        f[*j as usize].add(*k as usize, *c);
                    }
                }
                if let Some(p) = progress {
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    p(n, (y1 - y0) as usize);
                }
                (row, row_strat, st)
            })
            .collect();
        let mut stats = Stats::default();
        let mut per_image: Vec<Vec<[f32; 3]>> = (0..ns)
            .map(|_| Vec::with_capacity((w * h) as usize))
            .collect();
        for (y, (row, row_strat, st)) in (y0..y1).zip(rows) {
            stats.add(&st);
            for (i, v) in row.into_iter().enumerate() {
                film.add((y * w + x0) as usize + i, v);
            }
            for x in 0..(x1 - x0) as usize {
                for (k, img) in per_image.iter_mut().enumerate() {
                    img.push(row_strat[x * ns + k]);
                }
            }
        }
        film.splats_mut()?
            .merge(&splats.into_inner().expect("a splat film"))?;
        let clean = |v: f32| if v > 0.0 && v.is_finite() { v } else { 0.0 };
        let films = strategy_splats.into_inner().expect("the strategies' films");
        let mut out = Vec::with_capacity(ns);
        for ((st_, mut img), f) in list.into_iter().zip(per_image).zip(films) {
            for (p, q) in img.iter_mut().zip(f.image(s.spp)) {
                for k in 0..3 {
                    p[k] = clean(p[k] + q[k]);
                }
            }
            out.push((st_, img));
        }
        Ok((film, stats, out))
    }

    /// One camera sample of pixel `(x, y)`: its light for the pixel, and its splats (pixel,
    /// strategy, light); with `per` not empty, each strategy's part of the pixel's light too.
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &self,
        ctx: &Ctx,
        x: u32,
        y: u32,
        sample: &SampleRef,
        film: &mut Splats,
        per: &mut [[f64; 3]],
        st: &mut Stats,
    ) -> (Color, f32) {
        let (ray, wt) = ctx.camera_ray(x, y, sample);
        let time = ray.time;
        st.camera_rays += 1;
        let camera = self.camera_subpath(ctx, &ray, sample, st);
        let light = self.light_subpath(ctx, sample, time, st);
        let l = self.join(
            ctx,
            &light,
            &camera,
            Joins::All,
            sample,
            time,
            (film, per, wt),
            st,
        );
        (l, wt)
    }

    /// Every strategy `(s, t)` of `joins` that the subpaths make: the light they add to the
    /// pixel, weighted, and (`t = 1`) their splats pushed onto `film` as (pixel, strategy, light)
    /// (the strategy 0 unless `per` is not empty); with `per` not empty, each strategy's part of
    /// the pixel's light added to it, times the sample's filter weight `wt`.
    #[allow(clippy::too_many_arguments)]
    fn join(
        &self,
        ctx: &Ctx,
        light: &[Vertex],
        camera: &[Vertex],
        joins: Joins,
        sample: &SampleRef,
        time: f32,
        (film, per, wt): Sink,
        st: &mut Stats,
    ) -> Color {
        let index = strategy_index;
        let mut l = Color::ZERO;
        let mut splats = Vec::new();
        for t in 1..=camera.len() {
            if (t == 1 && joins == Joins::Pixel) || (t > 1 && joins == Joins::Camera) {
                continue;
            }
            for s_ in 0..=light.len() {
                let depth = t as i64 + s_ as i64 - 2;
                if (s_ == 1 && t == 1) || depth < 0 || depth > self.max_depth as i64 {
                    continue;
                }
                // what the strategy's own image takes: its weighted light, or without the
                // weight its own estimate (nothing where the weight is 0: another strategy's)
                let own = |c: Color, w: f32| match self.strategy_weights {
                    _ if w == 0.0 => Color::ZERO,
                    true => c * w,
                    false => c,
                };
                if t == 1 {
                    if let Some((raster, c, w)) =
                        self.connect_to_camera(ctx, light, s_, camera, sample, time, st)
                    {
                        // through the pixel filter, normalised, onto the pixels it reaches
                        let j = if per.is_empty() {
                            0
                        } else {
                            index(s_, t) as u32
                        };
                        let (main, mine) = (c * w, own(c, w));
                        if !main.is_finite() || !mine.is_finite() {
                            st.bad_samples += 1;
                            continue;
                        }
                        if main.max_element() <= 0.0 && mine.max_element() <= 0.0 {
                            continue;
                        }
                        splats.clear();
                        super::light::LightTracer::splat(
                            ctx.scene,
                            &ctx.setup,
                            raster,
                            Color::ONE,
                            &mut splats,
                            st,
                        );
                        film.extend(splats.iter().map(|&(k, f)| {
                            let f = Color::from(f);
                            (k, j, (f * main).to_array(), (f * mine).to_array())
                        }));
                    }
                } else {
                    let (c, w) = self.connect(ctx, light, s_, camera, t, sample, time, st);
                    l += c * w;
                    let mine = own(c, w);
                    if !per.is_empty() && mine.is_finite() {
                        let p = &mut per[index(s_, t)];
                        for (a, v) in p.iter_mut().zip(mine.to_array()) {
                            *a += (wt * v.max(0.0)) as f64;
                        }
                    }
                }
            }
        }
        l
    }

    fn camera_subpath(
        &self,
        ctx: &Ctx,
        ray: &Ray,
        sample: &SampleRef,
        st: &mut Stats,
    ) -> Vec<Vertex> {
        let o = ctx.cam.ray_start(ray);
        let cam = Vertex::endpoint(Kind::Camera, o, Vec3::ZERO, Color::ONE, 1.0);
        let mut path = vec![cam];
        self.walk(
            ctx,
            *ray,
            Color::ONE,
            self.max_depth + 1,
            TransportMode::Radiance,
            dims::PATH,
            sample,
            &mut path,
            st,
        );
        path
    }

    fn light_subpath(
        &self,
        ctx: &Ctx,
        sample: &SampleRef,
        time: f32,
        st: &mut Stats,
    ) -> Vec<Vertex> {
        let Some(PathStart {
            k,
            p_light,
            es,
            beta,
            ray,
        }) = ctx.setup.start(
            ctx.scene,
            sample.get1(dims::BDPT_LIGHT.at(0, 0)),
            sample.get2(dims::BDPT_LIGHT.at(0, 1)),
            sample.get2(dims::BDPT_LIGHT.at(0, 2)),
            time,
        )
        else {
            return Vec::new();
        };
        let n = es.normal.unwrap_or(Vec3::ZERO);
        let lv = Vertex::endpoint(
            Kind::Light(k),
            es.ray.o,
            n,
            es.le / (es.pdf_pos * p_light),
            es.pdf_pos * p_light,
        );
        let mut path = vec![lv];
        self.walk(
            ctx,
            ray,
            beta,
            self.max_depth,
            TransportMode::Importance { ng: Vec3::Z },
            dims::BDPT_LIGHT_PATH,
            sample,
            &mut path,
            st,
        );
        path
    }

    /// Extends `path` (holding its first vertex) by a random walk from `ray` of throughput `beta`,
    /// whose direction was drawn with solid-angle density `pdf_dir`, up to `max` more vertices.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        ctx: &Ctx,
        mut ray: Ray,
        mut beta: Color,
        max: u32,
        mode: TransportMode,
        blocks: dims::Blocks,
        sample: &SampleRef,
        path: &mut Vec<Vertex>,
        st: &mut Stats,
    ) {
        let importance = matches!(mode, TransportMode::Importance { .. });
        let beta0 = beta.max_element();
        // whether the vertex before the next was left by a delta lobe (then no other strategy
        // can reach the next one the same way: its densities are 0)
        let mut prev_delta = false;
        for bounce in 0..max {
            st.secondary_rays += (bounce > 0 || importance) as u64;
            let Some(hit) = ctx.scene.intersect(&ray, ray.t_max) else {
                break;
            };
            let m = &ctx.scene.materials()[hit.material as usize];
            let (sp, ng) = super::shading_point(m, &hit, -ray.d);
            let bsdf = Bsdf::new(ctx.scene.materials(), hit.material, &sp);
            let wo = -ray.d;
            path.push(Vertex {
                kind: Kind::Surface,
                p: hit.p,
                ng,
                ns: sp.n,
                wo,
                beta,
                bsdf: Some(bsdf),
                object: hit.object,
                material: hit.material,
                front: hit.front_face,
                le: m.emitted(&hit.tex()),
                delta: false,
                pdf_fwd: 0.0,
                pdf_rev: 0.0,
            });
            // this vertex's density as its subpath sampled it, and the one before it's as the
            // other subpath would, both from the vertices' places (the same arithmetic that the
            // weights recompute at a connection, so that they agree to the bit)
            let n = path.len() - 1;
            path[n].pdf_fwd = if prev_delta {
                0.0
            } else {
                ctx.pdf(&path[n - 1], n.checked_sub(2).map(|i| &path[i]), &path[n])
            };
            if n >= 2 {
                path[n - 2].pdf_rev = if prev_delta {
                    0.0
                } else {
                    ctx.pdf(&path[n - 1], Some(&path[n]), &path[n - 2])
                };
            }
            if bounce + 1 >= max {
                break;
            }
            let block = blocks.at(bounce, 0);
            let m_mode = match mode {
                TransportMode::Radiance => TransportMode::Radiance,
                TransportMode::Importance { .. } => TransportMode::Importance { ng },
            };
            let bsdf = path[n].bsdf.as_ref().expect("a surface's BSDF");
            let Some(bs) = bsdf.sample_mode(wo, sample.get1(block), sample.get2(block + 1), m_mode)
            else {
                break;
            };
            path[n].delta = bs.delta;
            prev_delta = bs.delta;
            beta *= bs.weight;
            if beta.max_element() <= 0.0 || !beta.is_finite() {
                break;
            }
            // Russian roulette from the third vertex on
            if bounce >= 2 {
                let q = if importance {
                    (beta.max_element() / beta0).clamp(0.05, 1.0)
                } else {
                    beta.max_element().clamp(0.05, 1.0)
                };
                if sample.get1(block + 3) >= q {
                    break;
                }
                beta /= q;
            }
            ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
        }
    }

    /// Strategy `(s, t)` for `t >= 2`: the light it adds to the pixel, and its weight.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &self,
        ctx: &Ctx,
        light: &[Vertex],
        s: usize,
        camera: &[Vertex],
        t: usize,
        sample: &SampleRef,
        time: f32,
        st: &mut Stats,
    ) -> (Color, f32) {
        let pt = &camera[t - 1];
        if s == 0 {
            // the camera subpath hit a light
            let le = ctx.le(pt);
            if le == Color::ZERO {
                return (Color::ZERO, 0.0);
            }
            let c = pt.beta * le;
            let w = match ctx.light_at(pt) {
                Some(k) => self.mis_weight(ctx, light, 0, camera, t, None, Some(k)),
                // glowing, but not a light: only this strategy finds it
                None => 1.0,
            };
            return (c, w);
        }
        if !pt.connectible() {
            return (Color::ZERO, 0.0);
        }
        if s == 1 {
            // light sampling: a light chosen by power, a point on it
            let Some(choice) = &ctx.setup.choice else {
                return (Color::ZERO, 0.0);
            };
            let blk = dims::PATH.at(t as u32 - 2, 0);
            let (k, _) = choice.sample(sample.get1(blk + 4));
            let p_choose = ctx.setup.prob[k];
            let light_obj = ctx.light(k);
            let u = sample.get2(blk + 5);
            let Some(ls) = light_obj.sample_li(pt.p, u, 1.0) else {
                return (Color::ZERO, 0.0);
            };
            let n = ls.normal;
            let mut lv = Vertex::endpoint(
                Kind::Light(k),
                ls.point,
                n,
                ls.li / (ls.pdf * p_choose),
                0.0,
            );
            lv.pdf_fwd = ctx.pdf_light_origin(k, &lv, pt);
            let f = pt.f(&lv, TransportMode::Radiance);
            if f == Color::ZERO {
                return (Color::ZERO, 0.0);
            }
            let c = pt.beta * f * lv.beta * ls.wi.dot(pt.ns).abs();
            if c == Color::ZERO || !ctx.visible(pt, &lv, time, st) {
                return (Color::ZERO, 0.0);
            }
            let w = self.mis_weight(ctx, light, 1, camera, t, Some(&lv), None);
            return (c, w);
        }
        let qs = &light[s - 1];
        if !qs.connectible() {
            return (Color::ZERO, 0.0);
        }
        let f_q = if qs.kind == Kind::Surface {
            qs.f(pt, TransportMode::Importance { ng: qs.ng })
        } else {
            Color::ONE
        };
        let c = qs.beta * f_q * pt.f(qs, TransportMode::Radiance) * pt.beta;
        if c == Color::ZERO {
            return (Color::ZERO, 0.0);
        }
        let g = geometry(qs, pt);
        if !(g > 0.0) || !ctx.visible(qs, pt, time, st) {
            return (Color::ZERO, 0.0);
        }
        (c * g, self.mis_weight(ctx, light, s, camera, t, None, None))
    }

    /// Strategy `(s, 1)`: the light subpath's vertex `s - 1` joined to the camera: the raster
    /// position it reaches, its light there and its weight.
    #[allow(clippy::too_many_arguments)]
    fn connect_to_camera(
        &self,
        ctx: &Ctx,
        light: &[Vertex],
        s: usize,
        camera: &[Vertex],
        sample: &SampleRef,
        time: f32,
        st: &mut Stats,
    ) -> Option<((f32, f32), Color, f32)> {
        let qs = &light[s - 1];
        if !qs.connectible() {
            return None;
        }
        let cs = ctx.cam.sample_importance(
            ctx.w,
            ctx.h,
            qs.p,
            sample.get2(dims::BDPT_LIGHT_PATH.at(s as u32 - 2, 2)),
        )?;
        if !(cs.pdf > 0.0 && cs.we > 0.0) {
            return None;
        }
        let cv = Vertex::endpoint(
            Kind::Camera,
            cs.lens_point,
            Vec3::ZERO,
            Color::splat(cs.we / cs.pdf),
            0.0,
        );
        // (s >= 2: a surface vertex)
        let f = qs.f(&cv, TransportMode::Importance { ng: qs.ng });
        let cos = cs.wi.dot(qs.ns).abs();
        let c = qs.beta * f * cv.beta * cos;
        // (clear as far as the near clipping plane, where camera rays start)
        let near = Vertex::endpoint(Kind::Camera, cs.near_point, Vec3::ZERO, Color::ZERO, 0.0);
        if c == Color::ZERO || !ctx.visible(qs, &near, time, st) {
            return None;
        }
        let w = self.mis_weight(ctx, light, s, camera, 1, Some(&cv), None);
        Some((cs.raster, c, w))
    }

    /// The power-heuristic weight of strategy `(s, t)` against every other that could make the
    /// same path: `1 / (1 + sum_i (p_i / p_s)^2)`, the ratios as running products of
    /// `pdf_rev / pdf_fwd` along each subpath (pbrt's `MISWeight`). `sampled` replaces the
    /// subpath's first vertex for `s = 1` or `t = 1`; `hit_light` is the light a camera subpath
    /// hit for `s = 0`.
    #[allow(clippy::too_many_arguments)]
    fn mis_weight(
        &self,
        ctx: &Ctx,
        light: &[Vertex],
        s: usize,
        camera: &[Vertex],
        t: usize,
        sampled: Option<&Vertex>,
        hit_light: Option<usize>,
    ) -> f32 {
        if s + t == 2 {
            return 1.0;
        }
        // the vertices as this strategy has them (the sampled one in place of the first)
        let lvert = |i: usize| -> &Vertex {
            match sampled {
                Some(v) if s == 1 && i == 0 => v,
                _ => &light[i],
            }
        };
        let cvert = |i: usize| -> &Vertex {
            match sampled {
                Some(v) if t == 1 && i == 0 => v,
                _ => &camera[i],
            }
        };
        // each vertex's (forward, reverse) densities and delta flag, as this strategy sees them
        let mut lq: Vec<(f32, f32, bool)> = (0..s)
            .map(|i| {
                let v = lvert(i);
                (v.pdf_fwd, v.pdf_rev, v.delta)
            })
            .collect();
        let mut cq: Vec<(f32, f32, bool)> = (0..t)
            .map(|i| {
                let v = cvert(i);
                (v.pdf_fwd, v.pdf_rev, v.delta)
            })
            .collect();
        // the connection's ends are not deltas
        cq[t - 1].2 = false;
        if s > 0 {
            lq[s - 1].2 = false;
        }
        let pt = cvert(t - 1);
        let pt_minus = (t > 1).then(|| cvert(t - 2));
        let qs = (s > 0).then(|| lvert(s - 1));
        let qs_minus = (s > 1).then(|| lvert(s - 2));
        // reverse densities of the vertices at and next to the connection
        cq[t - 1].1 = match qs {
            Some(qs) => ctx.pdf(qs, qs_minus, pt),
            None => match (hit_light, pt_minus) {
                (Some(k), Some(pm)) => ctx.pdf_light_origin(k, pt, pm),
                _ => 0.0,
            },
        };
        if let Some(pm) = pt_minus {
            cq[t - 2].1 = match (qs, hit_light) {
                (Some(qs), _) => ctx.pdf(pt, Some(qs), pm),
                (None, Some(k)) => ctx.pdf_light(k, pt, pm),
                (None, None) => 0.0,
            };
        }
        if let Some(qs) = qs {
            lq[s - 1].1 = ctx.pdf(pt, pt_minus, qs);
        }
        if let (Some(qs), Some(qm)) = (qs, qs_minus) {
            lq[s - 2].1 = ctx.pdf(qs, Some(pt), qm);
        }
        // the whole path from the light's end: each vertex's density as the light's side and
        // as the camera's side would sample it
        // (the light subpath's list grown into the whole path's: no third allocation)
        let mut x = lq;
        x.extend(cq.iter().rev().map(|&(fwd, rev, d)| (rev, fwd, d)));
        let delta_light = s > 0 && is_delta_light(ctx, lvert(0));
        technique_weight(&x, Technique::Connect(s), delta_light, self.eta)
    }
}

/// A way of making a path `x_0 ... x_{n-1}` (`x_0` on a light, `x_{n-1}` the lens).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Technique {
    /// The strategy with `s` light vertices (`x_0 .. x_{s-1}`) and the rest from the camera.
    Connect(usize),
    /// Vertex merging at `x_i`: the light subpath reached it and so did the camera subpath.
    Merge(usize),
}

/// The power-heuristic weight of `tech` against every technique that could make the same path,
/// from the densities `(p_light(x_i), p_camera(x_i), delta_i)` of each vertex being sampled by
/// the light's subpath and by the camera's (area measure; a delta vertex's are 0), for a path
/// whose light is a point (`delta_light`: no camera path can hit it) or not.
///
/// Connection strategy `s'` samples `x_0 .. x_{s'-1}` from the light and the rest from the
/// camera, so `p_{s'} = prod_{i < s'} p_light(x_i) prod_{i >= s'} p_camera(x_i)` and neighbouring
/// strategies differ by one factor: `p_{s'+1} / p_{s'} = p_light(x_{s'}) / p_camera(x_{s'})`,
/// running products out from the technique's own (Veach's recursive form, as pbrt writes it; a
/// delta vertex's zero densities cancel, so they count as 1 in the ratios). `s'` is possible
/// where neither end of its connection is a delta. Merging at `x_i` (Georgiev et al. 2012,
/// vertex connection and merging) samples `x_i` from both sides and accepts it within radius `r`
/// of each other, with `N` light subpaths to merge with: `p_merge(i) = p_{i+1} p_camera(x_i)
/// eta`, `eta = pi r^2 N`; possible at any vertex but the ends that is not a delta. With `eta =
/// 0` (no merging) this is BDPT's weight.
fn technique_weight(x: &[(f32, f32, bool)], tech: Technique, delta_light: bool, eta: f64) -> f32 {
    let n = x.len();
    let remap = |p: f32| if p != 0.0 { p as f64 } else { 1.0 };
    let base = match tech {
        Technique::Connect(s) => s,
        Technique::Merge(i) => i + 1,
    };
    let possible = |s: usize| !x[s].2 && if s == 0 { !delta_light } else { !x[s - 1].2 };
    // the camera's density of x_i as a merge sees it: a delta at x_{i+1} makes it a Dirac,
    // which every technique that can make the path has there too (counted as 1, as above)
    let camera_side = |i: usize| if x[i + 1].2 { 1.0 } else { x[i].1 as f64 };
    // merging at x_i, against p_{i+1}'s ratio `r`
    let merge = |i: usize, r: f64| {
        if eta > 0.0 && i >= 1 && i + 1 < n && !x[i].2 {
            let m = r * camera_side(i) * eta;
            m * m
        } else {
            0.0
        }
    };
    // the sum of the squared ratios p / p_base of the possible strategies but the base, and of
    // the merges
    let mut sum = 0.0f64;
    let mut merges = if base >= 1 { merge(base - 1, 1.0) } else { 0.0 };
    // strategies with more light vertices
    let mut ri = 1.0f64;
    for s in base + 1..n {
        ri *= remap(x[s - 1].0) / remap(x[s - 1].1);
        if possible(s) {
            sum += ri * ri;
        }
        merges += merge(s - 1, ri);
    }
    // strategies with more camera vertices
    let mut ri = 1.0f64;
    for s in (0..base).rev() {
        ri *= remap(x[s].1) / remap(x[s].0);
        if possible(s) {
            sum += ri * ri;
        }
        if s > 0 {
            merges += merge(s - 1, ri);
        }
    }
    match tech {
        Technique::Connect(_) => (1.0 / (1.0 + sum + merges)) as f32,
        Technique::Merge(i) => {
            let own = camera_side(i) * eta;
            let all = sum + if possible(base) { 1.0 } else { 0.0 } + merges;
            if all > 0.0 {
                (own * own / all).min(1.0) as f32
            } else {
                0.0
            }
        }
    }
}

/// Whether a light vertex is on a light that is a point (nothing can hit it).
fn is_delta_light(ctx: &Ctx, v: &Vertex) -> bool {
    match v.kind {
        Kind::Light(k) => matches!(ctx.light(k), Light::Point { .. } | Light::Spot { .. }),
        _ => false,
    }
}

/// The geometry term between two vertices, `|cos_a| |cos_b| / d^2` (cosines against the shading
/// normals of surfaces; 1 for a point).
fn geometry(a: &Vertex, b: &Vertex) -> f32 {
    let d = b.p - a.p;
    let d2 = d.length_squared();
    if !(d2 > 0.0) {
        return 0.0;
    }
    let w = d / d2.sqrt();
    let mut g = 1.0 / d2;
    if a.on_surface() {
        g *= w
            .dot(if a.kind == Kind::Surface { a.ns } else { a.ng })
            .abs();
    }
    if b.on_surface() {
        g *= w
            .dot(if b.kind == Kind::Surface { b.ns } else { b.ng })
            .abs();
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weights_of_every_strategy_for_a_path_sum_to_one() {
        // camera subpaths in the Cornell box that end on the light are whole paths; split each
        // every way into a light subpath (its vertices reversed, their densities swapped) and a
        // camera subpath, and the power-heuristic weights of the strategies that can make it
        // (the connection's ends not deltas) sum to one
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.toml");
        let mut scene = crate::scene::load_scene(&path).unwrap();
        (scene.settings_mut().width, scene.settings_mut().height) = (16, 16);
        let ctx = Ctx::new(&scene);
        let walker = Engine {
            max_depth: 6,
            eta: 0.0,
            strategy_weights: true,
        };
        let mut st = Stats::default();
        let mut checked = [0usize; 8];
        for i in 0..20_000u32 {
            let sample = SampleRef::new(
                crate::sampler::SamplerKind::Independent,
                7,
                i % 16,
                i / 16 % 16,
                i,
                1 << 20,
            );
            let (u, v) = sample.get2(dims::PIXEL);
            let ray = crate::render::camera_ray(
                &scene,
                &sample,
                (i % 16) as f32 + u,
                (i / 16 % 16) as f32 + v,
            );
            let camera = walker.camera_subpath(&ctx, &ray, &sample, &mut st);
            let n = camera.len();
            let last = &camera[n - 1];
            let Some(k) = ctx.light_at(last) else {
                continue;
            };
            if n < 3 || ctx.le(last) == Color::ZERO {
                continue;
            }
            // the light subpath: the path's vertices from the light end
            let mut light: Vec<Vertex> = Vec::new();
            for j in 0..n - 1 {
                let c = &camera[n - 1 - j];
                let mut y = Vertex {
                    kind: if j == 0 {
                        Kind::Light(k)
                    } else {
                        Kind::Surface
                    },
                    p: c.p,
                    ng: c.ng,
                    ns: c.ns,
                    wo: if j == 0 {
                        Vec3::ZERO
                    } else {
                        (camera[n - j].p - c.p).normalize()
                    },
                    beta: Color::ONE,
                    bsdf: if j == 0 {
                        None
                    } else {
                        let m = &scene.materials()[c.material as usize];
                        let sp = crate::material::ShadingPoint {
                            n: c.ns,
                            tex: crate::texture::TexCoord::at(crate::math::Vec2::ZERO),
                            dpdu: Vec3::X,
                            front_face: c.front,
                            unbent: None,
                        };
                        let _ = m;
                        Some(Bsdf::new(scene.materials(), c.material, &sp))
                    },
                    object: c.object,
                    material: c.material,
                    front: c.front,
                    le: c.le,
                    delta: c.delta,
                    pdf_fwd: 0.0,
                    pdf_rev: c.pdf_fwd,
                };
                y.pdf_fwd = if j == 0 {
                    ctx.pdf_light_origin(k, &y, &camera[n - 2])
                } else {
                    let prev = &light[j - 1];
                    let prev2 = (j >= 2).then(|| &light[j - 2]);
                    ctx.pdf(prev, prev2, &y)
                };
                light.push(y);
            }
            for eta in [0.0, 0.3, 30.0] {
                let bdpt = Engine {
                    max_depth: 6,
                    eta,
                    strategy_weights: true,
                };
                let mut sum = 0.0f64;
                // merging at every vertex but the ends that is not a delta (VCM)
                if eta > 0.0 {
                    for i in 1..n - 1 {
                        if !light[i].delta && !camera[n - 1 - i].delta {
                            sum +=
                                vcm::merge_weight(&ctx, &light, i + 1, &camera, n - i, eta) as f64;
                        }
                    }
                }
                for t in 1..=n {
                    let s = n - t;
                    if s == 1 && t == 1 {
                        continue;
                    }
                    // the connection's ends: a delta end makes nothing
                    if t >= 2 && s >= 1 && (camera[t - 1].delta || (s >= 2 && light[s - 1].delta)) {
                        continue;
                    }
                    if t == 1 && light[s - 1].delta {
                        continue;
                    }
                    let sampled = if t == 1 {
                        Some(&camera[0])
                    } else if s == 1 {
                        Some(&light[0])
                    } else {
                        None
                    };
                    let w = bdpt.mis_weight(
                        &ctx,
                        &light,
                        s,
                        &camera,
                        t,
                        sampled,
                        (s == 0).then_some(k),
                    );
                    sum += w as f64;
                }
                assert!(
                    (sum - 1.0).abs() < 1e-4,
                    "a path of {n} vertices, eta {eta}: the weights sum to {sum}"
                );
            }
            checked[n.min(7)] += 1;
        }
        // paths of every length were checked
        assert!(
            checked[3] > 20 && checked[4] > 20 && checked[5] > 10,
            "{checked:?}"
        );
    }

    #[test]
    fn each_strategy_has_its_place_in_the_list() {
        for d in [0, 1, 4, MAX_STRATEGY_DEPTH] {
            let list = strategies(d);
            for (k, &(s, t)) in list.iter().enumerate() {
                assert_eq!(strategy_index(s as usize, t as usize), k, "({s}, {t})");
            }
        }
        assert_eq!(strategies(MAX_STRATEGY_DEPTH).len(), 151);
    }
}
