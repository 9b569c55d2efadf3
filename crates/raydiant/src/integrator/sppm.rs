//! Stochastic progressive photon mapping (Hachisuka and Jensen 2009; pbrt-v4's `sppm`): a
//! consistent estimator of the light that reaches diffuse and glossy surfaces by way of mirrors
//! and glass, which paths from the camera find only by luck (a caustic) or not at all (a point
//! light seen through glass).
//!
//! Each pass is one sample index of every pixel (the film contract's pass). A **camera pass**
//! follows each pixel's ray through mirrors and glass to the first surface that is not a pure
//! delta (diffuse or glossy): there it adds the direct light (next-event estimation, as the path
//! tracer) and leaves a **visible point** `x` with the path's throughput `beta`, the BSDF and the
//! direction back, `wo`. A **photon pass** then traces `N` photons from the lights (chosen by
//! power, as the light tracer starts its paths), each carrying the power `beta_p` it stands for;
//! where a photon lands after at least one bounce, at `y` from direction `wi`, it adds
//! `beta_p f(x, wo, wi)` to `Phi` of every visible point within its pixel's radius `R` of `y`
//! (found in a hash grid of the visible points), and counts in `M`.
//!
//! The density estimate. The radiance leaving `x` toward `wo` by way of the photons is
//! `L(x, wo) = integral of f(x, wo, wi) dPhi(wi) / dA`: the flux arriving per unit area, through
//! the BSDF. `N` photons of power `beta_p` each (summed over all of them, the lights' power
//! times `N`) landing in the disk of area `pi R^2` about `x` estimate it as
//! `sum beta_p f / (N pi R^2)`. Progressive: after each pass the pixel keeps a fraction
//! `gamma = 2/3` of the new photons, `N_i+1 = N_i + gamma M`, and shrinks its disk so that the
//! density it has seen stays the same, `R_i+1 = R_i sqrt(N_i+1 / (N_i + M))`; the flux gathered
//! so far, `tau`, is scaled by the disk's shrinkage, `tau_i+1 = (tau_i + beta Phi) R_i+1^2 /
//! R_i^2`. The radius goes to zero and the number of photons to infinity together (Knaus and
//! Zwicker's analysis), so the bias and the noise both vanish: after `P` passes the pixel is
//! `L_direct / P + tau / (P N pi R^2)`.
//!
//! Depth: a visible point at camera vertex `c` (0 the first hit) takes the photons that land on
//! their `q`-th surface (`q >= 1`, 0-based) only where the path's bounces, `c + 1 + q`, are at
//! most `max_depth`: the same paths the path tracer's `max_depth` allows.
//!
//! Determinism: the visible points and the grid are built in pixel order, the photons' numbers
//! are a function of (seed, pass, photon), and their flux is summed in fixed point (`i64`, in
//! units of the lights' power over 2^36): integer sums do not depend on the order in which the
//! threads add them, so the image is the same bytes on any number of threads.

use super::grid::Grid;
use super::light::{trace_photon, Setup};
use super::{Stats, Vertex};
use crate::material::Bsdf;
use crate::math::{offset_ray_origin, Color, Ray, Vec3};
use crate::sampler::{dims, SampleRef};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicI64, AtomicU32, Ordering};

/// Most photons a pass (2^26: the photon index is a sample coordinate).
pub const MAX_PHOTONS: u32 = 1 << 26;

/// The fraction of a pass's photons a pixel keeps (Hachisuka and Jensen's `alpha`).
const GAMMA: f64 = 2.0 / 3.0;

/// The fixed-point unit of the flux sums, as a fraction of the lights' power.
const FLUX_SCALE: f64 = (1u64 << 36) as f64;

/// A seed offset for the photons' numbers, apart from the camera samples'.
const PHOTON_STREAM: u64 = 0x5050_4d5f_5048_4f54;

/// Stochastic progressive photon mapping: `spp` passes of `photons` photons each.
pub struct Sppm {
    /// The most bounces of a path, as the path tracer counts them.
    pub max_depth: u32,
    /// Photons traced each pass.
    pub photons: u32,
    /// Every pixel's radius before the first pass (scene units).
    pub initial_radius: f32,
}

/// Where a camera path stopped: the first surface with a part that is not a delta.
struct VisiblePoint {
    p: Vec3,
    wo: Vec3,
    bsdf: Bsdf,
    beta: Color,
    /// The camera vertex it is (0: the first hit).
    depth: u32,
}

/// One pixel's state across passes.
struct Pixel {
    /// The direct light summed over passes (and light seen through mirrors and glass).
    ld: [f64; 3],
    radius: f32,
    /// The photons kept so far.
    n: f64,
    /// The flux gathered so far, scaled as the disk shrank.
    tau: [f64; 3],
    vp: Option<VisiblePoint>,
}

impl Sppm {
    /// The pixels of `crop`, `[x0, y0, x1, y1)`, on a film of the whole image (each pixel its
    /// value, with a weight of 1), which merges with the other crops' into the whole render's.
    /// `spp` passes; every pass traces all its photons (they land anywhere): a crop differs
    /// from the whole only in the camera paths it traces. And the rays traced (photons among
    /// the secondary rays).
    pub fn render_crop(
        &self,
        scene: &Scene,
        crop: [u32; 4],
        threads: Option<usize>,
        progress: Option<crate::render::Progress>,
        stop: Option<&(dyn Fn(u32) -> bool + Sync)>,
    ) -> Result<(crate::film::Film, Stats, u32), crate::Error> {
        let s = scene.settings();
        crate::film::Part {
            crop,
            samples: 0..s.spp,
        }
        .check(s.width, s.height, s.spp)?;
        super::light::check_light_paths(scene, "photon mapping", false)?;
        if self.photons == 0 || self.photons > MAX_PHOTONS {
            return Err(crate::Error::Options(format!(
                "photons {} is out of range: from 1 to {MAX_PHOTONS} a pass",
                self.photons
            )));
        }
        if !(self.initial_radius > 0.0 && self.initial_radius.is_finite()) {
            return Err(crate::Error::Options(format!(
                "photon radius {} is out of range: above 0",
                self.initial_radius
            )));
        }
        let run = || self.passes(scene, crop, progress, stop);
        crate::render::on_threads(threads, run)?
    }

    fn passes(
        &self,
        scene: &Scene,
        [x0, y0, x1, y1]: [u32; 4],
        progress: Option<crate::render::Progress>,
        stop: Option<&(dyn Fn(u32) -> bool + Sync)>,
    ) -> Result<(crate::film::Film, Stats, u32), crate::Error> {
        let s = scene.settings();
        let (w, h) = (s.width as usize, s.height as usize);
        let mut pixels: Vec<Pixel> = Vec::new();
        pixels.try_reserve_exact(w * h).map_err(|_| {
            crate::Error::Options(format!(
                "resolution {w}x{h}: not enough memory for photon mapping's pixels"
            ))
        })?;
        pixels.extend((0..w * h).map(|_| Pixel {
            ld: [0.0; 3],
            radius: self.initial_radius,
            n: 0.0,
            tau: [0.0; 3],
            vp: None,
        }));
        let phi: Vec<[AtomicI64; 3]> = (0..w * h).map(|_| Default::default()).collect();
        let m: Vec<AtomicU32> = (0..w * h).map(|_| AtomicU32::new(0)).collect();
        let setup = Setup::new(scene);
        let unit = setup.total_power.max(f32::MIN_POSITIVE) as f64 / FLUX_SCALE;
        let mut stats = Stats::default();
        let mut passes = 0;
        for pass in 0..s.spp {
            if pass > 0 && stop.is_some_and(|f| f(pass)) {
                break;
            }
            passes = pass + 1;
            // the camera pass: each pixel's visible point and direct light
            let st = pixels
                .par_chunks_mut(w)
                .enumerate()
                .map(|(y, row)| {
                    let mut st = Stats::default();
                    if !(y0..y1).contains(&(y as u32)) {
                        return st;
                    }
                    for (x, px) in row
                        .iter_mut()
                        .enumerate()
                        .take(x1 as usize)
                        .skip(x0 as usize)
                    {
                        self.camera_path(scene, x as u32, y as u32, pass, px, &mut st);
                    }
                    st
                })
                .reduce(Stats::default, |mut a, b| {
                    a.add(&b);
                    a
                });
            stats.add(&st);
            // the photon pass
            if let Some(grid) = Grid::new(pixels.len(), |i| {
                pixels[i].vp.as_ref().map(|vp| (vp.p, pixels[i].radius))
            }) {
                let st = (0..self.photons)
                    .into_par_iter()
                    .with_min_len(256)
                    .map(|j| {
                        let mut st = Stats::default();
                        self.photon(
                            scene, &setup, &grid, &pixels, &phi, &m, unit, pass, j, &mut st,
                        );
                        st
                    })
                    .reduce(Stats::default, |mut a, b| {
                        a.add(&b);
                        a
                    });
                stats.add(&st);
            }
            // each pixel's progressive update
            pixels.par_iter_mut().enumerate().for_each(|(i, px)| {
                let mi = m[i].swap(0, Ordering::Relaxed) as f64;
                let flux = phi[i]
                    .each_ref()
                    .map(|a| a.swap(0, Ordering::Relaxed) as f64 * unit);
                if mi > 0.0 {
                    if let Some(vp) = &px.vp {
                        let n_new = px.n + GAMMA * mi;
                        let r_new = px.radius as f64 * (n_new / (px.n + mi)).sqrt();
                        let shrink = (r_new * r_new) / (px.radius as f64 * px.radius as f64);
                        let beta = vp.beta.to_array();
                        for k in 0..3 {
                            px.tau[k] = (px.tau[k] + beta[k] as f64 * flux[k]) * shrink;
                        }
                        px.n = n_new;
                        px.radius = r_new as f32;
                    }
                }
                px.vp = None;
            });
            if let Some(p) = progress {
                p(pass as usize + 1, s.spp as usize);
            }
        }
        let np = passes as f64 * self.photons as f64;
        let mut film = crate::film::Film::new(s.width, s.height)?;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = (y * s.width + x) as usize;
                let px = &pixels[i];
                let r2 = px.radius as f64 * px.radius as f64;
                let c: [f32; 3] = std::array::from_fn(|k| {
                    let v = px.ld[k] / passes as f64 + px.tau[k] / (np * std::f64::consts::PI * r2);
                    if v > 0.0 && v.is_finite() {
                        v as f32
                    } else {
                        0.0
                    }
                });
                film.add(i, crate::film::weighted(c, 1.0));
            }
        }
        Ok((film, stats, passes))
    }

    /// Pass `pass`'s camera path of pixel `(x, y)`: its direct light and visible point.
    fn camera_path(
        &self,
        scene: &Scene,
        x: u32,
        y: u32,
        pass: u32,
        px: &mut Pixel,
        st: &mut Stats,
    ) {
        let s = scene.settings();
        let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
        sample.set_index(pass);
        // a box filter: the sample anywhere in its pixel
        let (u, v) = if s.spp == 1 {
            (0.5, 0.5)
        } else {
            sample.get2(dims::PIXEL)
        };
        let mut ray = crate::render::camera_ray(scene, &sample, x as f32 + u, y as f32 + v);
        st.camera_rays += 1;
        let lights = scene.light_power();
        let mut beta = Color::ONE;
        let mut l = Color::ZERO;
        let dim = |depth: u32, k: u32| dims::PATH.at(depth, k);
        for depth in 0..=self.max_depth {
            let Some(hit) = scene.intersect(&ray, ray.t_max) else {
                // the sky, seen directly or through mirrors and glass
                l += beta * scene.background().eval(ray.d);
                break;
            };
            let mt = &scene.materials()[hit.material as usize];
            // emission seen directly or through mirrors and glass: an area light on its
            // front (both sides if two-sided), other glowing surfaces on both
            if mt.emission != Color::ZERO && lights.emits_toward(hit.object, hit.front_face) {
                l += beta * mt.emitted(&hit.tex());
            }
            if depth == self.max_depth {
                break;
            }
            let (sp, ng) = super::shading_point(mt, &hit, -ray.d);
            let bsdf = Bsdf::new(scene.materials(), hit.material, &sp);
            let wo = -ray.d;
            if bsdf.has_smooth_part() {
                let vx = Vertex {
                    p: hit.p,
                    n: sp.n,
                    ng,
                    wo,
                    bsdf: &bsdf,
                    time: ray.time,
                };
                // the direct light, all of it (the path stops here: no BSDF ray to weigh against)
                let drawn = lights.draw(
                    scene,
                    || sample.get1(dim(depth, 0)),
                    sample.get2(dim(depth, 1)),
                );
                vx.add_direct(scene, drawn, false, beta, &mut l, st);
                px.vp = Some(VisiblePoint {
                    p: hit.p,
                    wo,
                    bsdf,
                    beta,
                    depth,
                });
                break;
            }
            // a mirror or glass: follow it
            let u_lobe = sample.get1(dim(depth, 2));
            let Some(bs) = bsdf.sample(wo, u_lobe, sample.get2(dim(depth, 3))) else {
                break;
            };
            beta *= bs.weight;
            if beta == Color::ZERO || !beta.is_finite() {
                break;
            }
            st.secondary_rays += 1;
            ray = Ray::new(offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
        }
        if l.is_finite() {
            for (a, v) in px.ld.iter_mut().zip(l.to_array()) {
                *a += v.max(0.0) as f64;
            }
        } else {
            st.bad_samples += 1;
        }
    }

    /// Pass `pass`'s photon `j`: traced from a light, its flux added to the visible points near
    /// where it lands after its first bounce.
    #[allow(clippy::too_many_arguments)]
    fn photon(
        &self,
        scene: &Scene,
        setup: &Setup,
        grid: &Grid,
        pixels: &[Pixel],
        phi: &[[AtomicI64; 3]],
        m: &[AtomicU32],
        unit: f64,
        pass: u32,
        j: u32,
        st: &mut Stats,
    ) {
        let s = scene.settings();
        let cam = scene.camera();
        let moving = cam.shutter[1] > cam.shutter[0];
        let stream = (s.seed ^ PHOTON_STREAM, pass, j);
        trace_photon(
            scene,
            setup,
            stream,
            self.max_depth,
            moving,
            1.0,
            st,
            |at, st| {
                if at.q == 0 {
                    return true; // the direct light, which the visible points sampled
                }
                let p = at.hit.p;
                for &i in grid.near(p) {
                    let px = &pixels[i as usize];
                    let Some(vp) = &px.vp else { continue };
                    if vp.depth + 1 + at.q > self.max_depth
                        || (vp.p - p).length_squared() > px.radius * px.radius
                    {
                        continue;
                    }
                    let f = (at.beta * vp.bsdf.eval(vp.wo, at.wi)).to_array();
                    if !f.iter().all(|v| v.is_finite()) {
                        st.bad_samples += 1;
                        continue;
                    }
                    for k in 0..3 {
                        let v = (f[k] as f64 / unit).round() as i64;
                        phi[i as usize][k].fetch_add(v, Ordering::Relaxed);
                    }
                    m[i as usize].fetch_add(1, Ordering::Relaxed);
                }
                true
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::uniform;

    #[test]
    fn the_photons_carry_the_lights_power() {
        // a one-sided quad light of area 2 and radiance (1, 2, 3) (power pi A L) and a point
        // light of intensity 0.5 (power 4 pi I): the mean photon's power is their sum, per channel
        let src = r#"
            [camera]
            position = [0, 0, -5]
            look_at = [0, 0, 0]
            fov = 40
            [material.glow]
            emission = [1, 2, 3]
            [[quad]]
            name = "lamp"
            corner = [0, 1, 0]
            edge_u = [2, 0, 0]
            edge_v = [0, 0, 1]
            material = "glow"
            [[area_light]]
            object = "lamp"
            [[point_light]]
            position = [0, 3, 0]
            intensity = 0.5
        "#;
        let scene = crate::scene::parse_scene(src, std::path::Path::new("power.toml")).unwrap();
        let setup = Setup::new(&scene);
        let n = 200_000u32;
        let mut sum = [0.0f64; 3];
        for j in 0..n {
            let u = |d| uniform(3, j, 0, 0, d);
            if let Some(ps) = setup.start(&scene, u(0), (u(1), u(2)), (u(3), u(4)), 0.0) {
                for (a, v) in sum.iter_mut().zip(ps.beta.to_array()) {
                    *a += v as f64 / n as f64;
                }
            }
        }
        let pi = std::f64::consts::PI;
        for (k, l) in [1.0, 2.0, 3.0].into_iter().enumerate() {
            let want = pi * 2.0 * l + 4.0 * pi * 0.5;
            assert!(
                (sum[k] / want - 1.0).abs() < 0.01,
                "channel {k}: {} vs {want}",
                sum[k]
            );
        }
    }
}
