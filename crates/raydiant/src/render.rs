//! Rendering: the image is cut into tiles that are rendered in parallel on rayon's threads. Each
//! pixel is a pure function of the scene and its coordinates, so the result does not depend on the
//! number of threads or the order in which tiles finish.

use crate::error::Error;
use crate::film::FilterSampler;
use crate::image_io::Image;
use crate::integrator::{Integrator, Path, Stats, Whitted};
use crate::math::Color;
use crate::sampler::SampleRef;
use crate::scene::{IntegratorKind, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Largest image, in pixels, that raydiant agrees to render (2^27: 16384 x 8192).
pub const MAX_PIXELS: u64 = 1 << 27;

/// How to run a render (what to render is in the scene).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Side of the square tiles, in pixels.
    pub tile_size: u32,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            threads: None,
            tile_size: 16,
        }
    }
}

/// Called after each tile with (tiles done, tiles in all), from any thread.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// A finished render.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub image: Image,
    pub stats: Stats,
    /// Wall-clock seconds spent rendering.
    pub seconds: f64,
}

/// Renders `scene` with its own settings (resolution, samples, seed, depth).
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: Option<Progress>,
) -> Result<Rendered, Error> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    if w == 0 || h == 0 || w as u64 * h as u64 > MAX_PIXELS {
        return Err(Error::Options(format!(
            "resolution {w}x{h} is out of range: each side must be at least 1 and the image at most {MAX_PIXELS} pixels"
        )));
    }
    if s.spp == 0 {
        return Err(Error::Options("spp must be at least 1".into()));
    }
    if options.tile_size == 0 {
        return Err(Error::Options("tile size must be at least 1".into()));
    }
    let mut pixels: Vec<[f32; 3]> = Vec::new();
    pixels
        .try_reserve_exact(w as usize * h as usize)
        .map_err(|_| {
            Error::Options(format!(
                "resolution {w}x{h}: not enough memory for the image"
            ))
        })?;
    pixels.resize(w as usize * h as usize, [0.0; 3]);

    let whitted = Whitted {
        max_depth: s.max_depth,
    };
    let path = Path {
        max_depth: s.max_depth,
    };
    let integrator: &dyn Integrator = match s.integrator {
        IntegratorKind::Whitted => &whitted,
        IntegratorKind::Path => &path,
    };
    let filter = s.filter.sampler();
    let ts = options.tile_size;
    let tiles_x = w.div_ceil(ts);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(ts))
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx * ts, ty * ts)))
        .collect();
    let total = tiles.len();
    let done = AtomicUsize::new(0);
    let start = Instant::now();

    let work = || {
        tiles
            .par_iter()
            .map(|&(x0, y0)| {
                let tile = render_tile(scene, integrator, &filter, x0, y0, ts);
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(p) = progress {
                    p(n, total);
                }
                ((x0, y0), tile)
            })
            .collect::<Vec<_>>()
    };
    let results = match options.threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Options(format!("cannot start {n} threads: {e}")))?
            .install(work),
    };

    let mut stats = Stats::default();
    for ((x0, y0), (tile, tile_stats)) in results {
        stats.add(&tile_stats);
        let tw = ts.min(w - x0);
        for (j, row) in tile.chunks(tw as usize).enumerate() {
            let y = y0 as usize + j;
            let at = y * w as usize + x0 as usize;
            pixels[at..at + row.len()].copy_from_slice(row);
        }
    }
    Ok(Rendered {
        image: Image {
            width: w,
            height: h,
            pixels,
        },
        stats,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The pixels of one tile, row by row, and the rays it took. Each pixel is the filter-weighted
/// mean of its samples; one sample per pixel goes through the pixel's centre.
fn render_tile(
    scene: &Scene,
    integrator: &dyn Integrator,
    filter: &FilterSampler,
    x0: u32,
    y0: u32,
    ts: u32,
) -> (Vec<[f32; 3]>, Stats) {
    let s = &scene.settings;
    let (x1, y1) = ((x0 + ts).min(s.width), (y0 + ts).min(s.height));
    let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    let mut stats = Stats::default();
    for y in y0..y1 {
        for x in x0..x1 {
            let mut sum = Color::ZERO;
            let mut weight = 0.0f32;
            // the pixel's hash once; each sample differs only in its index
            let pixel = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
            for i in 0..s.spp {
                let sample = pixel.with_index(i);
                let (dx, dy, w) = if s.spp == 1 {
                    (0.0, 0.0, 1.0)
                } else {
                    let (u, v) = sample.get2(0);
                    filter.sample(u, v)
                };
                // lens and time samples only when the camera has a lens and an open shutter
                let cam = &scene.camera;
                let lens = if cam.lens_radius > 0.0 {
                    sample.get2(1)
                } else {
                    (0.5, 0.5)
                };
                let time = if cam.shutter[1] > cam.shutter[0] {
                    sample.get1(2)
                } else {
                    0.0
                };
                let ray = cam.generate_ray(
                    s.width,
                    s.height,
                    x as f32 + 0.5 + dx,
                    y as f32 + 0.5 + dy,
                    lens,
                    time,
                );
                let c = integrator.li(scene, &ray, &sample, &mut stats);
                // NaN and infinity never reach a pixel: such a sample is counted and dropped
                if c.is_finite() {
                    sum += c * w;
                    weight += w;
                } else {
                    stats.bad_samples += 1;
                }
            }
            let c = if weight != 0.0 {
                sum / weight
            } else {
                Color::ZERO
            };
            out.push([c.x, c.y, c.z]);
        }
    }
    (out, stats)
}
