//! The `raydiant` command: a thin shell over the library. Exit codes: 0 success, 2 bad input
//! (scene, options, paths), 1 an internal failure.

mod bench;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use raydiant::sampler::SamplerKind;
use raydiant::scene::desc::Resolution;
use raydiant::scene::IntegratorKind;
use raydiant::{Error, Named, RenderOptions};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "raydiant",
    version,
    about = "A ray tracer: scene file in, image out"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to an image (PNG, PPM, OpenEXR or Radiance HDR, by the output's extension).
    Render {
        /// The scene file: raydiant's TOML, pbrt-v4's `.pbrt` / `.pbrt.gz`, glTF's `.gltf` /
        /// `.glb`, Mitsuba 3's `.xml`, or NFF's `.nff`.
        scene: PathBuf,
        /// A pbrt file's warnings (what is read approximately or ignored) are errors.
        #[arg(long)]
        strict: bool,
        #[command(flatten)]
        model: ModelArgs,
        /// Output image; overrides `file` in the scene's `[output]` table.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Image size WIDTHxHEIGHT, e.g. 800x600.
        #[arg(long, value_name = "WxH")]
        resolution: Option<String>,
        /// Samples per pixel (at most 16,777,216).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=raydiant::render::MAX_SPP as i64))]
        spp: Option<u32>,
        /// Seed of the sample pattern.
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: every core).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
        threads: Option<u32>,
        /// Light transport.
        #[arg(long, value_parser = names::<IntegratorKind>())]
        integrator: Option<IntegratorKind>,
        /// Sample pattern.
        #[arg(long, value_parser = names::<SamplerKind>())]
        sampler: Option<SamplerKind>,
        #[command(flatten)]
        split: SplitArgs,
        #[command(flatten)]
        long: Box<LongArgs>,
        /// No progress bar and no summary.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Merge the parts of a render (written by render with --crop, --tile or --samples) into
    /// its image: the same bytes as the render on one machine. The parts must be of one scene
    /// and settings, and cover every pixel's samples once.
    Merge {
        /// The part files (.exr).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The image to write (PNG, PPM, OpenEXR or Radiance HDR).
        #[arg(short, long)]
        output: PathBuf,
        /// No summary.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Measure the renderer's speed.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Compare an OpenEXR render with a reference: mean RGB of each, RMSE, and the pixels far
    /// brighter than the reference's (fireflies).
    Compare {
        /// The render (.exr).
        image: PathBuf,
        /// The reference (.exr), of the same size or an integer multiple of it (box-filtered down).
        reference: PathBuf,
        /// Leave out pixels where the reference exceeds this value in any channel (from the
        /// means and the RMSE).
        #[arg(long)]
        exclude_above: Option<f32>,
        /// Also leave out the pixels within this many of one that --exclude-above leaves out
        /// (a light smaller than a pixel, or its reflection, lands in a neighbour as often as
        /// not: one sample of it outweighs the rest of the image).
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=64))]
        exclude_margin: u32,
        /// Count the pixels whose luminance is more than this many times the reference's
        /// (and above 0.001).
        #[arg(long, default_value_t = 10.0)]
        outlier_factor: f32,
        /// Box-filter both images down to this width first (a divisor of their width), so that
        /// the RMSE compares what the images show rather than their noise.
        #[arg(long, value_name = "WIDTH", value_parser = clap::value_parser!(u32).range(1..=65536))]
        box_to: Option<u32>,
    },
    /// Write a pbrt-v4 scene or a glTF model as raydiant's own TOML (meshes as PLY files and
    /// embedded images beside it), which renders the same image; stops, writing nothing, where
    /// the format cannot say what was read.
    Convert {
        /// The pbrt-v4 file (`.pbrt` or `.pbrt.gz`) or glTF model (`.gltf` or `.glb`).
        scene: PathBuf,
        /// The TOML file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// The pbrt file's warnings (what is read approximately or ignored) are errors.
        #[arg(long)]
        strict: bool,
        #[command(flatten)]
        model: ModelArgs,
    },
    /// Check a scene file without rendering it.
    Check {
        /// The scene file: raydiant's TOML, pbrt-v4's `.pbrt` / `.pbrt.gz`, glTF's `.gltf` /
        /// `.glb`, Mitsuba 3's `.xml`, or NFF's `.nff`.
        scene: PathBuf,
        /// A pbrt file's warnings (what is read approximately or ignored) are errors.
        #[arg(long)]
        strict: bool,
        #[command(flatten)]
        model: ModelArgs,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Build a mesh's BVH and trace 1M camera rays and 1M incoherent rays through it.
    Mesh {
        /// A .ply or .obj file.
        path: PathBuf,
        /// Trace instead the ray sets that `embree_rays.py --dump DIR` wrote, and report agreement;
        /// where `bench/embree_occluded.py` gave the incoherent rays lengths, also time them as
        /// shadow feelers (any hit before the length).
        #[arg(long, value_name = "DIR")]
        rays: Option<PathBuf>,
        /// Use only the first N triangles of the mesh.
        #[arg(long, value_name = "N")]
        triangles: Option<usize>,
        #[command(flatten)]
        run: BenchRun,
    },
    /// Trace 1M rays from inside a scene (origins in the middle half of its bounds, directions
    /// uniform): the cost of a nearest hit and of a shadow feeler, as a path's bounces pay them.
    Scene {
        /// The scene file (TOML, or pbrt-v4).
        scene: PathBuf,
        #[command(flatten)]
        run: BenchRun,
    },
    /// Photon mapping's two costs: tracing `count` photons for each of the two maps (and
    /// building them), and `count` density estimates of the `photon_k` nearest in the global map.
    Photons {
        /// The scene file (TOML, or pbrt-v4).
        scene: PathBuf,
        #[command(flatten)]
        run: BenchRun,
    },
}

/// Which part of the render to make (for a farm): the result is a part file (OpenEXR) that
/// `raydiant merge` joins with the others.
#[derive(clap::Args, Clone, Default)]
struct SplitArgs {
    /// Render only the pixels X0 <= x < X1, Y0 <= y < Y1.
    #[arg(long, value_name = "X0,Y0,X1,Y1", conflicts_with = "tile")]
    crop: Option<String>,
    /// Render part I of N (from 0): bands of rows of about equal cost. `auto/N` takes I from
    /// SLURM_ARRAY_TASK_ID (a Slurm job array) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job).
    #[arg(long, value_name = "I/N")]
    tile: Option<String>,
    /// Render only the sample indices A <= i < B of each pixel.
    #[arg(long, value_name = "A..B")]
    samples: Option<String>,
}

impl SplitArgs {
    /// The part of `scene` asked for, if any.
    fn part(&self, scene: &raydiant::Scene) -> Result<Option<raydiant::film::Part>> {
        if self.crop.is_none() && self.tile.is_none() && self.samples.is_none() {
            return Ok(None);
        }
        let s = scene.settings();
        let mut part = raydiant::film::Part::whole(s.width, s.height, s.spp);
        if let Some(c) = &self.crop {
            let v: Vec<u32> = c
                .split(',')
                .map(|x| x.trim().parse::<u32>())
                .collect::<Result<_, _>>()
                .map_err(|_| input(anyhow!("--crop {c:?}: four whole numbers, X0,Y0,X1,Y1")))?;
            let [x0, y0, x1, y1] = v[..] else {
                return Err(input(anyhow!(
                    "--crop {c:?}: four whole numbers, X0,Y0,X1,Y1"
                )));
            };
            part.crop = [x0, y0, x1, y1];
        }
        if let Some(t) = &self.tile {
            let bad = || input(anyhow!("--tile {t:?}: I/N (from 0), or auto/N"));
            let (i, n) = t.split_once('/').ok_or_else(bad)?;
            let n: u32 = n.trim().parse().map_err(|_| bad())?;
            let i: u32 = if i.trim() == "auto" {
                let (var, v) = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
                    .iter()
                    .find_map(|k| std::env::var(k).ok().map(|v| (*k, v)))
                    .ok_or_else(|| {
                        input(anyhow!(
                            "--tile {t:?}: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"
                        ))
                    })?;
                v.trim()
                    .parse()
                    .map_err(|_| input(anyhow!("--tile {t:?}: {var} is {v:?}, not an index")))?
            } else {
                i.trim().parse().map_err(|_| bad())?
            };
            part.crop = raydiant::part::tile(scene, i, n).map_err(lib_err)?.crop;
        }
        if let Some(r) = &self.samples {
            let bad = || {
                input(anyhow!(
                    "--samples {r:?}: A..B, the sample indices A <= i < B"
                ))
            };
            let (a, b) = r.split_once("..").ok_or_else(bad)?;
            part.samples =
                a.trim().parse().map_err(|_| bad())?..b.trim().parse().map_err(|_| bad())?;
        }
        part.check(s.width, s.height, s.spp).map_err(lib_err)?;
        Ok(Some(part))
    }
}

/// How a long render stops, resumes and shows itself. Ctrl-C (SIGINT) and SIGTERM finish the
/// pass in flight, write the image so far and a checkpoint, and exit with 130 or 143.
#[derive(clap::Args, Clone, Default)]
struct LongArgs {
    /// Stop after the last whole pass that fits in this time of rendering (30s, 5m, 2h, or
    /// seconds), and write the image of the samples made, and a checkpoint.
    #[arg(long, value_name = "TIME", value_parser = seconds)]
    time_limit: Option<f64>,
    /// Where a stopped render writes its checkpoint (default: beside the output,
    /// NAME.checkpoint.exr).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Go on from a checkpoint to the requested samples: the result is the same bytes as a
    /// render that was never stopped. The scene, its files and the settings must be the same.
    #[arg(long, value_name = "CHECKPOINT")]
    resume: Option<PathBuf>,
    /// Rewrite the output (atomically) with the samples so far, this often (10s, 1m, ...).
    #[arg(long, value_name = "TIME", value_parser = seconds)]
    preview_every: Option<f64>,
    /// AOVs to write beside the image, comma-separated: albedo, normal, depth, position,
    /// object_id, material_id, variance, samples. Into the same OpenEXR file as layers, or
    /// for another format as NAME.AOV.exr beside it.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = names::<raydiant::aov::Aov>())]
    aov: Option<Vec<raydiant::aov::Aov>>,
    /// Adaptive sampling: a pixel stops taking samples once the estimated error of its value,
    /// relative to white, is below this (checked every 16 passes); the samples AOV is written
    /// too.
    #[arg(long, value_name = "THRESHOLD", value_parser = threshold)]
    adaptive: Option<f32>,
    /// Adaptive sampling: the samples every pixel takes before the first check (default 64).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=raydiant::render::MAX_SPP as i64))]
    adaptive_min: Option<u32>,
}

/// An adaptive sampling threshold: a number above 0.
fn threshold(text: &str) -> std::result::Result<f32, String> {
    match text.trim().parse::<f32>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{text:?}: an error above 0, such as 0.01")),
    }
}

impl LongArgs {
    fn any(&self) -> bool {
        self.time_limit.is_some()
            || self.checkpoint.is_some()
            || self.resume.is_some()
            || self.preview_every.is_some()
    }
}

/// A span of time: a number of seconds, or a number with `ms`, `s`, `m` or `h`.
fn seconds(text: &str) -> std::result::Result<f64, String> {
    let t = text.trim();
    let (num, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => t.split_at(i),
        None => (t, "s"),
    };
    let scale = match unit {
        "ms" => 1e-3,
        "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        _ => return Err(format!("{text:?}: a time is a number with s, m, h or ms")),
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v * scale),
        _ => Err(format!("{text:?}: a time above 0 (30s, 5m, 2h)")),
    }
}

/// Which signal asked the render to stop (0: none), set by the handlers of [`stop_signals`].
static SIGNALLED: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);

/// SIGINT and SIGTERM, from now on, set [`SIGNALLED`] instead of ending the process; the same
/// signal a second time ends it at once (with 130 or 143).
#[cfg(unix)]
fn stop_signals() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for sig in [SIGINT, SIGTERM] {
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, flag.clone())
            .context("cannot catch signals")?;
        signal_hook::flag::register(sig, flag).context("cannot catch signals")?;
        // SAFETY: the action only stores to an atomic, which is async-signal-safe
        unsafe {
            signal_hook::low_level::register(sig, move || {
                let _ = SIGNALLED.compare_exchange(
                    0,
                    sig,
                    std::sync::atomic::Ordering::SeqCst,
                    std::sync::atomic::Ordering::SeqCst,
                );
            })
        }
        .context("cannot catch signals")?;
    }
    Ok(())
}

#[cfg(not(unix))]
fn stop_signals() -> Result<()> {
    Ok(())
}

/// What to take of a glTF model: which scene and camera, and what light where it has none.
#[derive(clap::Args, Clone, Default)]
struct ModelArgs {
    /// glTF: the scene to render, by name or index (default: the file's default scene).
    #[arg(long = "scene", id = "model_scene", value_name = "NAME")]
    scene: Option<String>,
    /// glTF: the camera, by name or index (default: the first the scene places, or one that
    /// frames the model).
    #[arg(long, value_name = "NAME")]
    camera: Option<String>,
    /// glTF: light the model with this equirectangular image (.exr, .hdr or .pfm) instead of
    /// the default sky.
    #[arg(long, value_name = "FILE")]
    env: Option<PathBuf>,
    /// glTF: light the model with a constant sky of this radiance, R,G,B.
    #[arg(long, value_name = "R,G,B")]
    sky: Option<String>,
    /// Mitsuba: set the scene's parameter NAME (over its `<default>`), as Mitsuba's -D does.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
}

impl ModelArgs {
    fn options(&self, path: &Path, strict: bool) -> Result<raydiant::scene::LoadOptions> {
        let gltf = raydiant::scene::gltf::is_gltf(path);
        if !gltf
            && (self.scene.is_some()
                || self.camera.is_some()
                || self.env.is_some()
                || self.sky.is_some())
        {
            return Err(input(anyhow!(
                "{}: --scene, --camera, --env and --sky are for glTF models (.gltf, .glb)",
                path.display()
            )));
        }
        let mitsuba = raydiant::scene::mitsuba::is_mitsuba(path);
        if !mitsuba && !self.define.is_empty() {
            return Err(input(anyhow!(
                "{}: -D is for Mitsuba scenes (.xml)",
                path.display()
            )));
        }
        let mut defines = Vec::new();
        for d in &self.define {
            let (k, v) = d
                .split_once('=')
                .ok_or_else(|| input(anyhow!("-D {d:?}: NAME=VALUE")))?;
            defines.push((k.to_string(), v.to_string()));
        }
        if self.env.is_some() && self.sky.is_some() {
            return Err(input(anyhow!("give --env or --sky, not both")));
        }
        let sky = match &self.sky {
            None => None,
            Some(s) => {
                let v: Vec<f32> = s
                    .split(',')
                    .map(|x| x.trim().parse::<f32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| input(anyhow!("--sky {s:?}: three numbers, R,G,B")))?;
                match v[..] {
                    [r, g, b] if [r, g, b].iter().all(|x| x.is_finite() && *x >= 0.0) => {
                        Some(raydiant::math::Color::new(r, g, b))
                    }
                    _ => {
                        return Err(input(anyhow!(
                            "--sky {s:?}: three finite numbers not below 0, R,G,B"
                        )))
                    }
                }
            }
        };
        Ok(raydiant::scene::LoadOptions {
            pbrt: raydiant::scene::pbrt::PbrtOptions {
                strict,
                ..Default::default()
            },
            gltf: raydiant::scene::gltf::GltfOptions {
                scene: self.scene.clone(),
                camera: self.camera.clone(),
                env: self.env.clone(),
                sky,
                keep_mesh_data: false,
            },
            mitsuba: defines,
        })
    }
}

/// How a benchmark runs and reports.
#[derive(clap::Args)]
struct BenchRun {
    /// Worker threads (default: every core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4096))]
    threads: Option<u32>,
    /// Rays per set (default 1,000,000; at most 16,777,216).
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u32).range(1..=(1 << 24)))]
    count: u32,
    /// Runs of each measurement (and of a mesh's build); the median time is reported (at most 1000).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// A parser for one of the library's named choices: clap lists and checks the names from the
/// enum's own `NAMES`, then the enum parses the one given (an unknown name is a usage error).
fn names<T: Named>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(T::NAMES).try_map(|s: String| s.parse::<T>())
}

/// An error caused by the input: exit code 2.
#[derive(Debug)]
struct InputError;

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("bad input")
    }
}

impl std::error::Error for InputError {}

fn input<E: Into<anyhow::Error>>(e: E) -> anyhow::Error {
    e.into().context(InputError)
}

fn lib_err(e: Error) -> anyhow::Error {
    if e.is_input_error() {
        input(e)
    } else {
        e.into()
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // bad input wherever the marker sits in the chain of contexts (a context layer is
            // anyhow's own type: the marker is found by downcasting the whole error, and
            // dropped from the chain by its text), said once after "raydiant: error:"
            let bad_input = e.downcast_ref::<InputError>().is_some();
            let marker = InputError.to_string();
            let mut msg: Vec<String> = e
                .chain()
                .map(|c| c.to_string())
                .filter(|c| *c != marker)
                .collect();
            if bad_input {
                msg.insert(0, marker);
            }
            eprintln!("raydiant: error: {}", msg.join(": "));
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let done: Result<()> = match cli.command {
        Command::Check {
            scene,
            strict,
            model,
        } => {
            let s = load(&scene, &model.options(&scene, strict)?)?;
            warn(s.warnings());
            println!(
                "{}: ok: {} objects, {} lights, {} materials, {}x{} at {} spp",
                scene.display(),
                s.objects().len(),
                s.lights().len(),
                s.materials().len() - 1,
                s.settings().width,
                s.settings().height,
                s.settings().spp
            );
            Ok(())
        }
        Command::Compare {
            image,
            reference,
            exclude_above,
            exclude_margin,
            outlier_factor,
            box_to,
        } => compare(
            &image,
            &reference,
            exclude_above,
            exclude_margin,
            outlier_factor,
            box_to,
        ),
        Command::Convert {
            scene,
            output,
            strict,
            model,
        } => convert(&scene, &output, &model.options(&scene, strict)?),
        Command::Bench(BenchCommand::Mesh {
            path,
            rays,
            triangles,
            run,
        }) => bench_mesh(&path, rays.as_deref(), triangles, &run),
        Command::Bench(BenchCommand::Scene { scene, run }) => bench_scene(&scene, &run),
        Command::Bench(BenchCommand::Photons { scene, run }) => bench_photons(&scene, &run),
        Command::Render {
            scene,
            strict,
            model,
            output,
            resolution,
            spp,
            seed,
            threads,
            integrator,
            sampler,
            split,
            long,
            quiet,
        } => {
            return render(
                &scene,
                &model.options(&scene, strict)?,
                output,
                resolution,
                spp,
                seed,
                threads,
                integrator,
                sampler,
                &split,
                &long,
                quiet,
            )
        }
        Command::Merge {
            parts,
            output,
            quiet,
        } => merge(&parts, &output, quiet),
    };
    done.map(|()| ExitCode::SUCCESS)
}

/// `raydiant convert`: the pbrt scene, glTF model or Mitsuba scene read into a builder,
/// checked by building a copy, written.
fn convert(scene: &Path, output: &Path, options: &raydiant::scene::LoadOptions) -> Result<()> {
    let gltf = raydiant::scene::gltf::is_gltf(scene);
    let mitsuba = raydiant::scene::mitsuba::is_mitsuba(scene);
    if !raydiant::scene::is_pbrt(scene) && !gltf && !mitsuba {
        return Err(input(anyhow!(
            "{}: convert reads pbrt-v4 files (.pbrt, .pbrt.gz), glTF models (.gltf, .glb) and Mitsuba 3 scenes (.xml)",
            scene.display()
        )));
    }
    if output.extension().is_none_or(|e| e != "toml") {
        return Err(input(anyhow!(
            "{}: the converted scene is a .toml file",
            output.display()
        )));
    }
    let b = if gltf {
        let o = raydiant::scene::gltf::GltfOptions {
            keep_mesh_data: true,
            ..options.gltf.clone()
        };
        raydiant::scene::gltf::gltf_builder(scene, &o)
    } else if mitsuba {
        raydiant::scene::mitsuba::mitsuba_builder_keeping_meshes(scene, &options.mitsuba)
    } else {
        let o = raydiant::scene::pbrt::PbrtOptions {
            keep_mesh_data: true,
            ..options.pbrt
        };
        raydiant::scene::pbrt::import_pbrt(scene, o)
    }
    .map_err(lib_err)?;
    let built = b.clone().build().map_err(lib_err)?;
    warn(built.warnings());
    let written = b.write_toml(output).map_err(lib_err)?;
    for f in &written {
        println!("{}", f.display());
    }
    Ok(())
}

/// A scene file, of any format.
fn load(path: &Path, options: &raydiant::scene::LoadOptions) -> Result<raydiant::Scene> {
    raydiant::scene::load_scene_opts(path, options).map_err(lib_err)
}

#[allow(clippy::too_many_arguments)]
fn render(
    scene_path: &Path,
    options: &raydiant::scene::LoadOptions,
    output: Option<PathBuf>,
    resolution: Option<String>,
    spp: Option<u32>,
    seed: Option<u64>,
    threads: Option<u32>,
    integrator: Option<IntegratorKind>,
    sampler: Option<SamplerKind>,
    split: &SplitArgs,
    long: &LongArgs,
    quiet: bool,
) -> Result<ExitCode> {
    let mut scene = load(scene_path, options)?;
    if let Some(i) = integrator {
        scene.settings_mut().integrator = i;
    }
    if let Some(k) = sampler {
        scene.settings_mut().sampler = k;
    }
    if let Some(r) = resolution {
        let Resolution(w, h) =
            Resolution::parse(&r).map_err(|m| input(anyhow!("--resolution: {m}")))?;
        scene.settings_mut().width = w;
        scene.settings_mut().height = h;
    }
    if let Some(n) = spp {
        scene.settings_mut().spp = n;
    }
    if let Some(s) = seed {
        scene.settings_mut().seed = s;
    }
    if let Some(list) = &long.aov {
        let aovs = &mut scene.settings_mut().aovs;
        for a in list {
            if !aovs.contains(a) {
                aovs.push(*a);
            }
        }
    }
    if let Some(a) = long.adaptive {
        scene.settings_mut().adaptive = a;
    }
    if let Some(n) = long.adaptive_min {
        scene.settings_mut().adaptive_min = n;
    }
    let part = split.part(&scene)?;
    {
        let s = scene.settings_mut();
        if s.adaptive > 0.0 && part.is_none() && !s.aovs.contains(&raydiant::aov::Aov::Samples) {
            // (adaptive sampling's map of samples per pixel)
            s.aovs.push(raydiant::aov::Aov::Samples);
        }
    }
    let out = output
        .or_else(|| scene.output().file.clone())
        .ok_or_else(|| {
            input(anyhow!(
                "no output file: give -o FILE or set file in the scene's [output]"
            ))
        })?;
    warn(scene.warnings());
    if part.is_some() && out.extension().is_none_or(|e| e != "exr") {
        return Err(input(anyhow!(
            "{}: a part of a render (--crop, --tile, --samples) is written as OpenEXR: name it .exr",
            out.display()
        )));
    }
    raydiant::check_output_path(&out, scene.inputs())
        .map_err(lib_err)
        .context("cannot write the output image")?;
    if !scene.settings().aovs.is_empty() {
        if part.is_some() {
            return Err(input(anyhow!(
                "AOVs are written beside a whole image: not with --crop, --tile or --samples"
            )));
        }
        if out.extension().is_none_or(|e| e != "exr") {
            for a in &scene.settings().aovs {
                raydiant::check_output_path(
                    &raydiant::image_io::aov_path(&out, *a),
                    scene.inputs(),
                )
                .map_err(lib_err)
                .context("cannot write an AOV")?;
            }
        }
    }
    // BDPT's strategy images, beside the output: NAME-s{s}-t{t}.EXT
    let strategy_path = |(s, t): (u32, u32)| {
        let ext = out
            .extension()
            .map(|x| x.to_string_lossy())
            .unwrap_or_default();
        raydiant::image_io::beside(&out, &format!("-s{s}-t{t}.{ext}"))
    };
    let settings = scene.settings();
    if settings.strategy_images && settings.integrator == raydiant::scene::IntegratorKind::Bdpt {
        for st in raydiant::integrator::bdpt::strategies(settings.max_depth) {
            raydiant::check_output_path(&strategy_path(st), scene.inputs())
                .map_err(lib_err)
                .context("cannot write a strategy's image")?;
        }
    }

    let show = !quiet && std::io::stderr().is_terminal();
    let bar = ProgressBar::hidden();
    if show {
        bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {percent:>3}% {elapsed} (eta {eta})",
            )
            .context("progress bar template")?
            .progress_chars("=> "),
        );
    }
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let options = RenderOptions {
        threads: threads.map(|t| t as usize),
        ..RenderOptions::default()
    };
    let strategies =
        settings.strategy_images && settings.integrator == raydiant::scene::IntegratorKind::Bdpt;
    if strategies && long.any() {
        return Err(input(anyhow!(
            "BDPT's strategy images come from a whole render in one go: not with --time-limit, --checkpoint, --resume or --preview-every"
        )));
    }
    if !strategies {
        let whole = part.is_none();
        let target = part.unwrap_or_else(|| {
            raydiant::film::Part::whole(settings.width, settings.height, settings.spp)
        });
        if !whole && long.preview_every.is_some() {
            return Err(input(anyhow!(
                "--preview-every rewrites the image: a part of a render (--crop, --tile, --samples) has none"
            )));
        }
        return render_long(
            &scene, &options, &out, &target, whole, long, &progress, &bar, quiet,
        );
    }
    let done = raydiant::render(&scene, &options, Some(&progress)).map_err(lib_err)?;
    bar.finish_and_clear();
    raydiant::image_io::write_image_and_aovs(&done.image, &done.aovs, &out, scene.output())
        .map_err(lib_err)
        .context("cannot write the output image")?;
    for (st, img) in &done.strategies {
        raydiant::write_image(img, &strategy_path(*st), scene.output())
            .map_err(lib_err)
            .context("cannot write a strategy's image")?;
    }
    if !quiet {
        summary(&scene, &out, &done.stats, done.seconds);
    }
    Ok(ExitCode::SUCCESS)
}

/// The checkpoint's place: `--checkpoint`, or NAME.checkpoint.exr beside the output.
fn checkpoint_path(long: &LongArgs, out: &Path) -> PathBuf {
    long.checkpoint
        .clone()
        .unwrap_or_else(|| raydiant::image_io::beside(out, ".checkpoint.exr"))
}

/// That the checkpoint `ck` (read as `got`) is of this render (`info`, the part `target`):
/// the same scene, files, settings and output, and the first samples of the same crop.
fn check_checkpoint(
    ck: &Path,
    got: &raydiant::part::PartInfo,
    info: &raydiant::part::PartInfo,
    target: &raydiant::film::Part,
) -> Result<()> {
    let other = |what: &str, a: String, b: String| {
        Err(input(anyhow!(
            "{}: a checkpoint of another render: its {what} is {a}, not {b}",
            ck.display()
        )))
    };
    if let Err((what, a, b)) = got.same_render(info) {
        return other(what, a, b);
    }
    let (c, t) = (got.part.crop, target.crop);
    if c != t {
        return other(
            "crop",
            format!("{},{},{},{}", c[0], c[1], c[2], c[3]),
            format!("{},{},{},{}", t[0], t[1], t[2], t[3]),
        );
    }
    let r = &got.part.samples;
    if r.start != target.samples.start || r.end > target.samples.end {
        return other(
            "sample range",
            format!("{}..{}", r.start, r.end),
            format!(
                "the first samples of {}..{}",
                target.samples.start, target.samples.end
            ),
        );
    }
    Ok(())
}

/// A render in rounds of whole passes: the whole image or a part, from a checkpoint if one is
/// given, stopped by a time limit or a signal (SIGINT, SIGTERM), with previews.
#[allow(clippy::too_many_arguments)]
fn render_long(
    scene: &raydiant::Scene,
    options: &RenderOptions,
    out: &Path,
    target: &raydiant::film::Part,
    whole: bool,
    long: &LongArgs,
    progress: &(dyn Fn(usize, usize) + Sync),
    bar: &ProgressBar,
    quiet: bool,
) -> Result<ExitCode> {
    let s = scene.settings();
    let sppm = s.integrator == raydiant::scene::IntegratorKind::Sppm;
    let ck_path = checkpoint_path(long, out);
    if ck_path == out {
        return Err(input(anyhow!(
            "{}: the checkpoint cannot be the output",
            ck_path.display()
        )));
    }
    if ck_path.extension().is_none_or(|e| e != "exr") {
        return Err(input(anyhow!(
            "{}: a checkpoint is written as OpenEXR: name it .exr",
            ck_path.display()
        )));
    }
    if sppm && long.resume.is_some() {
        return Err(input(anyhow!(
            "SPPM cannot go on from a checkpoint: each of its passes shrinks the radius the next one gathers with"
        )));
    }
    raydiant::check_output_path(&ck_path, scene.inputs())
        .map_err(lib_err)
        .context("cannot write the checkpoint")?;
    let info = raydiant::part::PartInfo::new(scene, target).map_err(lib_err)?;

    let mut from = target.samples.start;
    let mut film = None;
    if let Some(ck) = &long.resume {
        let (got, f) = raydiant::part::read_part(ck).map_err(lib_err)?;
        check_checkpoint(ck, &got, &info, target)?;
        from = got.part.samples.end;
        film = Some(f);
    }

    stop_signals()?;
    let signalled = || SIGNALLED.load(std::sync::atomic::Ordering::SeqCst) != 0;
    let mut last_preview = std::time::Instant::now();
    let mut preview = |film: &raydiant::film::Film, end: u32| -> std::result::Result<(), Error> {
        match long.preview_every {
            Some(every)
                if end < target.samples.end && last_preview.elapsed().as_secs_f64() >= every =>
            {
                last_preview = std::time::Instant::now();
                let image = raydiant::Image {
                    width: s.width,
                    height: s.height,
                    pixels: raydiant::render::image_on(scene, film, end, options.threads)?,
                };
                raydiant::write_image(&image, out, scene.output())
            }
            _ => Ok(()),
        }
    };
    let mut rounds = raydiant::Rounds {
        time_limit: long.time_limit,
        stop: Some(&signalled),
        round_seconds: long.preview_every.map(|p| p.min(1.0)),
        after_round: Some(&mut preview),
    };
    let rest = raydiant::film::Part {
        crop: target.crop,
        samples: from..target.samples.end,
    };
    let done = match film {
        // (a checkpoint that already holds every sample)
        Some(film) if from == target.samples.end => raydiant::RenderedRounds {
            film,
            end: from,
            stopped: None,
            stats: Default::default(),
            seconds: 0.0,
        },
        film => raydiant::render_rounds(scene, options, &rest, film, &mut rounds, Some(progress))
            .map_err(lib_err)?,
    };
    bar.finish_and_clear();
    let held = target.samples.start..done.end;
    let image = |n: u32| -> Result<raydiant::Image> {
        Ok(raydiant::Image {
            width: s.width,
            height: s.height,
            pixels: raydiant::render::image_on(scene, &done.film, n, options.threads)
                .map_err(lib_err)?,
        })
    };
    if let Some(why) = done.stopped {
        let part = raydiant::film::Part {
            crop: target.crop,
            samples: held.clone(),
        };
        if !sppm {
            // (this render's header, of the samples it holds: the scene's files are not read
            // and hashed again)
            let ck = raydiant::part::PartInfo { part, ..info };
            raydiant::part::write_part(&ck_path, &done.film, &ck)
                .map_err(lib_err)
                .context("cannot write the checkpoint")?;
        }
        if whole {
            write_whole(scene, options, out, &image(done.end)?, &done.film)?;
        }
        let sig = SIGNALLED.load(std::sync::atomic::Ordering::SeqCst);
        let (reason, code) = match why {
            raydiant::render::Stopped::TimeLimit => ("the time limit", 0),
            raydiant::render::Stopped::Asked if sig == 15 => ("SIGTERM", 143),
            raydiant::render::Stopped::Asked => ("SIGINT", 130),
        };
        if !quiet || code != 0 {
            let wrote = match (whole, sppm) {
                (true, true) => format!("{} (SPPM keeps no checkpoint)", out.display()),
                (true, false) => {
                    format!("{} and the checkpoint {}", out.display(), ck_path.display())
                }
                (false, _) => format!(
                    "the checkpoint {} (the part itself is written when complete)",
                    ck_path.display()
                ),
            };
            let resume = if sppm {
                String::new()
            } else {
                format!("; go on with --resume {}", ck_path.display())
            };
            eprintln!(
                "raydiant: stopped by {reason} after samples {}..{} of {}..{} ({:.3} s): wrote {wrote}{resume}",
                held.start, held.end, target.samples.start, target.samples.end, done.seconds,
            );
        }
        return Ok(ExitCode::from(code));
    }
    if whole {
        write_whole(scene, options, out, &image(s.spp)?, &done.film)?;
    } else {
        raydiant::part::write_part(out, &done.film, &info)
            .map_err(lib_err)
            .context("cannot write the part")?;
    }
    if !quiet {
        if whole {
            summary(scene, out, &done.stats, done.seconds);
        } else {
            let [x0, y0, x1, y1] = target.crop;
            eprintln!(
                "{}: part {x0},{y0},{x1},{y1} samples {}..{} of {}x{} at {} spp, {:.3} s, {:.2} M rays",
                out.display(),
                target.samples.start,
                target.samples.end,
                s.width,
                s.height,
                s.spp,
                done.seconds,
                done.stats.total_rays() as f64 * 1e-6
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes a whole render's image and the AOVs its settings ask for.
fn write_whole(
    scene: &raydiant::Scene,
    options: &RenderOptions,
    out: &Path,
    image: &raydiant::Image,
    film: &raydiant::film::Film,
) -> Result<()> {
    let aovs = raydiant::render::aovs_of(scene, options, film).map_err(lib_err)?;
    raydiant::image_io::write_image_and_aovs(image, &aovs, out, scene.output())
        .map_err(lib_err)
        .context("cannot write the output image")?;
    Ok(())
}

/// The summary of a whole render: size, time, rays, and warnings of samples cut or dropped.
fn summary(scene: &raydiant::Scene, out: &Path, st: &raydiant::integrator::Stats, seconds: f64) {
    eprintln!(
        "{}: {}x{}, {} spp, {:.3} s, {:.2} M rays ({:.2} M camera, {:.2} M secondary, {:.2} M shadow), {:.1} M rays/s",
        out.display(),
        scene.settings().width,
        scene.settings().height,
        scene.settings().spp,
        seconds,
        st.total_rays() as f64 * 1e-6,
        st.camera_rays as f64 * 1e-6,
        st.secondary_rays as f64 * 1e-6,
        st.shadow_rays as f64 * 1e-6,
        st.total_rays() as f64 * 1e-6 / seconds.max(1e-9)
    );
    if st.cut_trees > 0 {
        eprintln!(
            "warning: {} samples had ray trees of more than {} rays, cut there (reflect and transmit summing to more than 1?)",
            st.cut_trees,
            raydiant::integrator::whitted::MAX_TREE_RAYS
        );
    }
    if st.bad_samples > 0 {
        eprintln!(
            "warning: {} samples were NaN or infinite and were dropped",
            st.bad_samples
        );
    }
}

/// `raydiant merge`: the parts checked, their films added, the image written as the single
/// render writes it.
fn merge(parts: &[PathBuf], output: &Path, quiet: bool) -> Result<()> {
    raydiant::check_output_path(output, parts)
        .map_err(lib_err)
        .context("cannot write the merged image")?;
    let (info, film) = raydiant::part::merge(parts).map_err(lib_err)?;
    let image = raydiant::Image {
        width: info.width,
        height: info.height,
        pixels: info.image(&film),
    };
    raydiant::write_image(&image, output, &info.output)
        .map_err(lib_err)
        .context("cannot write the merged image")?;
    if !quiet {
        eprintln!(
            "{}: {} parts merged, {}x{} at {} spp",
            output.display(),
            parts.len(),
            info.width,
            info.height,
            info.spp
        );
    }
    Ok(())
}

fn bench_mesh(
    path: &Path,
    rays: Option<&Path>,
    triangles: Option<usize>,
    run: &BenchRun,
) -> Result<()> {
    let &BenchRun {
        threads,
        count,
        repeat,
        json,
    } = run;
    let count = count as usize;
    let pool = rayon_pool(threads)?;
    let file = raydiant::scene::import::load_mesh(path).map_err(lib_err)?;
    let data = bench::truncate(file.data, triangles);
    let mut builds = Vec::new();
    let mut mesh = None;
    for _ in 0..repeat {
        let d = data.clone();
        let (m, s) = pool.install(|| {
            let t0 = std::time::Instant::now();
            let m = raydiant::shape::Mesh::new(d);
            (m, t0.elapsed().as_secs_f64())
        });
        builds.push(s);
        mesh = Some(m);
    }
    let mesh = mesh.expect("at least one build");
    let build_s = median(builds);
    let n_tri = mesh.triangle_count();
    let bytes_per_tri = mesh.accel_bytes() as f64 / n_tri.max(1) as f64;
    let mut feelers = None;
    let (primary, incoherent, reference) = match rays {
        None => {
            let side = (count as f64).sqrt().round() as usize;
            (
                bench::camera_rays(&mesh.bounds(), side),
                bench::incoherent_rays(&mesh.bounds(), count, 12345),
                None,
            )
        }
        Some(dir) => {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh");
            let (p, ph) = bench::read_embree_dump(dir, stem, "primary").map_err(lib_err)?;
            let (i, ih) = bench::read_embree_dump(dir, stem, "incoherent").map_err(lib_err)?;
            feelers = bench::read_feelers(dir, stem, i.origins.len()).map_err(lib_err)?;
            (p, i, Some((ph, ih)))
        }
    };
    // a warm-up pass over a slice, then the timed passes
    pool.install(|| {
        let warm = bench::RaySet {
            origins: primary.origins.iter().take(10_000).copied().collect(),
            dirs: primary.dirs.iter().take(10_000).copied().collect(),
        };
        bench::trace(&mesh, &warm, bench::Walk::Streams);
    });
    // each set one ray at a time and as streams: the two must give the same hits
    let mut same = true;
    let walked = |set: &bench::RaySet, walk| {
        repeated(repeat, || pool.install(|| bench::trace(&mesh, set, walk)))
    };
    let mut timed = |set: &bench::RaySet| {
        let (h, single) = walked(set, bench::Walk::Single);
        let (streamed, s) = walked(set, bench::Walk::Streams);
        same &= h == streamed;
        let mrays = |s: f64| set.origins.len() as f64 / s / 1e6;
        (h, mrays(s), mrays(single))
    };
    let (ph, p_mrays, p_single) = timed(&primary);
    let (ih, i_mrays, i_single) = timed(&incoherent);
    // the camera rays in the packets' order, one at a time and as packets: the same hits
    let (in_order, p_in_order_s) = walked(&primary, bench::Walk::InOrder);
    let (packets, p_packets_s) = walked(&primary, bench::Walk::Packets);
    let packets_same = in_order == packets;
    let p_in_order = primary.origins.len() as f64 / p_in_order_s / 1e6;
    let p_packets = primary.origins.len() as f64 / p_packets_s / 1e6;
    let threads_used = pool.current_num_threads();
    let hit_frac =
        |h: &bench::Hits| h.iter().filter(|x| x.is_some()).count() as f64 / h.len().max(1) as f64;
    let agree = reference.map(|(rp, ri)| (bench::agreement(&ph, &rp), bench::agreement(&ih, &ri)));
    // the same incoherent rays as feelers of the lengths embree_occluded.py gave them
    let shadow = feelers.map(|f: bench::Feelers| {
        let [(ours, single), (streamed, seconds)] = [false, true].map(|stream| {
            repeated(repeat, || {
                pool.install(|| bench::occluded(&mesh, &incoherent, &f.lengths, stream))
            })
        });
        same &= ours == streamed;
        let theirs = f.blocked;
        let n = ours.len().max(1) as f64;
        let mrays = |s: f64| ours.len() as f64 / s / 1e6;
        let blocked = ours.iter().filter(|&&b| b).count() as f64 / n;
        let agree = ours.iter().zip(&theirs).filter(|(a, b)| a == b).count() as f64 / n;
        (mrays(seconds), mrays(single), blocked, agree)
    });
    if !same {
        // (a defect, not bad input: the streams must reproduce the single-ray walk)
        anyhow::bail!("the streamed rays' answers differ from the same rays traced one at a time");
    }
    if !packets_same {
        // (a defect too: a ray in a packet must find what it finds alone in order)
        anyhow::bail!(
            "the packets' answers differ from the same rays traced one at a time in order"
        );
    }
    // (the share of camera rays whose hit is the nearest-first walk's to the bit)
    let p_agree_single =
        packets.iter().zip(&ph).filter(|(a, b)| a == b).count() as f64 / ph.len().max(1) as f64;
    if json {
        let mut s = format!(
            "{{\"mesh\": {:?}, \"triangles\": {n_tri}, \"threads\": {threads_used}, \"simd\": {:?}, \"build_s\": {build_s:.6}, \"bytes_per_triangle\": {bytes_per_tri:.2}, \"primary_mrays_s\": {p_mrays:.4}, \"incoherent_mrays_s\": {i_mrays:.4}, \"primary_single_mrays_s\": {p_single:.4}, \"incoherent_single_mrays_s\": {i_single:.4}, \"primary_hit_fraction\": {:.5}, \"incoherent_hit_fraction\": {:.5}",
            path.display().to_string(),
            raydiant::accel::simd::name(),
            hit_frac(&ph),
            hit_frac(&ih)
        );
        s += &format!(", \"primary_packet_mrays_s\": {p_packets:.4}, \"primary_in_order_mrays_s\": {p_in_order:.4}, \"packet_agreement_with_single\": {p_agree_single:.6}");
        if let Some((a, b)) = agree {
            s += &format!(", \"primary_agreement\": {a:.6}, \"incoherent_agreement\": {b:.6}");
        }
        if let Some((m, single, f, a)) = shadow {
            s += &format!(", \"occluded_mrays_s\": {m:.4}, \"occluded_single_mrays_s\": {single:.4}, \"occluded_fraction\": {f:.5}, \"occluded_agreement\": {a:.6}");
        }
        println!("{s}}}");
    } else {
        println!(
            "{}: {n_tri} triangles ({} degenerate skipped), {threads_used} threads, {} node tests",
            path.display(),
            mesh.degenerate,
            raydiant::accel::simd::name()
        );
        println!("  build            {build_s:.4} s, {bytes_per_tri:.1} bytes per triangle");
        println!(
            "  primary rays     {p_mrays:.3} Mrays/s as streams, {p_single:.3} one at a time ({:.2}% hit)",
            100.0 * hit_frac(&ph)
        );
        println!(
            "  incoherent rays  {i_mrays:.3} Mrays/s as streams, {i_single:.3} one at a time ({:.2}% hit)",
            100.0 * hit_frac(&ih)
        );
        println!(
            "  primary rays     {p_packets:.3} Mrays/s as packets of {}, {p_in_order:.3} one at a time in their order ({:.4}% the nearest-first walk's hits)",
            raydiant::accel::bvh::PACKET,
            100.0 * p_agree_single
        );
        if let Some((a, b)) = agree {
            println!(
                "  agreement with the reference hits: primary {:.4}%, incoherent {:.4}%",
                100.0 * a,
                100.0 * b
            );
        }
        if let Some((m, single, f, a)) = shadow {
            println!(
                "  feelers          {m:.3} Mrays/s as streams, {single:.3} one at a time ({:.2}% blocked, {:.4}% as Embree answered)",
                100.0 * f,
                100.0 * a
            );
        }
    }
    Ok(())
}

fn bench_scene(path: &Path, run: &BenchRun) -> Result<()> {
    let pool = rayon_pool(run.threads)?;
    // (loading commits the scene: its BVH is built)
    let scene = raydiant::load_scene(path).map_err(lib_err)?;
    let Some(bounds) = bench::scene_bounds(&scene) else {
        return Err(input(anyhow!(
            "{}: the scene has no bounded objects to trace rays among",
            path.display()
        )));
    };
    let rays = bench::interior_rays(&bounds, run.count as usize, 12345);
    let (mut nearest, mut feel) = (Vec::new(), Vec::new());
    let (mut ts, mut blocked, mut traced) = (Vec::new(), 0, 0);
    pool.install(|| {
        // a warm-up pass, then the timed ones
        bench::trace_scene(&scene, &rays);
        for _ in 0..run.repeat {
            let (t, s) = bench::trace_scene(&scene, &rays);
            nearest.push(s);
            ts = t;
            let (b, n, s) = bench::feelers(&scene, &rays, &ts);
            feel.push(s);
            (blocked, traced) = (b, n);
        }
    });
    let (nearest_s, feel_s) = (median(nearest), median(feel));
    let threads_used = pool.current_num_threads();
    let n = rays.origins.len().max(1) as f64;
    let hit = traced as f64 / n;
    // nanoseconds of one thread per ray
    let ns = |s: f64, k: f64| s * threads_used as f64 * 1e9 / k.max(1.0);
    let (nearest_ns, feeler_ns) = (ns(nearest_s, n), ns(feel_s, traced as f64));
    if run.json {
        println!(
            "{{\"scene\": {:?}, \"objects\": {}, \"threads\": {threads_used}, \"rays\": {}, \"hit_fraction\": {hit:.5}, \"nearest_ns_per_ray\": {nearest_ns:.2}, \"feeler_ns_per_ray\": {feeler_ns:.2}, \"feelers_blocked\": {blocked}}}",
            path.display().to_string(),
            scene.objects().len(),
            rays.origins.len()
        );
    } else {
        println!(
            "{}: {} objects, {} rays from inside, {threads_used} threads",
            path.display(),
            scene.objects().len(),
            rays.origins.len()
        );
        println!(
            "  nearest hits     {nearest_ns:.1} ns per ray and thread ({:.2}% hit)",
            100.0 * hit
        );
        println!(
            "  shadow feelers   {feeler_ns:.1} ns per ray and thread ({blocked} of {traced} blocked short of the hit)"
        );
    }
    Ok(())
}

/// `raydiant bench photons`: photons traced (with the maps built) and density estimates made,
/// per second, the median of `repeat` runs.
fn bench_photons(path: &Path, run: &BenchRun) -> Result<()> {
    let mut scene = raydiant::load_scene(path).map_err(lib_err)?;
    let n = run.count.min(raydiant::integrator::photon::MAX_EMITTED);
    scene.settings_mut().photons = n;
    scene.settings_mut().caustic_photons = n;
    let pool = rayon_pool(run.threads)?;
    let bound = raydiant::integrator::light::scene_bound(&scene);
    let (mut build, mut look) = (Vec::new(), Vec::new());
    let mut counts = Default::default();
    let mut found = 0;
    for _ in 0..run.repeat {
        let t = std::time::Instant::now();
        let maps = pool
            .install(|| raydiant::integrator::photon::PhotonMaps::build(&scene, None, bound))
            .map_err(lib_err)?;
        build.push(t.elapsed().as_secs_f64());
        counts = maps.counts;
        let t = std::time::Instant::now();
        found = pool.install(|| maps.lookups(n as usize));
        look.push(t.elapsed().as_secs_f64());
    }
    let (build_s, look_s) = (median(build), median(look));
    let threads_used = pool.current_num_threads();
    let photons_per_s = 2.0 * n as f64 / build_s;
    let lookups_per_s = n as f64 / look_s;
    if run.json {
        println!(
            "{{\"scene\": {:?}, \"threads\": {threads_used}, \"photons\": {n}, \"global_stored\": {}, \"caustic_stored\": {}, \"photons_per_s\": {photons_per_s:.0}, \"lookups_per_s\": {lookups_per_s:.0}, \"photons_found_per_lookup\": {:.2}}}",
            path.display().to_string(),
            counts.global_stored,
            counts.caustic_stored,
            found as f64 / n.max(1) as f64
        );
    } else {
        println!(
            "{}: {n} photons for each map, {threads_used} threads",
            path.display()
        );
        println!(
            "  tracing and building {:.2} M photons/s ({} stored in the global map, {} in the caustic map)",
            photons_per_s / 1e6,
            counts.global_stored,
            counts.caustic_stored
        );
        println!(
            "  density estimates   {:.2} M lookups/s ({:.1} photons each)",
            lookups_per_s / 1e6,
            found as f64 / n.max(1) as f64
        );
    }
    Ok(())
}

/// Prints the scene's warnings to stderr.
fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// The median of a benchmark's timings.
/// `run` (a result and the seconds it took) `repeat` times: the last result and the median
/// time.
fn repeated<T>(repeat: u32, run: impl Fn() -> (T, f64)) -> (T, f64) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeat {
        let (out, t) = run();
        times.push(t);
        last = Some(out);
    }
    (last.expect("at least one run"), median(times))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn rayon_pool(threads: Option<u32>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t as usize);
    }
    b.build().context("cannot start the worker threads")
}

fn compare(
    image: &Path,
    reference: &Path,
    exclude_above: Option<f32>,
    exclude_margin: u32,
    outlier_factor: f32,
    box_to: Option<u32>,
) -> Result<()> {
    let mut a = raydiant::image_io::read_exr(image).map_err(lib_err)?;
    let mut b = raydiant::image_io::read_exr(reference).map_err(lib_err)?;
    if b.width != a.width || b.height != a.height {
        let k = b.width / a.width.max(1);
        if k == 0 || b.width != k * a.width || b.height != k * a.height {
            return Err(input(anyhow!(
                "{} is {}x{}, {} is {}x{}: not an integer multiple",
                image.display(),
                a.width,
                a.height,
                reference.display(),
                b.width,
                b.height
            )));
        }
        b = raydiant::image_io::downsample(&b, k);
    }
    if let Some(w) = box_to {
        let k = a.width / w;
        if k == 0 || a.width != k * w || a.height % k != 0 {
            return Err(input(anyhow!(
                "--box-to {w}: the images are {}x{}, not a multiple of it",
                a.width,
                a.height
            )));
        }
        a = raydiant::image_io::downsample(&a, k);
        b = raydiant::image_io::downsample(&b, k);
    }
    // (a reference pixel left out by --exclude-above may be infinite: it is not compared)
    let above = |q: &[f32; 3]| exclude_above.is_some_and(|x| q.iter().any(|&v| v > x));
    let (w, h) = (b.width as i64, b.height as i64);
    let m = exclude_margin as i64;
    let mut left_out = vec![false; b.pixels.len()];
    for (i, q) in b.pixels.iter().enumerate() {
        if above(q) {
            let (x, y) = (i as i64 % w, i as i64 / w);
            for yy in (y - m).max(0)..=(y + m).min(h - 1) {
                for xx in (x - m).max(0)..=(x + m).min(w - 1) {
                    left_out[(yy * w + xx) as usize] = true;
                }
            }
        }
    }
    for (img, path) in [(&a, image), (&b, reference)] {
        if let Some(i) = img
            .pixels
            .iter()
            .zip(&left_out)
            .position(|(p, &out)| !p.iter().all(|v| v.is_finite()) && !out)
        {
            let w = img.width.max(1) as usize;
            return Err(input(anyhow!(
                "{}: pixel ({}, {}) is {:?}: no RMSE of an image holding NaN or infinity",
                path.display(),
                i % w,
                i / w,
                img.pixels[i]
            )));
        }
    }
    // the means and the RMSE over the pixels kept (all of them unless some are excluded)
    let (mut se, mut n, mut outliers) = (0.0f64, 0usize, 0usize);
    let (mut sa, mut sb) = ([0.0f64; 3], [0.0f64; 3]);
    let lum = |p: &[f32; 3]| raydiant::math::luminance(raydiant::math::Color::from(*p));
    for ((p, q), &out) in a.pixels.iter().zip(&b.pixels).zip(&left_out) {
        if out {
            continue;
        }
        let l = lum(p);
        outliers += (l > 1e-3 && l > outlier_factor * lum(q)) as usize;
        for k in 0..3 {
            sa[k] += p[k] as f64;
            sb[k] += q[k] as f64;
            se += (p[k] as f64 - q[k] as f64).powi(2);
        }
        n += 3;
    }
    let px = (n / 3).max(1) as f64;
    let (ma, mb) = (sa.map(|v| v / px), sb.map(|v| v / px));
    println!("mean     {:.5} {:.5} {:.5}", ma[0], ma[1], ma[2]);
    println!("ref mean {:.5} {:.5} {:.5}", mb[0], mb[1], mb[2]);
    println!(
        "mean ratio {:.4} {:.4} {:.4}",
        ma[0] / mb[0],
        ma[1] / mb[1],
        ma[2] / mb[2]
    );
    println!(
        "rmse {:.5} over {} pixels",
        (se / n.max(1) as f64).sqrt(),
        n / 3
    );
    println!(
        "above {outlier_factor}x the reference {} pixels ({:.4}%)",
        outliers,
        100.0 * outliers as f64 / px
    );
    Ok(())
}
