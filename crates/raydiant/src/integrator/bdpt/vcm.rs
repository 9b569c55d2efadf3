//! Vertex connection and merging (Georgiev, Křivánek, Davidovič and Slusallek 2012; Hachisuka,
//! Pantaleoni and Jensen's unified path sampling, the same year): bidirectional path tracing
//! whose strategies also include **merging**, photon mapping's density estimate read as a way of
//! sampling a path, all of them weighted by multiple importance sampling together.
//!
//! Why. A connection joins a light vertex to a camera vertex through a shadow ray, which needs
//! both ends to scatter over a spread of directions. A caustic seen in a mirror or through
//! water is a path light -> specular -> diffuse -> specular -> eye: the diffuse vertex's
//! neighbours are both smooth, so no connection makes it, and only a camera path that happens
//! to hit the light does (rare, huge samples: BDPT's noise in Bitterli's water caustic). Merging
//! makes it: the light subpath reaches the diffuse vertex `y` through the water, the camera
//! subpath reaches a point `z` near it, and if `|y - z| < r` the two are taken for one vertex.
//!
//! Its estimate and density. Each pass traces `N` light subpaths, one a pixel, and keeps their
//! vertices in a hash grid; a camera vertex `z` takes every light vertex `y` within `r`, the
//! light vertex's throughput `beta_y` carried through `z`'s BSDF: `beta_z f(z, wo, wi_y) beta_y /
//! (pi r^2 N)` (photon mapping's `Phi / (pi r^2)`, averaged over the `N` subpaths). As a way of
//! sampling the path it samples the merged vertex twice, from each side, and accepts with the
//! disk's area: its density is the connection's times `p_camera(x_i) pi r^2 N`, which is what
//! `technique_weight` puts beside the connections (`eta = pi r^2 N`). The power
//! heuristic then gives merging the paths it samples best (caustics, light through glass) and
//! connections the rest (direct and diffuse light, where merging only blurs).
//!
//! Consistent: pass `i` (from 1) merges within `r_i = r_1 i^((alpha - 1) / 2)`, `alpha = 3/4`
//! (Georgiev et al.'s choice): the bias (the blur of the disk) goes to zero and the merged
//! light's noise with it. Each pass is one sample index of every pixel (the film contract): the
//! light subpaths of a pass, their splats onto the camera, then every pixel's camera subpath,
//! its connections to its own pixel's light subpath and its merges with all of them. The grid is
//! built in pixel order and each pixel's passes sum in order, so the image is the same bytes on
//! any number of threads.
//!
//! Memory: a pass keeps every light subpath's vertices (a few hundred bytes each, up to
//! `max_depth` a subpath, one subpath a pixel).

use super::{check, is_delta_light, technique_weight, Ctx, Engine, Joins, Kind, Technique, Vertex};
use crate::film::{Film, Part, SplatFilm};
use crate::integrator::grid::Grid;
use crate::integrator::Stats;
use crate::material::TransportMode;
use crate::math::{Color, Vec3};
use crate::sampler::SampleRef;
use crate::scene::Scene;
use rayon::prelude::*;

/// Vertex connection and merging: `spp` passes, each a light subpath and a camera sample of
/// every pixel, connected as BDPT connects them and merged within a radius that shrinks from
/// pass to pass.
pub struct Vcm {
    /// The most bounces of a path, as the path tracer counts them.
    pub max_depth: u32,
    /// The merging radius of the first pass (scene units).
    pub initial_radius: f32,
}

/// The rate at which the radius shrinks: `r_i = r_1 i^((ALPHA - 1) / 2)`.
const ALPHA: f64 = 0.75;

/// Light vertices merged with a camera vertex lie on a surface facing within this cosine of
/// its own.
const MIN_NORMAL_COSINE: f32 = 0.9;

/// A light subpath's vertex that merging can take: (subpath, vertex).
type LightPoint = (u32, u32);

impl Vcm {
    /// One part of the render: the passes `part.samples`, and in each the camera subpaths of
    /// the pixels in `part.crop` and the joins to the camera of their light subpaths. Merging
    /// draws on every pixel's light subpath, so each part traces all of them.
    pub fn render_part(
        &self,
        scene: &Scene,
        part: &Part,
        threads: Option<usize>,
        progress: Option<crate::render::Progress>,
    ) -> Result<(Film, Stats), crate::Error> {
        let s = scene.settings();
        part.check(s.width, s.height, s.spp)?;
        check(scene, "vcm")?;
        if !(self.initial_radius > 0.0 && self.initial_radius.is_finite()) {
            return Err(crate::Error::Options(format!(
                "vcm's merging radius {} is out of range: above 0",
                self.initial_radius
            )));
        }
        let ctx = Ctx::new(scene);
        crate::render::on_threads(threads, || self.passes(&ctx, part, progress))?
    }

    /// The first pass's radius for a scene whose bounding sphere has radius `bound`, rendered
    /// with `n` light subpaths a pass: `bound sqrt(4 / (pi n))`, the radius within which `n`
    /// vertices spread over surfaces the size of the scene put about one (merging is for the
    /// light that connections cannot carry; a wider disk only blurs the rest and costs time).
    pub fn default_radius(bound: f32, n: u64) -> f32 {
        bound * (4.0 / (std::f32::consts::PI * n.max(1) as f32)).sqrt()
    }

    /// The radius of pass `pass` (from 0).
    pub fn radius(&self, pass: u32) -> f64 {
        self.initial_radius as f64 * ((pass + 1) as f64).powf((ALPHA - 1.0) / 2.0)
    }

    fn passes(
        &self,
        ctx: &Ctx,
        part: &Part,
        progress: Option<crate::render::Progress>,
    ) -> Result<(Film, Stats), crate::Error> {
        let set = ctx.scene.settings();
        let (w, h) = (set.width, set.height);
        let [x0, y0, x1, y1] = part.crop;
        let pixels = w as usize * h as usize;
        // per pixel: the filter-weighted sums of its samples' light and of their weights
        let mut film = Film::new(w, h)?;
        let mut splats = SplatFilm::new(w, h)?;
        let mut stats = Stats::default();
        for pass in part.samples.clone() {
            let r = self.radius(pass);
            let engine = Engine {
                max_depth: self.max_depth,
                eta: std::f64::consts::PI * r * r * pixels as f64,
                strategy_weights: true,
            };
            let sample_of = |x: u32, y: u32| {
                let mut sample = SampleRef::new(set.sampler, set.seed, x, y, 0, set.spp);
                sample.set_index(pass);
                sample
            };
            // the light subpaths, one a pixel, and their joins to the camera
            type LightRow = (Vec<Vec<Vertex>>, super::Splats, Stats);
            let rows: Vec<LightRow> = (0..h)
                .into_par_iter()
                .map(|y| {
                    let mut st = Stats::default();
                    let mut film = Vec::new();
                    let paths = (0..w)
                        .map(|x| {
                            let sample = sample_of(x, y);
                            let (ray, _) = ctx.camera_ray(x, y, &sample);
                            let light = engine.light_subpath(ctx, &sample, ray.time, &mut st);
                            // (a light subpath joins the camera in its own pixel's part)
                            if !(x0..x1).contains(&x) || !(y0..y1).contains(&y) {
                                return light;
                            }
                            let lens = [Vertex::endpoint(
                                Kind::Camera,
                                ctx.cam.ray_start(&ray),
                                Vec3::ZERO,
                                Color::ONE,
                                1.0,
                            )];
                            let none: &mut [[f64; 3]] = &mut [];
                            engine.join(
                                ctx,
                                &light,
                                &lens,
                                Joins::Camera,
                                &sample,
                                ray.time,
                                (&mut film, none, 1.0),
                                &mut st,
                            );
                            light
                        })
                        .collect();
                    (paths, film, st)
                })
                .collect();
            let mut paths: Vec<Vec<Vertex>> = Vec::with_capacity(pixels);
            for (row, film, st) in rows {
                paths.extend(row);
                for (k, _, c, _) in film {
                    splats.add(k as usize, c);
                }
                stats.add(&st);
            }
            // the vertices merging can take: on a surface with a part that is not a delta
            let points: Vec<LightPoint> = paths
                .iter()
                .enumerate()
                .flat_map(|(j, p)| {
                    (1..p.len())
                        .filter(|&i| p[i].connectible())
                        .map(move |i| (j as u32, i as u32))
                })
                .collect();
            let grid = Grid::new(points.len(), |k| {
                let (j, i) = points[k];
                Some((paths[j as usize][i as usize].p, r as f32))
            });
            // the light vertices' places in the grid's order, each with its entry in `points`
            let near: Vec<(Vec3, u32)> = grid.as_ref().map_or(Vec::new(), |g| {
                g.items()
                    .iter()
                    .map(|&k| {
                        let (j, i) = points[k as usize];
                        (paths[j as usize][i as usize].p, k)
                    })
                    .collect()
            });
            let merging = Merging {
                engine: &engine,
                grid: grid.as_ref(),
                near: &near,
                points: &points,
                paths: &paths,
                r2: r * r,
            };
            // every pixel's camera subpath: its connections and its merges
            let rows: Vec<(Vec<[crate::film::Fixed; 4]>, Stats)> = (y0..y1)
                .into_par_iter()
                .map(|y| {
                    let mut st = Stats::default();
                    let mut film = Vec::new();
                    let row = (x0..x1)
                        .map(|x| {
                            let sample = sample_of(x, y);
                            let (ray, wt) = ctx.camera_ray(x, y, &sample);
                            st.camera_rays += 1;
                            let camera = engine.camera_subpath(ctx, &ray, &sample, &mut st);
                            let light = &paths[(y * w + x) as usize];
                            let none: &mut [[f64; 3]] = &mut [];
                            let mut c = engine.join(
                                ctx,
                                light,
                                &camera,
                                Joins::Pixel,
                                &sample,
                                ray.time,
                                (&mut film, none, wt),
                                &mut st,
                            );
                            c += merging.merge(ctx, &camera);
                            if !c.is_finite() {
                                st.bad_samples += 1;
                                return crate::film::weighted([0.0; 3], wt);
                            }
                            crate::film::weighted(c.max(Color::ZERO).to_array(), wt)
                        })
                        .collect();
                    (row, st)
                })
                .collect();
            for (y, (row, st)) in (y0..y1).zip(rows) {
                for (i, v) in row.into_iter().enumerate() {
                    film.add((y * w + x0) as usize + i, v);
                }
                stats.add(&st);
            }
            if let Some(p) = progress {
                p((pass - part.samples.start) as usize + 1, part.samples.len());
            }
        }
        film.splats_mut()?.merge(&splats)?;
        Ok((film, stats))
    }
}

/// A pass's light vertices, for merging.
struct Merging<'a> {
    engine: &'a Engine,
    grid: Option<&'a Grid>,
    /// The light vertices' places, in the grid's order.
    near: &'a [(Vec3, u32)],
    points: &'a [LightPoint],
    paths: &'a [Vec<Vertex>],
    /// The radius squared.
    r2: f64,
}

impl Merging<'_> {
    /// The light that merging adds at the camera subpath's vertices: each light vertex `y`
    /// within the radius of a camera vertex `z`, `beta_z f(z, wo, wi_y) beta_y / eta`, weighted.
    fn merge(&self, ctx: &Ctx, camera: &[Vertex]) -> Color {
        let Some(grid) = self.grid else {
            return Color::ZERO;
        };
        let max = self.engine.max_depth as usize;
        let eta = self.engine.eta;
        let mut l = Color::ZERO;
        // a merge of s light and t camera vertices makes a path of s + t - 1 (s, t >= 2), of
        // s + t - 3 bounces
        for t in 2..=camera.len().min(max + 1) {
            let z = &camera[t - 1];
            if !z.connectible() {
                continue;
            }
            let Some(bsdf) = &z.bsdf else {
                continue;
            };
            for &(p, k) in &self.near[grid.near_range(z.p)] {
                if ((p - z.p).length_squared() as f64) > self.r2 {
                    continue;
                }
                let (j, i) = self.points[k as usize];
                let s = i as usize + 1;
                if s + t > max + 3 {
                    continue;
                }
                let path = &self.paths[j as usize];
                let y = &path[i as usize];
                // on the same surface (not a wall meeting this one at a corner)
                if y.ng.dot(z.ng).abs() < MIN_NORMAL_COSINE {
                    continue;
                }
                let f = bsdf.eval_mode(z.wo, y.wo, TransportMode::Radiance);
                let c = z.beta * f * y.beta;
                if c == Color::ZERO {
                    continue;
                }
                let w = merge_weight(ctx, path, s, camera, t, eta);
                l += c * (w as f64 / eta) as f32;
            }
        }
        l
    }
}

/// The weight of merging the light subpath's vertex `s - 1` with the camera subpath's vertex
/// `t - 1`: the path `y_0 .. y_{s-2}, z_{t-1}, z_{t-2} .. z_0`, its densities as each vertex's
/// subpath sampled it, and the other side's recomputed at the merged vertex's neighbours (the
/// camera's BSDF at `z` turning toward `y_{s-2}`, and the light arriving from `y_{s-2}` turning
/// toward `z_{t-2}`).
pub(super) fn merge_weight(
    ctx: &Ctx,
    light: &[Vertex],
    s: usize,
    camera: &[Vertex],
    t: usize,
    eta: f64,
) -> f32 {
    let (y, z) = (&light[s - 1], &camera[t - 1]);
    let mut x: Vec<(f32, f32, bool)> = Vec::with_capacity(s + t - 1);
    x.extend(
        light[..s - 1]
            .iter()
            .map(|v| (v.pdf_fwd, v.pdf_rev, v.delta)),
    );
    x[s - 2].1 = ctx.pdf(z, Some(&camera[t - 2]), &light[s - 2]);
    x.push((y.pdf_fwd, z.pdf_fwd, false));
    x.extend(
        camera[..t - 1]
            .iter()
            .rev()
            .map(|v| (v.pdf_rev, v.pdf_fwd, v.delta)),
    );
    x[s].0 = ctx.pdf(z, Some(&light[s - 2]), &camera[t - 2]);
    technique_weight(
        &x,
        Technique::Merge(s - 1),
        is_delta_light(ctx, &light[0]),
        eta,
    )
}
