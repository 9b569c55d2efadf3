//! Long renders: `--time-limit` stops after a whole pass, SIGINT and SIGTERM finish the pass
//! in flight and write the image and a checkpoint, `--resume` goes on to the same bytes as a
//! render that was never stopped, `--preview-every` rewrites the output as it goes; and the
//! checkpoints that do not belong to the render are refused.

mod common;

use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn raydiant(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raydiant"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{err}");
    err
}

fn bad(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(needle), "{err:?} should contain {needle:?}");
}

/// The Cornell box copied into `d`.
fn scene(d: &Path) {
    std::fs::copy(root().join("scenes/cornell-box.toml"), d.join("cb.toml")).unwrap();
}

/// `render cb.toml -o OUT` at a small size and many samples, with `extra`.
fn args<'a>(out: &'a str, spp: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "render",
        "cb.toml",
        "-o",
        out,
        "--resolution",
        "16x12",
        "--spp",
        spp,
    ];
    v.extend(extra);
    v
}

/// The samples a stopped render says it made: "after samples 0..K of".
fn samples_made(stderr: &str) -> u32 {
    let at = stderr
        .find("after samples ")
        .unwrap_or_else(|| panic!("no stop message in {stderr:?}"));
    let rest = &stderr[at + "after samples ".len()..];
    let range = rest.split_whitespace().next().unwrap();
    range.split("..").nth(1).unwrap().parse().unwrap()
}

fn read(p: impl AsRef<Path>) -> Vec<u8> {
    std::fs::read(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

#[test]
fn a_time_limit_stops_after_a_whole_pass_and_resume_ends_in_the_same_bytes() {
    let d = Scratch::new("long", "limit");
    scene(&d);
    // more samples than any machine renders in the limit
    let spp = "3000";
    ok(&raydiant(&args("whole.png", spp, &["-q"]), &d));
    ok(&raydiant(&args("whole.exr", spp, &["-q"]), &d));
    for (ext, limit) in [("png", "0.2s"), ("exr", "150ms")] {
        let out = format!("cut.{ext}");
        let err = ok(&raydiant(&args(&out, spp, &["--time-limit", limit]), &d));
        let k = samples_made(&err);
        assert!((1..3000).contains(&k), "{err}");
        assert!(err.contains("time limit"), "{err}");
        assert!(d.join(&out).exists() && d.join("cut.checkpoint.exr").exists());
        // the image holds the samples 0..k: the same bytes as the checkpoint's own film,
        // merged alone (its header says 0..k of 3000, so merge refuses it as a gap)
        let m = raydiant(&["merge", "cut.checkpoint.exr", "-o", "m.png"], &d);
        bad(&m, &format!("no part holds samples {k}.."));
        // go on, with another time limit first, then to the end
        let again = raydiant(
            &args(
                &out,
                spp,
                &["--resume", "cut.checkpoint.exr", "--time-limit", "0.1s"],
            ),
            &d,
        );
        let k2 = samples_made(&ok(&again));
        assert!(k2 > k, "resumed at {k}, stopped at {k2}");
        ok(&raydiant(
            &args(&out, spp, &["-q", "--resume", "cut.checkpoint.exr"]),
            &d,
        ));
        assert!(
            read(d.join(&out)) == read(d.join(format!("whole.{ext}"))),
            "{ext}: resumed render differs from the render that ran through"
        );
    }
}

/// Sends `signal` to the render at a random moment after it has begun (once its first
/// preview is written), and checks it stops with `code`, leaves a whole image and a
/// checkpoint, and that resuming ends in the uninterrupted render's bytes.
fn interrupt(signal: &str, code: i32, integrator: &str, spp: &str) {
    let d = Scratch::new("long", &format!("{signal}-{integrator}"));
    scene(&d);
    let i = ["--integrator", integrator];
    ok(&raydiant(&args("whole.exr", spp, &["-q", i[0], i[1]]), &d));
    let mut child = Command::new(env!("CARGO_BIN_EXE_raydiant"))
        .args(args(
            "stopped.exr",
            spp,
            &[i[0], i[1], "--preview-every", "10ms"],
        ))
        .current_dir(&*d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    // rendering has begun (and the handlers are in place) once a preview is there
    let begun = Instant::now();
    while !d.join("stopped.exr").exists() {
        assert!(
            begun.elapsed() < Duration::from_secs(120),
            "no preview written"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "ended before a preview"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // a random moment in the next 300 ms
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    let wait = nanos as u64 * 2_654_435_761 % 300;
    eprintln!("{signal} after {wait} ms");
    std::thread::sleep(Duration::from_millis(wait));
    let pid = child.id().to_string();
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), pid.as_str()])
        .status()
        .expect("kill runs");
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains(&format!("stopped by SIG{signal}")), "{err}");
    let k = samples_made(&err);
    assert!(k >= 1 && k < spp.parse().unwrap(), "{err}");
    // the image so far is a whole OpenEXR file (written under another name and renamed)
    let exr = read(d.join("stopped.exr"));
    assert_eq!(&exr[..4], &[0x76, 0x2f, 0x31, 0x01]);
    assert!(!std::fs::read_dir(&*d).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .ends_with(".tmp")));
    ok(&raydiant(
        &args(
            "stopped.exr",
            spp,
            &["-q", i[0], i[1], "--resume", "stopped.checkpoint.exr"],
        ),
        &d,
    ));
    assert!(
        read(d.join("stopped.exr")) == read(d.join("whole.exr")),
        "{integrator}: interrupted by SIG{signal} at sample {k} and resumed: not the bytes of the render that ran through"
    );
}

#[test]
fn sigint_finishes_the_pass_and_resume_ends_in_the_same_bytes() {
    interrupt("INT", 130, "path", "16000");
}

#[test]
fn sigterm_finishes_the_pass_and_resume_ends_in_the_same_bytes_with_light_paths() {
    interrupt("TERM", 143, "bdpt", "4000");
}

#[test]
fn a_tile_stopped_and_resumed_is_the_part_it_would_have_been() {
    let d = Scratch::new("long", "tile");
    scene(&d);
    let spp = "3000";
    ok(&raydiant(
        &args("tile.exr", spp, &["-q", "--tile", "1/3"]),
        &d,
    ));
    let err = ok(&raydiant(
        &args(
            "cut.exr",
            spp,
            &[
                "--tile",
                "1/3",
                // (a third of the picture: an optimised build renders all 3000 samples of it
                // in about 0.1 s)
                "--time-limit",
                "20ms",
                "--checkpoint",
                "ck.exr",
            ],
        ),
        &d,
    ));
    assert!(samples_made(&err) < 3000, "{err}");
    // only the checkpoint: the part is written when it is complete
    assert!(!d.join("cut.exr").exists() && d.join("ck.exr").exists());
    ok(&raydiant(
        &args(
            "cut.exr",
            spp,
            &["-q", "--tile", "1/3", "--resume", "ck.exr"],
        ),
        &d,
    ));
    assert!(read(d.join("cut.exr")) == read(d.join("tile.exr")));
}

#[test]
fn sppm_stops_at_a_time_limit_with_an_image_of_its_passes() {
    let d = Scratch::new("long", "sppm");
    scene(&d);
    let err = ok(&raydiant(
        &args(
            "s.exr",
            "100000",
            &["--integrator", "sppm", "--time-limit", "0.3s"],
        ),
        &d,
    ));
    let k = samples_made(&err);
    assert!(k >= 1 && err.contains("SPPM keeps no checkpoint"), "{err}");
    assert!(!d.join("s.checkpoint.exr").exists());
    // its passes' image, as bright as a short render of its own
    ok(&raydiant(
        &args("r.exr", "4", &["-q", "--integrator", "sppm"]),
        &d,
    ));
    let cmp = raydiant(&["compare", "s.exr", "r.exr"], &d);
    let text = String::from_utf8_lossy(&cmp.stdout).to_string();
    let ratio: Vec<f64> = text
        .lines()
        .find(|l| l.starts_with("mean ratio"))
        .unwrap()
        .split_whitespace()
        .skip(2)
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(ratio.iter().all(|r| (r - 1.0).abs() < 0.15), "{text}");
    bad(
        &raydiant(
            &args(
                "s.exr",
                "100000",
                &["--integrator", "sppm", "--resume", "x.exr"],
            ),
            &d,
        ),
        "SPPM cannot go on from a checkpoint",
    );
}

#[test]
fn checkpoints_of_other_renders_are_refused_and_nothing_is_overwritten() {
    let d = Scratch::new("long", "refuse");
    scene(&d);
    let spp = "2000";
    let err = ok(&raydiant(
        &args("a.png", spp, &["--time-limit", "0.1s"]),
        &d,
    ));
    assert!(samples_made(&err) < 2000);
    let before = read(d.join("a.png"));
    let go_on = |extra: &[&str], needle: &str| {
        let mut e = vec!["--resume", "a.checkpoint.exr"];
        e.extend(extra);
        bad(&raydiant(&args("a.png", spp, &e), &d), needle);
        assert!(read(d.join("a.png")) == before, "output overwritten");
    };
    go_on(
        &["--seed", "9"],
        "a checkpoint of another render: its settings",
    );
    bad(
        &raydiant(
            &[
                "render",
                "cb.toml",
                "-o",
                "a.png",
                "--resolution",
                "17x12",
                "--spp",
                spp,
                "--resume",
                "a.checkpoint.exr",
            ],
            &d,
        ),
        "its frame is 16x12 at 2000 spp, not 17x12 at 2000 spp",
    );
    bad(
        &raydiant(
            &args(
                "a.exr",
                spp,
                &["--tile", "0/2", "--resume", "a.checkpoint.exr"],
            ),
            &d,
        ),
        "its crop is 0,0,16,12, not 0,0,16,",
    );
    // the scene's file changed by one comment line
    let mut text = std::fs::read_to_string(d.join("cb.toml")).unwrap();
    text.push_str("\n# changed\n");
    std::fs::write(d.join("cb.toml"), &text).unwrap();
    go_on(&[], "its scene (the files it read)");
    std::fs::copy(root().join("scenes/cornell-box.toml"), d.join("cb.toml")).unwrap();
    // another spp is another render (the samples' pattern depends on it)
    let mut e = args("a.png", "3000", &["--resume", "a.checkpoint.exr"]);
    e.push("-q");
    bad(&raydiant(&e, &d), "its frame is 16x12 at 2000 spp");
    // not a checkpoint at all (a plain OpenEXR), a truncated one, a missing one
    ok(&raydiant(&args("plain.exr", "1", &["-q"]), &d));
    bad(
        &raydiant(&args("a.png", spp, &["--resume", "plain.exr"]), &d),
        "plain.exr",
    );
    std::fs::write(d.join("t.exr"), &read(d.join("a.checkpoint.exr"))[..500]).unwrap();
    bad(
        &raydiant(&args("a.png", spp, &["--resume", "t.exr"]), &d),
        "t.exr",
    );
    bad(
        &raydiant(&args("a.png", spp, &["--resume", "none.exr"]), &d),
        "none.exr",
    );
    // a checkpoint named as the output, or not as OpenEXR
    bad(
        &raydiant(&args("a.exr", spp, &["--checkpoint", "a.exr"]), &d),
        "the checkpoint cannot be the output",
    );
    bad(
        &raydiant(&args("a.png", spp, &["--checkpoint", "c.png"]), &d),
        "a checkpoint is written as OpenEXR",
    );
    bad(
        &raydiant(
            &args(
                "p.exr",
                spp,
                &["--crop", "0,0,4,4", "--preview-every", "1s"],
            ),
            &d,
        ),
        "--preview-every rewrites the image",
    );
    bad(
        &raydiant(&args("a.png", spp, &["--time-limit", "soon"]), &d),
        "a time is a number with s, m, h or ms",
    );
    bad(
        &raydiant(&args("a.png", spp, &["--time-limit=-3s"]), &d),
        "a time above 0",
    );
    assert!(read(d.join("a.png")) == before);
}

/// The channel names of an OpenEXR file's first layer.
fn exr_channels(p: &Path) -> Vec<String> {
    let img = exr::prelude::read_all_flat_layers_from_file(p).unwrap();
    img.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect()
}

#[test]
fn aovs_go_into_the_exr_as_layers_or_beside_another_format_and_adaptive_writes_its_map() {
    let d = Scratch::new("long", "aov");
    scene(&d);
    let list = "albedo,normal,depth,position,object_id,material_id,variance,samples";
    ok(&raydiant(&args("a.exr", "8", &["-q", "--aov", list]), &d));
    let names = exr_channels(&d.join("a.exr"));
    for want in [
        "R",
        "G",
        "B",
        "albedo.R",
        "normal.X",
        "depth.Z",
        "position.Z",
        "object_id.id",
        "material_id.id",
        "variance.B",
        "samples.N",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    // the beauty layer is the image the render writes without AOVs
    ok(&raydiant(&args("plain.exr", "8", &["-q"]), &d));
    let read = |p: &str| raydiant::image_io::read_exr(&d.join(p)).unwrap();
    assert_eq!(read("a.exr").pixels, read("plain.exr").pixels);
    // another format: the AOVs beside it
    ok(&raydiant(
        &args("b.png", "8", &["-q", "--aov", "albedo,depth"]),
        &d,
    ));
    assert_eq!(exr_channels(&d.join("b.albedo.exr")).len(), 3);
    assert_eq!(exr_channels(&d.join("b.depth.exr")), vec!["depth.Z"]);
    assert!(!d.join("b.normal.exr").exists());
    // adaptive sampling writes its map of samples per pixel
    ok(&raydiant(
        &args("c.exr", "64", &["-q", "--adaptive", "0.05"]),
        &d,
    ));
    assert!(exr_channels(&d.join("c.exr")).contains(&"samples.N".to_string()));
    // an adaptive render stopped and resumed is the one that ran through
    ok(&raydiant(
        &args("e.exr", "400", &["-q", "--adaptive", "0.002"]),
        &d,
    ));
    let err = ok(&raydiant(
        &args(
            "f.exr",
            "400",
            &["--adaptive", "0.002", "--time-limit", "50ms"],
        ),
        &d,
    ));
    assert!(samples_made(&err) < 400, "{err}");
    ok(&raydiant(
        &args(
            "f.exr",
            "400",
            &["-q", "--adaptive", "0.002", "--resume", "f.checkpoint.exr"],
        ),
        &d,
    ));
    assert!(read_bytes(&d, "e.exr") == read_bytes(&d, "f.exr"));
    // adaptive tiles merge into the bytes of the adaptive render on one machine (the tent
    // filter splats across the tiles' border, so the merge weighs the pixels that stopped as
    // the single render does; the light's pixels stop at the first check)
    ok(&raydiant(
        &args("g.exr", "200", &["-q", "--adaptive", "0.02"]),
        &d,
    ));
    assert!(exr_channels(&d.join("g.exr")).contains(&"samples.N".to_string()));
    for t in 0..2 {
        let tile = format!("{t}/2");
        let name = format!("gt{t}.exr");
        ok(&raydiant(
            &args(&name, "200", &["-q", "--adaptive", "0.02", "--tile", &tile]),
            &d,
        ));
    }
    ok(&raydiant(
        &["merge", "gt0.exr", "gt1.exr", "-o", "gm.exr", "-q"],
        &d,
    ));
    // (the single render's file holds the samples layer too: the beauty layers are compared)
    assert!(read("gm.exr").pixels == read("g.exr").pixels);
    // refusals
    bad(
        &raydiant(
            &args("t.exr", "8", &["--tile", "0/2", "--aov", "depth"]),
            &d,
        ),
        "AOVs are written beside a whole image",
    );
    bad(
        &raydiant(
            &args("t.exr", "8", &["--samples", "0..4", "--adaptive", "0.1"]),
            &d,
        ),
        "adaptive sampling cannot take a range of samples",
    );
    bad(
        &raydiant(&args("t.exr", "8", &["--aov", "shadows"]), &d),
        "shadows",
    );
    bad(
        &raydiant(&args("t.exr", "8", &["--adaptive", "0"]), &d),
        "an error above 0",
    );
    bad(
        &raydiant(&args("t.exr", "8", &["--adaptive-min", "0"]), &d),
        "--adaptive-min",
    );
    bad(
        &raydiant(
            &args("t.exr", "8", &["--integrator", "bdpt", "--aov", "variance"]),
            &d,
        ),
        "count each pixel's own camera samples",
    );
}

fn read_bytes(d: &Path, name: &str) -> Vec<u8> {
    read(d.join(name))
}
