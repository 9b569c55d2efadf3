//! Rendering: the image is cut into tiles that are rendered in parallel on rayon's threads. Each
//! pixel is a pure function of the scene and its coordinates, so the result does not depend on the
//! number of threads or the order in which tiles finish.

use crate::error::Error;
use crate::film::{Film, FilterMode, FilterSampler, Moments, Part};
use crate::image_io::Image;
use crate::integrator::{Integrator, PathTracer, Stats, Whitted};
use crate::math::Color;
use crate::sampler::SampleRef;
use crate::scene::{IntegratorKind, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Largest image, in pixels, that raydiant agrees to render (2^27: 16384 x 8192).
pub const MAX_PIXELS: u64 = 1 << 27;

/// Most samples per pixel (2^24): a stratified sampler's `k x k` cells stay within `u32`, and
/// the largest render at this count already takes days.
pub const MAX_SPP: u32 = 1 << 24;

/// Deepest path or ray tree (segments from the camera). Paths deeper than this carry nothing a
/// picture shows, and a bound keeps a mirror box from tracing for ever.
pub const MAX_DEPTH: u32 = 1024;

/// Widest pixel filter, in pixels of radius: a wider one blurs more than any image wants, and its
/// splatting border grows with the square of the radius.
pub const MAX_FILTER_RADIUS: f32 = 16.0;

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
    /// The image, linear RGB.
    pub image: Image,
    /// Rays traced, by kind, and samples dropped.
    pub stats: Stats,
    /// Wall-clock seconds spent rendering.
    pub seconds: f64,
    /// BDPT with `strategy_images`: each strategy `(s, t)`'s weighted contribution, as its own
    /// image (they sum to `image`), or with `strategy_weights = false` its own unweighted
    /// estimate; empty otherwise.
    pub strategies: Vec<((u32, u32), Image)>,
    /// The AOVs the settings ask for ([`crate::aov`]), in their order.
    pub aovs: Vec<crate::aov::AovImage>,
}

/// The AOVs `scene`'s settings ask for, of a render whose film is `film`, in their order.
pub fn aovs_of(
    scene: &Scene,
    options: &RenderOptions,
    film: &Film,
) -> Result<Vec<crate::aov::AovImage>, Error> {
    let asked = &scene.settings.aovs;
    let mut all = crate::aov::render_aovs(scene, options.threads, asked)?;
    all.extend(crate::aov::moment_aovs(film, asked)?);
    Ok(asked
        .iter()
        .filter_map(|a| all.iter().find(|i| i.aov == *a).cloned())
        .collect())
}

/// The image of `film`, which holds `passes` passes of `scene`: [`Film::image`], or for an
/// adaptive render whose samples were splatted, [`Film::adaptive_image`] (the pixels that
/// stopped early weighed as though they had taken every pass).
pub fn image_of(scene: &Scene, film: &Film, passes: u32) -> Vec<[f32; 3]> {
    match adaptive_filter(&scene.settings) {
        Some(f) => film.adaptive_image(passes, &f),
        None => film.image(passes),
    }
}

/// [`image_of`] on `threads` threads (every core for `None`), as the render itself ran.
pub fn image_on(
    scene: &Scene,
    film: &Film,
    passes: u32,
    threads: Option<usize>,
) -> Result<Vec<[f32; 3]>, Error> {
    on_threads(threads, || image_of(scene, film, passes))
}

/// The filter of an adaptive render whose samples are splatted (its image is
/// [`Film::adaptive_image`]'s); `None` for every other render.
pub fn adaptive_filter(s: &crate::scene::RenderSettings) -> Option<crate::film::Filter> {
    (s.adaptive > 0.0 && s.filter_mode == FilterMode::Splat && s.spp > 1).then(|| s.filter.clone())
}

/// Passes between adaptive sampling's checks.
pub const ADAPTIVE_STEP: u32 = 16;

/// The samples every pixel takes before adaptive sampling's first check, unless the settings
/// say otherwise (`adaptive_min`): the first check comes on the first multiple of
/// [`ADAPTIVE_STEP`] from there. A variance from fewer samples misses what they have not yet
/// seen: on `materials.toml`, with 16, the pixels of the sun's small reflection in a smooth
/// sphere, whose 16 samples all missed it, stopped at a 50th of their value, and the image's
/// RMSE was 5x that of 64.
pub const ADAPTIVE_MIN: u32 = 64;

/// True where the settings need each pixel's sample moments ([`crate::film::Moments`]):
/// adaptive sampling, or the variance or samples AOVs.
pub fn keeps_moments(s: &crate::scene::RenderSettings) -> bool {
    s.adaptive > 0.0 || s.aovs.iter().any(|a| a.from_moments())
}

/// Renders `scene` with its own settings (resolution, samples, seed, depth).
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: Option<Progress>,
) -> Result<Rendered, Error> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let start = Instant::now();
    let whole = Part::whole(w, h, s.spp);
    let (film, stats, strategies) = if s.adaptive > 0.0 {
        // (adaptive sampling decides between rounds of passes)
        let r = render_rounds(
            scene,
            options,
            &whole,
            None,
            &mut Rounds::default(),
            progress,
        )?;
        (r.film, r.stats, Vec::new())
    } else {
        let (film, stats, strategies, _) =
            render_film(scene, options, &whole, progress, &mut None, None, None)?;
        (film, stats, strategies)
    };
    let aovs = aovs_of(scene, options, &film)?;
    Ok(Rendered {
        image: Image {
            width: w,
            height: h,
            pixels: image_on(scene, &film, s.spp, options.threads)?,
        },
        stats,
        seconds: start.elapsed().as_secs_f64(),
        aovs,
        strategies: strategies
            .into_iter()
            .map(|(st, pixels)| {
                (
                    st,
                    Image {
                        width: w,
                        height: h,
                        pixels,
                    },
                )
            })
            .collect(),
    })
}

/// A rendered part: its film (which merges with the other parts' into the whole render's,
/// [`Film::merge`]) and the rays it traced.
#[derive(Clone, Debug)]
pub struct RenderedPart {
    /// The part's sums, on a film of the whole image.
    pub film: Film,
    /// Rays traced, by kind, and samples dropped.
    pub stats: Stats,
    /// Wall-clock seconds spent rendering.
    pub seconds: f64,
}

/// Renders one part of `scene`: the samples `part.samples` of the pixels in `part.crop`. The
/// films of parts that cover every pixel and sample once, merged, are the film [`render`]
/// makes, bit for bit, for every integrator. SPPM, whose passes build on the passes before,
/// splits by crop only.
pub fn render_part(
    scene: &Scene,
    options: &RenderOptions,
    part: &Part,
    progress: Option<Progress>,
) -> Result<RenderedPart, Error> {
    let start = Instant::now();
    if scene.settings.adaptive > 0.0 {
        // (render_rounds refuses a range of samples)
        let r = render_rounds(scene, options, part, None, &mut Rounds::default(), progress)?;
        return Ok(RenderedPart {
            film: r.film,
            stats: r.stats,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    let (film, stats, ..) = render_film(scene, options, part, progress, &mut None, None, None)?;
    Ok(RenderedPart {
        film,
        stats,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// How a render in rounds ([`render_rounds`]) may stop before its last sample, and what it
/// does between rounds. A round is a run of whole passes (a pass: one sample index of every
/// pixel of the crop); the film after any round is a valid render of the samples so far.
#[derive(Default)]
pub struct Rounds<'a> {
    /// Stop after the last whole pass that fits in this many seconds of rendering (counted
    /// from the call; the first pass is always made, so that there is an image).
    pub time_limit: Option<f64>,
    /// Asked after each round (and by SPPM after each pass): `true` stops the render there,
    /// as a signal handler's flag does.
    pub stop: Option<&'a (dyn Fn() -> bool + Sync)>,
    /// The longest a round should take, in seconds (default 1): how soon `stop` is heard.
    pub round_seconds: Option<f64>,
    /// Called after each round with the film so far and the end of the sample indices it
    /// holds (a preview, a checkpoint); its error ends the render.
    pub after_round: Option<AfterRound<'a>>,
}

/// What [`Rounds::after_round`] is: given the film so far and the end of its sample indices.
pub type AfterRound<'a> = &'a mut dyn FnMut(&Film, u32) -> Result<(), Error>;

/// Why a render in rounds stopped before its last sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stopped {
    /// The next pass would not have fitted in [`Rounds::time_limit`].
    TimeLimit,
    /// [`Rounds::stop`] said so.
    Asked,
}

/// A render in rounds: its film, the samples it holds, and why it stopped short (if it did).
#[derive(Clone, Debug)]
pub struct RenderedRounds {
    /// The film: the one given to [`render_rounds`] plus the samples `part.samples.start..end`.
    pub film: Film,
    /// The end of the sample indices rendered (`part.samples.end` unless stopped).
    pub end: u32,
    /// `None` when every sample of the part was rendered.
    pub stopped: Option<Stopped>,
    /// Rays traced, by kind, and samples dropped.
    pub stats: Stats,
    /// Wall-clock seconds spent rendering.
    pub seconds: f64,
}

/// Renders `part` of `scene` in rounds of whole passes, added to `film` (a checkpoint of the
/// samples before `part.samples.start`, or `None` for an empty film), stopping early where
/// `rounds` says. The film it returns is, bit for bit, the film of [`render_part`] for the
/// samples it holds, however the rounds fell: the film contract's integer sums do not depend
/// on how the passes were grouped. So a render stopped and resumed from its film makes the
/// same bytes as one that ran through. SPPM's passes build on each other: it renders every
/// pass of the crop in one round (it can stop early, but not resume).
pub fn render_rounds(
    scene: &Scene,
    options: &RenderOptions,
    part: &Part,
    film: Option<Film>,
    rounds: &mut Rounds,
    progress: Option<Progress>,
) -> Result<RenderedRounds, Error> {
    let start = Instant::now();
    let s = &scene.settings;
    part.check(s.width, s.height, s.spp)?;
    if let Some(f) = &film {
        if f.size() != (s.width, s.height) {
            return Err(Error::Options(format!(
                "a {}x{} film cannot go on as a {}x{} render",
                f.size().0,
                f.size().1,
                s.width,
                s.height
            )));
        }
    }
    // (no film given: the first round's film is taken as it is, without a merge into an
    // empty one, which at 1 spp cost 3% of a megapixel render)
    let mut film = film;
    let resumed = film
        .as_ref()
        .is_some_and(|f| f.sums().iter().any(|p| p[3] != 0));
    let limit = rounds.time_limit.unwrap_or(f64::INFINITY);
    let round_seconds = rounds.round_seconds.unwrap_or(1.0).max(0.0);
    let ask = rounds.stop;
    let asked = move || ask.is_some_and(|f| f());
    let (first, end) = (part.samples.start, part.samples.end);
    let total = (end - first) as f64;
    let mut stats = Stats::default();
    let mut stopped = None;

    if s.integrator == IntegratorKind::Sppm {
        // (a range of samples is refused by render_film, saying why)
        if resumed {
            return Err(Error::Options(
                "SPPM cannot go on from a checkpoint: each of its passes shrinks the radius the next one gathers with, and that state is not in the film".into(),
            ));
        }
        // SPPM asks after each of its own passes: stop, or would the next one not fit?
        let stop = |done: u32| {
            let t = start.elapsed().as_secs_f64();
            asked() || t + t / done as f64 > limit
        };
        let (f, st, _, done) =
            render_film(scene, options, part, progress, &mut None, Some(&stop), None)?;
        if done < end {
            stopped = Some(if asked() {
                Stopped::Asked
            } else {
                Stopped::TimeLimit
            });
        }
        let film = match film {
            Some(mut acc) => {
                acc.merge(&f)?;
                acc
            }
            None => f,
        };
        if let Some(cb) = rounds.after_round.as_mut() {
            cb(&film, done)?;
        }
        return Ok(RenderedRounds {
            film,
            end: done,
            stopped,
            stats: st,
            seconds: start.elapsed().as_secs_f64(),
        });
    }

    let adaptive = s.adaptive > 0.0;
    if adaptive && (end != s.spp || (first != 0 && !resumed)) {
        return Err(Error::Options(format!(
            "adaptive sampling cannot take a range of samples ({first}..{end} of 0..{}): whether a pixel goes on depends on all its samples so far, so it splits by crop or tile only",
            s.spp
        )));
    }
    if let Some(f) = film
        .as_mut()
        .filter(|f| keeps_moments(s) && f.moments().is_none())
    {
        if resumed {
            return Err(Error::Options(
                "the film to go on from has no sample moments (it was rendered without adaptive sampling or the variance and samples AOVs)".into(),
            ));
        }
        f.moments_mut()?;
    }
    let mut maps = None;
    let mut next = first;
    let mut n = 1u32;
    let mut active: Vec<bool> = Vec::new();
    while next < end {
        if adaptive {
            // a round ends where pixels are checked: on the multiples of the step, from the
            // samples every pixel takes on
            let check = (next + 1).max(s.adaptive_min).div_ceil(ADAPTIVE_STEP) * ADAPTIVE_STEP;
            n = n.min(check - next);
            if next == first_check(s.adaptive_min) {
                if let Some(f) = film.as_mut() {
                    record_first_errors(scene, options, part, f, &mut maps, &mut stats)?;
                }
            }
            active = adaptive_mask(
                film.as_ref(),
                next,
                (s.adaptive, s.adaptive_min),
                adaptive_white(scene),
                part.crop,
                (s.width, s.height),
            );
            if !active.iter().any(|&a| a) {
                break;
            }
        }
        let mask = adaptive.then_some(active.as_slice());
        let round = Part {
            crop: part.crop,
            samples: next..next + n,
        };
        let base = (next - first) as f64;
        let step = n as f64;
        let scaled = |done: usize, of: usize| {
            if let Some(p) = progress {
                let f = (base + step * done as f64 / of.max(1) as f64) / total;
                p((f * 1e6) as usize, 1_000_000);
            }
        };
        let t0 = start.elapsed().as_secs_f64();
        let (f, st, ..) =
            render_film(scene, options, &round, Some(&scaled), &mut maps, None, mask)?;
        let acc = match film.as_mut() {
            Some(acc) => {
                acc.merge(&f)?;
                acc
            }
            None => film.insert(f),
        };
        stats.add(&st);
        next += n;
        if let Some(cb) = rounds.after_round.as_mut() {
            cb(acc, next)?;
        }
        if next == end {
            break;
        }
        if asked() {
            stopped = Some(Stopped::Asked);
            break;
        }
        // the next round: as many passes as fit in a round's time (and in the time left), by
        // the time a pass took so far (the first round's, which builds photon maps, aside)
        let t = start.elapsed().as_secs_f64();
        let per_pass = if next - first > n {
            (t - t0) / n as f64
        } else {
            t / (next - first) as f64
        }
        .max(1e-9);
        let fit = ((limit - t) / per_pass).floor();
        if fit < 1.0 {
            stopped = Some(Stopped::TimeLimit);
            break;
        }
        n = ((round_seconds / per_pass).floor().clamp(1.0, fit) as u32).min(end - next);
    }
    Ok(RenderedRounds {
        film: match film {
            Some(f) => f,
            None => Film::new(s.width, s.height)?,
        },
        end: next,
        stopped,
        stats,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The luminance that adaptive sampling's errors are relative to: what the output shows as
/// white, `2^-exposure` ([`crate::film::Moments::error`]).
fn adaptive_white(scene: &Scene) -> f64 {
    1.0 / crate::image_io::exposure_scale(scene.output.exposure) as f64
}

/// The pass of adaptive sampling's first check: the first multiple of [`ADAPTIVE_STEP`] at or
/// after `adaptive_min`.
fn first_check(adaptive_min: u32) -> u32 {
    adaptive_min.max(1).div_ceil(ADAPTIVE_STEP) * ADAPTIVE_STEP
}

/// At adaptive sampling's first check: records each pixel's error (`Moments::first_error`),
/// which its neighbours are judged by from then on. For the crop's own pixels it is their error
/// now; for the ring of pixels around the crop (a tile's neighbours in other tiles), their
/// first samples are rendered here for it, and only it is kept of them. Those pixels' first
/// samples are the same in every part, so every part records the errors the whole render does,
/// and a tile's decisions at its border are the whole render's.
fn record_first_errors(
    scene: &Scene,
    options: &RenderOptions,
    part: &Part,
    film: &mut Film,
    maps: &mut Option<crate::integrator::photon::PhotonMaps>,
    stats: &mut Stats,
) -> Result<(), Error> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let first = first_check(s.adaptive_min);
    let white = adaptive_white(scene);
    let [cx0, cy0, cx1, cy1] = part.crop;
    for m in film.moments_mut()?.iter_mut() {
        if m.n == first as u64 {
            m.set_first_error(m.error(white));
        }
    }
    let [ex0, ey0, ex1, ey1] = [
        cx0.saturating_sub(1),
        cy0.saturating_sub(1),
        (cx1 + 1).min(w),
        (cy1 + 1).min(h),
    ];
    let strips = [
        [ex0, ey0, ex1, cy0],
        [ex0, cy1, ex1, ey1],
        [ex0, cy0, cx0, cy1],
        [cx1, cy0, ex1, cy1],
    ];
    let every = vec![true; w as usize * h as usize];
    for crop in strips.into_iter().filter(|c| c[0] < c[2] && c[1] < c[3]) {
        let ring = Part {
            crop,
            samples: 0..first,
        };
        let (f, st, ..) = render_film(scene, options, &ring, None, maps, None, Some(&every))?;
        stats.add(&st);
        let (fm, m) = (f.moments().unwrap_or_default(), film.moments_mut()?);
        for y in crop[1]..crop[3] {
            for x in crop[0]..crop[2] {
                let i = (y * w + x) as usize;
                if let Some(q) = fm.get(i) {
                    m[i].set_first_error(q.error(white));
                }
            }
        }
    }
    Ok(())
}

/// Which pixels take the passes from `next` on, under adaptive sampling with `threshold`: those
/// that took every pass so far, less, on a multiple of [`ADAPTIVE_STEP`] from `min` on, those
/// whose error relative to `white`, and their neighbours' errors recorded at the first check,
/// are below the threshold. The mask is a function of the film alone (a pixel that stopped has
/// fewer samples than the passes so far), so a render resumed from a checkpoint between two
/// checks goes on as the one that ran through.
fn adaptive_mask(
    film: Option<&Film>,
    next: u32,
    (threshold, min): (f32, u32),
    white: f64,
    crop: [u32; 4],
    (width, height): (u32, u32),
) -> Vec<bool> {
    // (no film yet: no pixel has a sample)
    let m = film.and_then(|f| f.moments());
    let n_of = |i: usize| m.map_or(0, |m| m[i].n);
    let first = first_check(min);
    let check = next >= first && next.is_multiple_of(ADAPTIVE_STEP);
    let Some(m) = m.filter(|_| check) else {
        // (between checks, or before the first: every pixel that took every pass goes on)
        let mut active = vec![false; width as usize * height as usize];
        for y in crop[1]..crop[3] {
            for x in crop[0]..crop[2] {
                let i = (y * width + x) as usize;
                active[i] = n_of(i) == next as u64;
            }
        }
        return active;
    };
    // A pixel still going stops when its own error is below the threshold and so is each
    // error in its 3x3 neighbourhood as recorded at the first check, scaled to the samples now
    // (`e_first * sqrt(first / next)`: what the neighbour's error would be had it gone on).
    // Judged by its own samples alone, a pixel stops when they happen to vary little, which
    // is when they happen to have missed what is bright: on the Cornell box that left the image
    // 0.7% dark. Its neighbours keep it going while what they saw says the region is noisy. A
    // neighbour's recorded error, unlike its error now, does not depend on the decisions of its
    // own neighbours, so a tile, which records the ring of pixels around it, decides as the
    // whole render does.
    let scale = (first as f64 / next as f64).sqrt();
    let mut active = vec![false; width as usize * height as usize];
    for y in crop[1]..crop[3] {
        for x in crop[0]..crop[2] {
            let i = (y * width + x) as usize;
            if m[i].n != next as u64 {
                continue;
            }
            let mut worst = m[i].error(white);
            for ny in y.saturating_sub(1)..(y + 2).min(height) {
                for nx in x.saturating_sub(1)..(x + 2).min(width) {
                    worst = worst.max(m[(ny * width + nx) as usize].first_error() * scale);
                }
            }
            active[i] = worst >= threshold as f64;
        }
    }
    active
}

/// The film of a part, the rays traced, BDPT's strategy images (of a whole render only), and
/// the end of the sample indices rendered (`part.samples.end`, unless SPPM's `stop` cut it
/// short).
fn render_film(
    scene: &Scene,
    options: &RenderOptions,
    part: &Part,
    progress: Option<Progress>,
    maps: &mut Option<crate::integrator::photon::PhotonMaps>,
    stop: Option<&(dyn Fn(u32) -> bool + Sync)>,
    active: Option<&[bool]>,
) -> Result<(Film, Stats, crate::integrator::bdpt::StrategyImages, u32), Error> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    if w == 0 || h == 0 || w as u64 * h as u64 > MAX_PIXELS {
        return Err(Error::Options(format!(
            "resolution {w}x{h} is out of range: each side must be at least 1 and the image at most {MAX_PIXELS} pixels"
        )));
    }
    if s.spp == 0 || s.spp > MAX_SPP {
        return Err(Error::Options(format!(
            "spp {} is out of range: from 1 to {MAX_SPP}",
            s.spp
        )));
    }
    if s.max_depth == 0 || s.max_depth > MAX_DEPTH {
        return Err(Error::Options(format!(
            "max_depth {} is out of range: from 1 to {MAX_DEPTH}",
            s.max_depth
        )));
    }
    let r = s.filter.radius();
    if !(r > 0.0 && r <= MAX_FILTER_RADIUS) {
        return Err(Error::Options(format!(
            "filter radius {r} is out of range: above 0 and at most {MAX_FILTER_RADIUS} pixels"
        )));
    }
    if !(s.photon_radius >= 0.0 && s.photon_radius.is_finite()) {
        return Err(Error::Options(format!(
            "photon radius {} is out of range: above 0 (or 0 for one from the scene's size)",
            s.photon_radius
        )));
    }
    if s.photons > crate::integrator::sppm::MAX_PHOTONS {
        return Err(Error::Options(format!(
            "photons {} is out of range: at most {} a pass",
            s.photons,
            crate::integrator::sppm::MAX_PHOTONS
        )));
    }
    if options.tile_size == 0 {
        return Err(Error::Options("tile size must be at least 1".into()));
    }
    part.check(w, h, s.spp)?;
    if !(s.adaptive >= 0.0 && s.adaptive.is_finite()) {
        return Err(Error::Options(format!(
            "adaptive threshold {} is out of range: above 0 (or 0 for off)",
            s.adaptive
        )));
    }
    if keeps_moments(s)
        && !matches!(
            s.integrator,
            IntegratorKind::Path | IntegratorKind::Whitted | IntegratorKind::Photon
        )
    {
        return Err(Error::Options(format!(
            "adaptive sampling and the variance and samples AOVs count each pixel's own camera samples: the {} integrator's light paths land on any pixel, so they are for the path, whitted and photon integrators",
            s.integrator.name()
        )));
    }
    if s.adaptive > 0.0 && active.is_none() {
        return Err(Error::Internal(
            "adaptive sampling renders in rounds".into(),
        ));
    }
    let mut strategies = Vec::new();
    let mut end = part.samples.end;
    let (film, stats) = match s.integrator {
        IntegratorKind::Light => crate::integrator::LightTracer {
            max_depth: s.max_depth,
        }
        .render_part(scene, part, options.threads, progress)?,
        IntegratorKind::Sppm => {
            if part.samples != (0..s.spp) {
                return Err(Error::Options(format!(
                    "SPPM cannot take a range of samples ({}..{}): each of its passes shrinks the radius the next one gathers with, so it splits by crop or tile only",
                    part.samples.start, part.samples.end
                )));
            }
            let bound = crate::integrator::light::scene_bound(scene);
            let (film, stats, passes) = crate::integrator::Sppm {
                max_depth: s.max_depth,
                photons: s.photons_per_pass(),
                initial_radius: s.photon_radius_for(bound),
            }
            .render_crop(scene, part.crop, options.threads, progress, stop)?;
            end = passes;
            (film, stats)
        }
        IntegratorKind::Bdpt => {
            let (img, st, per) = crate::integrator::bdpt::Bdpt {
                max_depth: s.max_depth,
            }
            .render_all(
                scene,
                part,
                options.threads,
                progress,
                s.strategy_images.then_some(s.strategy_weights),
            )?;
            strategies = per;
            (img, st)
        }
        IntegratorKind::Vcm => crate::integrator::vcm::Vcm {
            max_depth: s.max_depth,
            initial_radius: if s.photon_radius > 0.0 {
                s.photon_radius
            } else {
                // (a light subpath a pixel)
                let bound = crate::integrator::light::scene_bound(scene);
                crate::integrator::vcm::Vcm::default_radius(bound, w as u64 * h as u64)
            },
        }
        .render_part(scene, part, options.threads, progress)?,
        IntegratorKind::Photon => {
            // (built once for every round of a render in rounds)
            if maps.is_none() {
                let bound = crate::integrator::light::scene_bound(scene);
                *maps = Some(crate::integrator::photon::PhotonMaps::build(
                    scene,
                    options.threads,
                    bound,
                )?);
            }
            camera_paths(
                scene,
                options,
                part,
                progress,
                maps.as_ref().expect("built"),
                active,
            )?
        }
        IntegratorKind::Whitted => camera_paths(
            scene,
            options,
            part,
            progress,
            &Whitted {
                max_depth: s.max_depth,
            },
            active,
        )?,
        IntegratorKind::Path => camera_paths(
            scene,
            options,
            part,
            progress,
            &PathTracer {
                max_depth: s.max_depth,
                hide_emitters: s.hide_emitters,
            },
            active,
        )?,
    };
    Ok((film, stats, strategies, end))
}

/// The film of camera samples (the Whitted, path and photon-map integrators) of a part:
/// tiles of its crop in parallel, each sample splatted or importance-filtered in fixed point,
/// so that the film does not depend on the tiles, the threads or the parts.
fn camera_paths(
    scene: &Scene,
    options: &RenderOptions,
    part: &Part,
    progress: Option<Progress>,
    integrator: &dyn Integrator,
    active: Option<&[bool]>,
) -> Result<(Film, Stats), Error> {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let mut film = Film::new(w, h)?;
    let how = Sampling {
        samples: part.samples.clone(),
        moments: keeps_moments(s),
        active,
    };
    if how.moments {
        film.moments_mut()?;
    }

    // (the filter's sampling table only when samples are drawn from it)
    let filter = (s.filter_mode == FilterMode::Importance).then(|| s.filter.sampler());
    let ts = options.tile_size;
    let [cx0, cy0, cx1, cy1] = part.crop;
    let tiles: Vec<[u32; 4]> = (cy0..cy1)
        .step_by(ts as usize)
        .flat_map(|y| {
            (cx0..cx1)
                .step_by(ts as usize)
                .map(move |x| [x, y, (x + ts).min(cx1), (y + ts).min(cy1)])
        })
        .collect();
    let total = tiles.len();
    let done = AtomicUsize::new(0);

    // Each tile is added to the film as it finishes (integer sums: the order the tiles are
    // added in changes no bit), so that the tiles' buffers are never all held at once: at
    // 2048x2048 they were as large as the film, and allocating and faulting in their memory
    // took a sixth of a Whitted render.
    let gathered = std::sync::Mutex::new((film, Stats::default()));
    let work = || {
        tiles.par_iter().for_each(|&rect| {
            let tile = match &filter {
                None => splat_tile(scene, integrator, rect, &how),
                Some(f) => render_tile(scene, integrator, f, rect, &how),
            };
            {
                let mut g = gathered.lock().unwrap_or_else(|e| e.into_inner());
                let (film, stats) = &mut *g;
                stats.add(&tile.stats);
                tile.add_to(film);
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(n, total);
            }
        })
    };
    on_threads(options.threads, work)?;
    let (film, stats) = gathered.into_inner().unwrap_or_else(|e| e.into_inner());
    Ok((film, stats))
}

/// A rendered tile: filter-weighted sums of radiance and the sums of the weights (`[r, g, b, w]`,
/// in fixed point) over a rectangle of pixels, which with splatting reaches past the tile by the filter's radius.
struct Tile {
    x0: i64,
    y0: i64,
    width: u32,
    sums: Vec<[crate::film::Fixed; 4]>,
    stats: Stats,
    /// The tile's own pixels `[x0, y0, x1, y1)`, and their samples' moments (row by row;
    /// empty where they are not kept).
    own: [u32; 4],
    moments: Vec<Moments>,
}

impl Tile {
    /// Adds the tile's sums (and its pixels' moments, where it kept them) to `film`; pixels
    /// of its border beyond the image are dropped.
    fn add_to(&self, film: &mut Film) {
        let (w, h) = film.size();
        if let Some(m) = film.moments_if_kept_mut() {
            let [x0, y0, x1, _] = self.own;
            for (j, row) in self.moments.chunks((x1 - x0).max(1) as usize).enumerate() {
                let i = (y0 as usize + j) * w as usize + x0 as usize;
                for (a, b) in m[i..i + row.len()].iter_mut().zip(row) {
                    a.merge(b);
                }
            }
        }
        for (j, row) in self.sums.chunks(self.width as usize).enumerate() {
            let y = self.y0 + j as i64;
            if y < 0 || y >= h as i64 {
                continue;
            }
            for (i, v) in row.iter().enumerate() {
                let x = self.x0 + i as i64;
                if x < 0 || x >= w as i64 {
                    continue;
                }
                film.add(y as usize * w as usize + x as usize, *v);
            }
        }
    }
}

/// Which samples a tile takes: the indices, whether it keeps their moments, and (adaptive
/// sampling) which pixels take them.
struct Sampling<'a> {
    samples: std::ops::Range<u32>,
    moments: bool,
    active: Option<&'a [bool]>,
}

impl Sampling<'_> {
    /// The samples pixel `(x, y)` of a `width`-wide image takes.
    #[inline]
    fn of(&self, x: u32, y: u32, width: u32) -> std::ops::Range<u32> {
        match self.active {
            Some(a) if !a[(y * width + x) as usize] => 0..0,
            _ => self.samples.clone(),
        }
    }
}

/// What of a sample's radiance reaches the film: NaN and infinity never do (such a sample is
/// counted in `bad_samples` and dropped), and a negative channel (which no light makes, but a
/// bug or a wild input might) is taken as zero.
#[inline]
fn film_sample(c: Color, stats: &mut Stats) -> Option<Color> {
    if c.is_finite() {
        Some(c.max(Color::ZERO))
    } else {
        stats.bad_samples += 1;
        None
    }
}

/// Runs `work` on `threads` worker threads (rayon's global pool, every core, for `None`):
/// what every render loop's parallel work runs in.
pub(crate) fn on_threads<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> Result<T, Error> {
    match threads {
        None => Ok(work()),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::Internal(format!("cannot start {n} threads: {e}")))?
            .install(work)),
    }
}

/// The camera ray of one sample, at `(px, py)` in the image's continuous pixel coordinates.
pub(crate) fn camera_ray(scene: &Scene, sample: &SampleRef, px: f32, py: f32) -> crate::math::Ray {
    let s = &scene.settings;
    // lens and time samples only when the camera has a lens and an open shutter
    let cam = &scene.camera;
    let lens = if cam.lens_radius > 0.0 {
        sample.get2(crate::sampler::dims::LENS)
    } else {
        (0.5, 0.5)
    };
    let time = if cam.shutter[1] > cam.shutter[0] {
        sample.get1(crate::sampler::dims::TIME)
    } else {
        0.0
    };
    cam.generate_ray(s.width, s.height, px, py, lens, time)
}

/// Splatting (Mitsuba's and pbrt-v3's reconstruction): each sample lands uniformly in its pixel
/// and adds `f(p - x) L` and `f(p - x)` to every pixel `p` within the filter's radius; a pixel is
/// `sum f L / sum f`. Each pixel's estimate so draws on the samples of its neighbours too (for a
/// tent of radius 1, 2.25 times as many effective samples as one pixel's own). The tile keeps a
/// border as wide as the filter's reach, added into the film (in fixed point) as the tile finishes.
fn splat_tile(
    scene: &Scene,
    integrator: &dyn Integrator,
    [x0, y0, x1, y1]: [u32; 4],
    how: &Sampling,
) -> Tile {
    let s = &scene.settings;
    let filter = &s.filter;
    let own = if how.moments {
        ((x1 - x0) * (y1 - y0)) as usize
    } else {
        0
    };
    let mut moments = vec![Moments::default(); own];
    let r = filter.radius();
    // samples lie in [x, x + 1): pixel centres within r of them are at most this far away
    let m = (r - 0.5).ceil().max(0.0) as u32;
    let bw = x1 - x0 + 2 * m;
    let bh = y1 - y0 + 2 * m;
    let mut sums = vec![[0 as crate::film::Fixed; 4]; (bw * bh) as usize];
    let mut stats = Stats::default();
    let span = (2 * m + 1) as usize;
    let mut wx = vec![0.0f32; span];
    let mut wy = vec![0.0f32; span];
    for y in y0..y1 {
        for x in x0..x1 {
            let samples = how.of(x, y, s.width);
            if samples.is_empty() {
                // (a pixel that stopped: not even its hash)
                continue;
            }
            let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
            let mi = ((y - y0) * (x1 - x0) + (x - x0)) as usize;
            for i in samples {
                sample.set_index(i);
                // one sample per pixel goes through its centre
                let (u, v) = if s.spp == 1 {
                    (0.5, 0.5)
                } else {
                    sample.get2(crate::sampler::dims::PIXEL)
                };
                let (px, py) = (x as f32 + u, y as f32 + v);
                let ray = camera_ray(scene, &sample, px, py);
                let c = film_sample(integrator.li(scene, &ray, &sample, &mut stats), &mut stats)
                    .map(|c| c.to_array());
                if let Some(m) = moments.get_mut(mi) {
                    m.add(c);
                }
                let Some(c) = c else {
                    continue;
                };
                for k in 0..span {
                    let d = k as f32 - m as f32 + 0.5;
                    wx[k] = filter.eval(x as f32 + d - px);
                    wy[k] = filter.eval(y as f32 + d - py);
                }
                // the buffer's (0, 0) is pixel (x0 - m, y0 - m)
                let (bx, by) = ((x - x0) as usize, (y - y0) as usize);
                for (j, &fy) in wy.iter().enumerate() {
                    if fy == 0.0 {
                        continue;
                    }
                    let row = (by + j) * bw as usize + bx;
                    for (k, &fx) in wx.iter().enumerate() {
                        let f = fx * fy;
                        if f != 0.0 {
                            let a = &mut sums[row + k];
                            let v = crate::film::weighted(c, f);
                            for q in 0..4 {
                                a[q] += v[q];
                            }
                        }
                    }
                }
            }
        }
    }
    Tile {
        x0: x0 as i64 - m as i64,
        y0: y0 as i64 - m as i64,
        width: bw,
        sums,
        stats,
        own: [x0, y0, x1, y1],
        moments,
    }
}

/// Importance-sampled reconstruction (pbrt-v4's): each sample's offset from its pixel's centre is
/// drawn from the filter, weighted by `f / pdf`, and counts for its own pixel only, the weighted
/// mean of its samples; one sample per pixel goes through the pixel's centre.
fn render_tile(
    scene: &Scene,
    integrator: &dyn Integrator,
    filter: &FilterSampler,
    [x0, y0, x1, y1]: [u32; 4],
    how: &Sampling,
) -> Tile {
    let s = &scene.settings;
    let mut moments = Vec::new();
    let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    let mut stats = Stats::default();
    for y in y0..y1 {
        for x in x0..x1 {
            let mut sums = [0 as crate::film::Fixed; 4];
            let mut mo = Moments::default();
            let samples = how.of(x, y, s.width);
            // (a pixel that stopped: not even its hash)
            if !samples.is_empty() {
                // the pixel's hash once; each sample differs only in its index
                let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
                for i in samples {
                    sample.set_index(i);
                    let (dx, dy, w) = if s.spp == 1 {
                        (0.0, 0.0, 1.0)
                    } else {
                        let (u, v) = sample.get2(crate::sampler::dims::PIXEL);
                        filter.sample(u, v)
                    };
                    let ray = camera_ray(scene, &sample, x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
                    let c = integrator.li(scene, &ray, &sample, &mut stats);
                    let c = film_sample(c, &mut stats).map(|c| c.to_array());
                    if how.moments {
                        mo.add(c);
                    }
                    if let Some(c) = c {
                        let v = crate::film::weighted(c, w);
                        for q in 0..4 {
                            sums[q] += v[q];
                        }
                    }
                }
            }
            if how.moments {
                moments.push(mo);
            }
            // stored as sums so that both reconstructions gather the same way
            out.push(sums);
        }
    }
    Tile {
        x0: x0 as i64,
        y0: y0 as i64,
        width: x1 - x0,
        sums: out,
        stats,
        own: [x0, y0, x1, y1],
        moments,
    }
}
