//! Hostile input, item by item as `docs/errors.md` lists it: every case ends quickly with a
//! one-line message naming the file, place and value and exit code 2 (or renders, where the input
//! is valid), never a panic, an abort, a hang, a NaN pixel or a lost file.

mod common;

use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the binary in `dir`, killing it if it runs past `limit` (a hang is a failure, not a
/// wait): the limit is generous, it catches the endless, not the slow.
fn run_in(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_raydiant"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let start = Instant::now();
    while child.try_wait().expect("waits").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("raydiant {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

fn run(dir: &Path, args: &[&str]) -> Output {
    run_in(dir, args, Duration::from_secs(60))
}

/// A fresh folder for one test, removed when it passes.
fn tmp(name: &str) -> Scratch {
    Scratch::new("bad", name)
}

const CAMERA: &str = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov = 40\n";

/// Exit code 2, one line on stderr (besides the scene's warnings) that holds every needle, no
/// panic.
fn assert_bad(out: &Output, needles: &[&str]) {
    let all = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {all}");
    assert!(!all.contains("panicked"), "panicked: {all}");
    let lines: Vec<&str> = all
        .lines()
        .filter(|l| !l.starts_with("warning: "))
        .collect();
    assert_eq!(lines.len(), 1, "one line: {all}");
    let err = lines[0];
    assert!(err.starts_with("raydiant: error: bad input: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "{err:?} should contain {n:?}");
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Writes `scene` as `s.toml` in `d`, renders it to `o.exr` (which must succeed) and returns the
/// image, every pixel checked.
fn render_ok(d: &Path, scene: &str) -> raydiant::Image {
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let out = run(d, &["render", "s.toml", "-o", "o.exr", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_clean_exr(&d.join("o.exr"))
}

/// Every pixel of an EXR the binary wrote: finite and not negative.
fn assert_clean_exr(path: &Path) -> raydiant::Image {
    let img = raydiant::image_io::read_exr(path).unwrap();
    for p in &img.pixels {
        assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0), "pixel {p:?}");
    }
    img
}

const MIRRORS: &str = "[material.m]\nreflect = 1\n\
    [[plane]]\npoint = [0, 0, -1]\nnormal = [0, 0, 1]\nmaterial = \"m\"\n\
    [[plane]]\npoint = [0, 0, 1]\nnormal = [0, 0, -1]\nmaterial = \"m\"\n\
    [[point_light]]\nposition = [0, 0.5, 0]\n";

#[test]
fn item1_deep_whitted_recursion_neither_overflows_nor_is_accepted_past_the_limit() {
    let d = tmp("depth");
    // the deepest allowed tree between two facing mirrors renders (no recursion on the stack)
    let s = format!("{CAMERA}[render]\nresolution = [16, 16]\nmax_depth = 1024\n{MIRRORS}");
    std::fs::write(d.join("ok.toml"), s).unwrap();
    let out = run(&d, &["render", "ok.toml", "-o", "ok.exr", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_clean_exr(&d.join("ok.exr"));
    // and past it, a clear error at the value
    let s = format!("{CAMERA}[render]\nresolution = [16, 16]\nmax_depth = 5000\n{MIRRORS}");
    std::fs::write(d.join("deep.toml"), s).unwrap();
    let out = run(&d, &["render", "deep.toml", "-o", "deep.exr"]);
    assert_bad(&out, &["deep.toml:7:13", "1 to 1024", "5000"]);
    assert!(!d.join("deep.exr").exists());
}

#[test]
fn item2_huge_exposure_is_refused_and_no_pixel_is_nan() {
    let d = tmp("exposure");
    for e in ["1000", "65536", "-1000"] {
        let s = format!("{CAMERA}[output]\nexposure = {e}\n");
        std::fs::write(d.join("s.toml"), s).unwrap();
        let out = run(&d, &["render", "s.toml", "-o", "o.exr"]);
        assert_bad(&out, &["s.toml:6:12", "-64 to 64", e]);
    }
    // the largest exposure on a black-and-bright image: no NaN (black times 2^64 is black)
    let s = format!(
        "{CAMERA}[render]\nresolution = [8, 8]\n[output]\nexposure = 64\n\
         [world]\nbackground = 1e30\n[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\n"
    );
    let img = render_ok(&d, &s);
    // (the film holds a sample's radiance up to 2^60, 1.2e18: film::FIXED_MAX; 2^60 * 2^64)
    assert_eq!(
        img.get(0, 0),
        [2f32.powi(124); 3],
        "1e30, clipped by the film, * 2^64"
    );
}

const EMPTY_HDR: &[u8] = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 0 +X 0\n";

#[test]
fn item3_an_image_without_pixels_is_an_error_as_sky_and_as_texture() {
    let d = tmp("empty-hdr");
    std::fs::write(d.join("empty.hdr"), EMPTY_HDR).unwrap();
    let sky = format!("{CAMERA}[world]\nenvironment = \"empty.hdr\"\n");
    let tex = format!(
        "{CAMERA}[render]\nresolution = [4, 4]\n[image_texture.t]\nfile = \"empty.hdr\"\n\
         [material.a]\ntexture = \"t\"\n[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"a\"\n"
    );
    for (name, s, at) in [("sky", sky, "s.toml:6:15"), ("tex", tex, "s.toml:8:8")] {
        std::fs::write(d.join("s.toml"), s).unwrap();
        for cmd in [
            &["check", "s.toml"][..],
            &["render", "s.toml", "-o", "o.png"],
        ] {
            let out = run(&d, cmd);
            assert_bad(&out, &[at, "empty.hdr", "0x0"]);
        }
        assert!(!d.join("o.png").exists(), "{name}");
    }
}

#[test]
fn item4_item5_sample_counts_and_filter_widths_have_limits() {
    let d = tmp("counts");
    std::fs::write(
        d.join("s.toml"),
        format!("{CAMERA}[render]\nresolution = [4, 4]\n"),
    )
    .unwrap();
    // (a usage error: clap's message and exit code 2)
    for sampler in ["stratified", "sobol", "independent"] {
        let out = run(
            &d,
            &[
                "render",
                "s.toml",
                "-o",
                "o.png",
                "--spp",
                "4294967295",
                "--sampler",
                sampler,
            ],
        );
        assert_eq!(out.status.code(), Some(2));
        let err = stderr(&out);
        assert!(
            err.contains("--spp") && err.contains("4294967295") && err.contains("16777216"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    let cases = [
        (
            "[render]\nspp = 4294967295\n",
            "s.toml:6:7",
            "1 to 16777216",
        ),
        ("[render]\nspp = 16777217\n", "s.toml:6:7", "1 to 16777216"),
        (
            "[render]\nfilter = { kind = \"box\", radius = 1e6 }\n",
            "s.toml:6:35",
            "at most 16 pixels",
        ),
    ];
    for (body, at, what) in cases {
        std::fs::write(d.join("s.toml"), format!("{CAMERA}{body}")).unwrap();
        assert_bad(&run(&d, &["check", "s.toml"]), &[at, what]);
    }
    // the largest filter renders
    let s = format!("{CAMERA}[render]\nresolution = [4, 4]\nfilter = {{ kind = \"gaussian\", radius = 16 }}\n[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\n[[point_light]]\nposition = [0, 2, 0]\n");
    render_ok(&d, &s);
}

#[test]
fn item6_bench_counts_have_limits() {
    let d = tmp("bench");
    let mesh = root().join("crates/raydiant/tests/data/mesh/tetra_ascii.ply");
    let mesh = mesh.to_str().unwrap();
    for count in ["18446744073709551615", "0", "16777217"] {
        let out = run(&d, &["bench", "mesh", mesh, "--count", count]);
        assert_eq!(out.status.code(), Some(2), "{count}: {}", stderr(&out));
        assert!(stderr(&out).contains(count), "{}", stderr(&out));
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn item7_the_output_never_replaces_an_input() {
    let d = tmp("inputs");
    let body = format!("{CAMERA}[render]\nresolution = [4, 4]\n");
    // a scene file named like an image, written over by its own name, a ./ spelling and a link
    std::fs::write(d.join("scene.png"), &body).unwrap();
    std::os::unix::fs::symlink(d.join("scene.png"), d.join("link.png")).unwrap();
    for out_name in ["scene.png", "./scene.png", "link.png"] {
        let out = run(&d, &["render", "scene.png", "-o", out_name]);
        assert_bad(&out, &[out_name, "is an input of the render"]);
        assert_eq!(std::fs::read_to_string(d.join("scene.png")).unwrap(), body);
    }
    // a texture and a mesh the scene reads
    std::fs::copy(
        root().join("scenes/textures/bumps-normal.png"),
        d.join("t.png"),
    )
    .unwrap();
    std::fs::copy(
        root().join("crates/raydiant/tests/data/mesh/tetra_ascii.ply"),
        d.join("m.ply"),
    )
    .unwrap();
    let s = format!(
        "{body}[image_texture.t]\nfile = \"t.png\"\n[material.a]\ntexture = \"t\"\n\
         [[mesh]]\nfile = \"m.ply\"\nmaterial = \"a\"\n"
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    let before = std::fs::read(d.join("t.png")).unwrap();
    assert_bad(
        &run(&d, &["render", "s.toml", "-o", "t.png"]),
        &["t.png", "input"],
    );
    assert_eq!(std::fs::read(d.join("t.png")).unwrap(), before);
    // (the extension is not .ply, so the format check would refuse it anyway: use a hard link
    // with an image's name)
    std::fs::hard_link(d.join("m.ply"), d.join("mesh-link.ppm")).unwrap();
    assert_bad(
        &run(&d, &["render", "s.toml", "-o", "mesh-link.ppm"]),
        &["mesh-link.ppm", "input"],
    );
    let out = run(&d, &["render", "s.toml", "-o", "fine.png", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn item8_a_read_only_output_is_not_replaced_for_a_user_who_may_not_write_it() {
    // as root every file is writable, so run the binary as nobody
    let setpriv = Path::new("/usr/bin/setpriv");
    assert!(
        setpriv.exists(),
        "setpriv (util-linux) is needed for this test"
    );
    let d = tmp("readonly");
    std::fs::write(
        d.join("s.toml"),
        format!("{CAMERA}[render]\nresolution = [4, 4]\n"),
    )
    .unwrap();
    std::fs::write(d.join("ro.png"), b"keep me").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(d.join("ro.png"), std::fs::Permissions::from_mode(0o444)).unwrap();
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o777)).unwrap();
    // (a copy of the binary in the world-readable folder: the build's own folder may lie under
    // one that user cannot enter)
    let bin = d.join("raydiant");
    std::fs::copy(env!("CARGO_BIN_EXE_raydiant"), &bin).unwrap();
    std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).unwrap();
    let as_nobody = |out_name: &str| {
        Command::new(setpriv)
            .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
            .arg(&bin)
            .args(["render", "s.toml", "-o", out_name, "--quiet"])
            .current_dir(&d)
            .output()
            .expect("runs")
    };
    let out = as_nobody("ro.png");
    assert_bad(&out, &["ro.png", "not writable"]);
    assert_eq!(std::fs::read(d.join("ro.png")).unwrap(), b"keep me");
    // the same user may write a new file there, and a writable one is replaced
    let out = as_nobody("new.png");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // root may write the read-only file, as cp would
    let out = run(&d, &["render", "s.toml", "-o", "ro.png", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_ne!(std::fs::read(d.join("ro.png")).unwrap(), b"keep me");
}

#[test]
fn item9_a_full_disk_is_bad_output_for_every_format_and_leaves_nothing() {
    // a file-size limit of 1 block, with SIGXFSZ ignored so that the write fails with EFBIG
    let d = tmp("full");
    std::fs::write(
        d.join("s.toml"),
        format!(
            "{CAMERA}[render]\nresolution = [256, 256]\n[world]\nbackground = [0.3, 0.6, 0.9]\n"
        ),
    )
    .unwrap();
    for name in ["o.exr", "o.png", "o.hdr", "o.ppm"] {
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f 1; exec \"$0\" render s.toml -o {name} --quiet"
            ))
            .arg(env!("CARGO_BIN_EXE_raydiant"))
            .current_dir(&d)
            .output()
            .expect("runs");
        assert_bad(&out, &["cannot write the output image", name, "too large"]);
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "s.toml")
            .collect();
        assert!(left.is_empty(), "{name}: left behind {left:?}");
    }
}

#[test]
fn item9_output_path_errors_keep_their_context() {
    let d = tmp("outpath");
    std::fs::write(d.join("s.toml"), CAMERA).unwrap();
    let out = run(&d, &["render", "s.toml", "-o", "no/such/dir/o.png"]);
    assert_bad(
        &out,
        &[
            "bad input: cannot write the output image: no/such/dir/o.png",
            "No such file",
        ],
    );
    std::fs::create_dir(d.join("dir.png")).unwrap();
    assert_bad(
        &run(&d, &["render", "s.toml", "-o", "dir.png"]),
        &["dir.png", "is a directory"],
    );
}

#[test]
fn item9_compare_says_bad_input_for_bad_images_and_refuses_nan() {
    let d = tmp("compare");
    let good = d.join("good.exr");
    let img = |v: f32| raydiant::Image {
        width: 2,
        height: 2,
        pixels: vec![[v; 3]; 4],
    };
    let linear = raydiant::image_io::OutputSettings::default();
    raydiant::write_image(&img(0.5), &good, &linear).unwrap();
    std::fs::write(d.join("text.exr"), "not an image").unwrap();
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(d.join("trunc.exr"), &bytes[..bytes.len() / 2]).unwrap();
    for (bad, what) in [
        ("missing.exr", "No such file"),
        ("text.exr", "not a readable OpenEXR"),
        ("trunc.exr", "not a readable OpenEXR"),
    ] {
        assert_bad(&run(&d, &["compare", bad, "good.exr"]), &[bad, what]);
        assert_bad(&run(&d, &["compare", "good.exr", bad]), &[bad, what]);
    }
    // an image holding NaN (written by the exr crate directly: raydiant never writes one)
    exr::prelude::write_rgb_file(d.join("nan.exr"), 2, 2, |x, _| {
        if x == 1 {
            (f32::NAN, 0.0, 0.0)
        } else {
            (0.5, 0.5, 0.5)
        }
    })
    .unwrap();
    assert_bad(
        &run(&d, &["compare", "nan.exr", "good.exr"]),
        &["nan.exr", "pixel (1, 0)", "NaN"],
    );
    let out = run(&d, &["compare", "good.exr", "good.exr"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("rmse 0.00000"));
}

#[test]
fn compare_leaves_out_the_pixels_around_an_excluded_one() {
    // a reference with a light in pixel (1, 1); a render whose light fell into (2, 1)
    let d = tmp("compare-margin");
    let linear = raydiant::image_io::OutputSettings::default();
    let img = |bright: usize| raydiant::Image {
        width: 4,
        height: 4,
        pixels: (0..16)
            .map(|i| if i == bright { [100.0; 3] } else { [0.5; 3] })
            .collect(),
    };
    raydiant::write_image(&img(5), &d.join("ref.exr"), &linear).unwrap();
    raydiant::write_image(&img(6), &d.join("img.exr"), &linear).unwrap();
    let stdout = |args: &[&str]| {
        let out = run(&d, args);
        assert_eq!(out.status.code(), Some(0), "{out:?}");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let near = stdout(&["compare", "img.exr", "ref.exr", "--exclude-above", "10"]);
    assert!(
        near.contains("over 15 pixels") && !near.contains("rmse 0.00000"),
        "{near}"
    );
    let margin = [
        "compare",
        "img.exr",
        "ref.exr",
        "--exclude-above",
        "10",
        "--exclude-margin",
        "1",
    ];
    let out = stdout(&margin);
    assert!(
        out.contains("over 7 pixels") && out.contains("rmse 0.00000"),
        "{out}"
    );
}

#[test]
fn item9_messages_name_the_place() {
    let d = tmp("places");
    // invalid UTF-8 on line 5
    let mut bytes = CAMERA.as_bytes().to_vec();
    bytes.extend_from_slice(b"[render]\nseed = 1 # caf\xe9\n");
    std::fs::write(d.join("s.toml"), bytes).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &["s.toml:6:15", "not UTF-8", "0xe9"],
    );
    // camera errors at their key
    let cases = [
        (
            "position = [0, 0, 0]\nlook_at = [0, 0, 0]\nfov = 40\n",
            "s.toml:3:11",
            "look_at is the camera's position",
        ),
        (
            "position = [0, 0, 0]\nlook_at = [0, 1, 0]\nfov = 40\n",
            "s.toml:3:11",
            "up is parallel",
        ),
        (
            "position = [0, 0, 0]\nlook_at = [0, 0, 1]\nup = [0, 0, 2]\nfov = 40\n",
            "s.toml:4:6",
            "up is parallel",
        ),
        (
            "position = [0, 0, 0]\nlook_at = [0, 0, 1]\nfov = 200\n",
            "s.toml:4:7",
            "fov",
        ),
        (
            "position = [-1e38, 0, 0]\nlook_at = [3e38, 0, 0]\nfov = 40\n",
            "s.toml:3:11",
            "too far apart",
        ),
    ];
    for (camera, at, what) in cases {
        std::fs::write(d.join("s.toml"), format!("[camera]\n{camera}")).unwrap();
        assert_bad(&run(&d, &["check", "s.toml"]), &[at, what]);
    }
    // a camera far out is fine where its view direction is
    std::fs::write(
        d.join("s.toml"),
        "[camera]\nposition = [-1e38, 0, 0]\nlook_at = [0, 0, 0]\nfov = 40\n",
    )
    .unwrap();
    assert_eq!(run(&d, &["check", "s.toml"]).status.code(), Some(0));
    // an overflowing scale is not called singular
    let s = format!(
        "{CAMERA}[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\ntransform = [{{ scale = 1e30 }}]\n"
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    let out = run(&d, &["check", "s.toml"]);
    assert_bad(&out, &["s.toml:8:13", "overflows"]);
    assert!(!stderr(&out).contains("singular"));
    let s = format!("{CAMERA}[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\ntransform = [{{ scale = [1, 1e-30, 1] }}]\n");
    std::fs::write(d.join("s.toml"), s).unwrap();
    assert_bad(&run(&d, &["check", "s.toml"]), &["s.toml:8:13", "singular"]);
}

/// A scene with one mesh, `m.ply`, written from `ply`.
fn ply_scene(d: &Path, ply: &str) -> Output {
    std::fs::write(d.join("m.ply"), ply).unwrap();
    std::fs::write(
        d.join("s.toml"),
        format!("{CAMERA}[[mesh]]\nfile = \"m.ply\"\n"),
    )
    .unwrap();
    run(d, &["check", "s.toml"])
}

#[test]
fn item9_item11_ply_errors_are_one_line_and_missing_parts_are_errors() {
    let d = tmp("ply");
    let head = "ply\nformat ascii 1.0\nelement vertex 3\n";
    let faces = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    // no x property
    let out = ply_scene(
        &d,
        &format!("{head}property float y\nproperty float z\n{faces}0 0\n1 0\n0 1\n3 0 1 2\n"),
    );
    assert_bad(&out, &["s.toml:6:8", "m.ply", "no 'x' property"]);
    // float indices
    let out = ply_scene(
        &d,
        &format!("{head}property float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
    );
    assert_bad(&out, &["m.ply", "indices must be integers"]);
    // parser errors that come over several lines
    for bad in [
        "ply\nformat ascii 1.0\nelement vertex x\nend_header\n",
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x01\x02",
        &format!("{head}property float x\nproperty float y\nproperty float z\n{faces}0 0 0\n1 0\n"),
    ] {
        assert_bad(&ply_scene(&d, bad), &["m.ply"]);
    }
}

#[test]
fn item10_large_counts_end_quickly() {
    let d = tmp("hangs");
    // an area light's feelers have a limit (and the largest renders at 4x4)
    let light = |n: u32| {
        format!(
            "{CAMERA}[render]\nresolution = [4, 4]\n\
             [material.lamp]\nemission = 1\n[[quad]]\nname = \"lamp\"\ncorner = [-1, 2, -4]\n\
             edge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nmaterial = \"lamp\"\n\
             [[plane]]\npoint = [0, -1, 0]\nnormal = [0, 1, 0]\n\
             [[area_light]]\nobject = \"lamp\"\nsamples = {n}\n"
        )
    };
    std::fs::write(d.join("s.toml"), light(65536)).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &["s.toml:20:11", "1 to 256", "65536"],
    );
    render_ok(&d, &light(256));
    // Heckbert's scene 360 deep: its glass ball's tree is cut by weight, not traced 2^360 times
    let h = std::fs::read_to_string(root().join("scenes/heckbert.toml"))
        .unwrap()
        .replace("max_depth = 3 ", "max_depth = 360 ");
    assert!(h.contains("max_depth = 360"));
    std::fs::write(d.join("h.toml"), h).unwrap();
    let out = run_in(
        &d,
        &[
            "render",
            "h.toml",
            "--resolution",
            "16x16",
            "-o",
            "h.exr",
            "--quiet",
        ],
        Duration::from_secs(30),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert_clean_exr(&d.join("h.exr"));
    // coefficients summing to 2 per level: the tree is cut at its ray budget, with a warning
    let s = format!(
        "{CAMERA}[render]\nresolution = [16, 16]\nmax_depth = 1024\n[material.g]\nreflect = 1\ntransmit = 1\nior = 1.5\n\
         [[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"g\"\n\
         [[sphere]]\ncenter = [0, 0, 0]\nradius = 10\nmaterial = \"g\"\n"
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    let out = run_in(
        &d,
        &["render", "s.toml", "-o", "o.exr"],
        Duration::from_secs(30),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("ray trees of more than 4096 rays"),
        "{}",
        stderr(&out)
    );
    assert_clean_exr(&d.join("o.exr"));
}

/// `n` blend materials, each of the one before it and a base: a chain `n` deep.
fn blend_chain(n: usize) -> String {
    let mut s = format!("{CAMERA}[render]\nresolution = [4, 4]\n[material.m0]\ncolor = 0.5\n");
    for i in 1..n {
        s += &format!(
            "[material.m{i}]\ntype = \"blend\"\na = \"m{}\"\nb = \"m0\"\n",
            i - 1
        );
    }
    s + &format!(
        "[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"m{}\"\n",
        n - 1
    )
}

#[test]
fn item10_material_chains_are_checked_in_linear_time() {
    let d = tmp("chains");
    // 10,000 chained blends: refused for their depth, at once
    std::fs::write(d.join("s.toml"), blend_chain(10_000)).unwrap();
    let out = run_in(&d, &["check", "s.toml"], Duration::from_secs(20));
    assert_bad(&out, &["nests", "at most 8"]);
    std::fs::write(d.join("s.toml"), blend_chain(10)).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &["m9", "9 levels deep", "at most 8"],
    );
    // 8 levels render with both integrators, and so do 8 levels of blends of two blends (256
    // BSDFs per hit: the reason for the limit)
    std::fs::write(d.join("s.toml"), blend_chain(9)).unwrap();
    let mut doubled =
        format!("{CAMERA}[render]\nresolution = [4, 4]\nspp = 4\n[material.m0]\ncolor = 0.5\n");
    for i in 1..9 {
        doubled += &format!(
            "[material.m{i}]\ntype = \"blend\"\na = \"m{0}\"\nb = \"m{0}\"\n",
            i - 1
        );
    }
    doubled += "[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"m8\"\n";
    std::fs::write(d.join("doubled.toml"), doubled).unwrap();
    for scene in ["s.toml", "doubled.toml"] {
        for i in ["whitted", "path"] {
            let args = ["render", scene, "-o", "o.exr", "--integrator", i, "--quiet"];
            let out = run(&d, &args);
            assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
            assert_clean_exr(&d.join("o.exr"));
        }
    }
    // a stray reference on a material that reads none is no cycle: it is a key not read
    let s = format!("{CAMERA}[material.d]\ntype = \"diffuse\"\nfront = \"d\"\n");
    std::fs::write(d.join("s.toml"), s).unwrap();
    let out = run(&d, &["check", "s.toml"]);
    assert_bad(
        &out,
        &[
            "s.toml:7:1",
            "\"front\" is not read by a \"diffuse\" material",
        ],
    );
    assert!(!stderr(&out).contains("contains itself"));
    // a real cycle, named
    let s = format!(
        "{CAMERA}[material.a]\ntype = \"blend\"\na = \"b\"\nb = \"b\"\n\
         [material.b]\ntype = \"two_sided\"\nfront = \"a\"\nback = \"a\"\n"
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &["contains itself", "a -> b -> a"],
    );
}

#[test]
fn item11_negative_and_nan_radiance_in_images() {
    let d = tmp("radiance");
    exr::prelude::write_rgb_file(d.join("neg.exr"), 4, 2, |x, y| {
        if (x, y) == (3, 1) {
            (-1.2, 0.5, 0.5)
        } else {
            (0.5, 0.5, 0.5)
        }
    })
    .unwrap();
    exr::prelude::write_rgb_file(d.join("nan.exr"), 4, 2, |x, _| {
        if x == 2 {
            (0.5, f32::NAN, 0.5)
        } else {
            (0.5, 0.5, 0.5)
        }
    })
    .unwrap();
    let sky = |f: &str| {
        format!("{CAMERA}[render]\nresolution = [8, 8]\n[world]\nenvironment = \"{f}\"\n")
    };
    std::fs::write(d.join("s.toml"), sky("neg.exr")).unwrap();
    let out = run(&d, &["render", "s.toml", "-o", "o.exr", "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("warning: ") && err.contains("neg.exr") && err.contains("clamped"),
        "{err}"
    );
    assert!(err.contains("-1.2") && err.contains("(3, 1)"), "{err}");
    assert_clean_exr(&d.join("o.exr"));
    std::fs::write(d.join("s.toml"), sky("nan.exr")).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &["s.toml:8:15", "nan.exr", "pixel (2, 0)", "NaN"],
    );
    // the same image as a texture on the path tracer
    let s = format!(
        "{CAMERA}[render]\nresolution = [8, 8]\nintegrator = \"path\"\n[world]\nbackground = 1\n\
         [image_texture.t]\nfile = \"neg.exr\"\n[material.a]\ntype = \"diffuse\"\ntexture = \"t\"\n\
         [[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"a\"\n"
    );
    render_ok(&d, &s);
}

#[test]
fn environment_filter_and_frame_are_checked() {
    let d = tmp("env-frame");
    exr::prelude::write_rgb_file(d.join("sky.exr"), 4, 2, |x, _| (0.5, 0.1 * x as f32, 0.5))
        .unwrap();
    let sky = |extra: &str| {
        format!(
            "{CAMERA}[render]\nresolution = [4, 4]\n[world]\nenvironment = \"sky.exr\"\n{extra}"
        )
    };
    std::fs::write(d.join("s.toml"), sky("environment_filter = \"cubic\"\n")).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &[
            "s.toml:9:22",
            "environment_filter",
            "\"cubic\"",
            "bilinear_poles",
        ],
    );
    std::fs::write(
        d.join("s.toml"),
        sky("environment_transform = [{ rotate_y = 30 }, { scale = 2 }]\n"),
    )
    .unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &[
            "s.toml:9:25",
            "environment_transform",
            "must be a rotation",
            "determinant 8",
        ],
    );
    std::fs::write(
        d.join("s.toml"),
        sky("environment_filter = \"bilinear\"\nenvironment_transform = [{ rotate = { axis = [1, 1, 0], degrees = 40 } }]\n"),
    )
    .unwrap();
    render_ok(&d, &std::fs::read_to_string(d.join("s.toml")).unwrap());
}

#[test]
fn a_bump_map_needs_a_shape_that_knows_dp_dv() {
    let d = tmp("bump-shape");
    let scene = |shape: &str| {
        format!(
            "{CAMERA}[render]\nresolution = [4, 4]\n[checker.h]\neven = 0\nodd = 1\n\
             [material.b]\ntype = \"diffuse\"\nbump_map = \"h\"\nbump_scale = 0.1\n{shape}"
        )
    };
    std::fs::write(
        d.join("s.toml"),
        scene("[[sphere]]\ncenter = [0, 0, -3]\nradius = 1\nmaterial = \"b\"\n"),
    )
    .unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml"]),
        &[
            "s.toml:14:1",
            "bump map needs the surface's dp/dv",
            "quads, triangles and meshes",
        ],
    );
    render_ok(
        &d,
        &scene(
            "[[quad]]\ncorner = [-1, -1, -3]\nedge_u = [2, 0, 0]\nedge_v = [0, 2, 0]\nmaterial = \"b\"\n",
        ),
    );
}

#[test]
fn item11_rgbe_signature_is_read() {
    let d = tmp("rgbe");
    // a 2x1 flat RGBE image under Mitsuba's signature: (0.5, 0.25, 0.125) in every pixel
    let mut hdr = b"#?RGBE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 2\n".to_vec();
    hdr.extend_from_slice(&[128, 64, 32, 128, 128, 64, 32, 128]);
    std::fs::write(d.join("sky.hdr"), &hdr).unwrap();
    let s = format!("{CAMERA}[render]\nresolution = [2, 2]\n[world]\nenvironment = \"sky.hdr\"\n");
    let img = render_ok(&d, &s);
    for p in &img.pixels {
        assert_eq!(*p, [0.5, 0.25, 0.125]);
    }
}

#[test]
fn item11_bench_refuses_bad_ray_dumps() {
    let d = tmp("dumps");
    let mesh = root().join("crates/raydiant/tests/data/mesh/tetra_ascii.ply");
    let write = |set: &str, org: &[f32], dir: &[f32]| {
        let b = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let n = org.len() / 3;
        std::fs::write(d.join(format!("tetra_ascii_{set}_org.f32")), b(org)).unwrap();
        std::fs::write(d.join(format!("tetra_ascii_{set}_dir.f32")), b(dir)).unwrap();
        std::fs::write(d.join(format!("tetra_ascii_{set}_t.f32")), b(&vec![1.0; n])).unwrap();
        let prim: Vec<u8> = (0..n).flat_map(|_| (-1i32).to_le_bytes()).collect();
        std::fs::write(d.join(format!("tetra_ascii_{set}_primid.i32")), prim).unwrap();
    };
    let args = [
        "bench",
        "mesh",
        mesh.to_str().unwrap(),
        "--rays",
        d.to_str().unwrap(),
    ];
    write("primary", &[0.0, 0.0, -5.0], &[0.0, 0.0, 0.0]);
    write("incoherent", &[0.0, 0.0, -5.0], &[0.0, 0.0, 1.0]);
    assert_bad(
        &run(&d, &args),
        &["primary_dir.f32", "ray 0", "zero or not finite"],
    );
    write("primary", &[0.0, 0.0, -5.0], &[f32::NAN, 0.0, 1.0]);
    assert_bad(&run(&d, &args), &["primary_dir.f32", "ray 0"]);
    write("primary", &[], &[]);
    assert_bad(&run(&d, &args), &["no rays"]);

    // feelers: the incoherent rays with lengths and Embree's answers written beside them
    // (bench/embree_occluded.py): checked, then timed and compared with the answers
    write("primary", &[0.2, 0.2, -5.0], &[0.0, 0.0, 1.0]);
    write(
        "incoherent",
        &[0.2, 0.2, -5.0, 0.2, 0.2, -5.0],
        &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
    );
    let feel = |lengths: &[f32], answers: &[u8]| {
        let b: Vec<u8> = lengths.iter().flat_map(|x| x.to_le_bytes()).collect();
        std::fs::write(d.join("tetra_ascii_incoherent_dist.f32"), b).unwrap();
        std::fs::write(d.join("tetra_ascii_incoherent_occluded.u8"), answers).unwrap();
    };
    feel(&[10.0], &[1]);
    assert_bad(
        &run(&d, &args),
        &[
            "incoherent_occluded.u8",
            "1 lengths and 1 answers for 2 rays",
        ],
    );
    feel(&[10.0, -1.0], &[1, 0]);
    assert_bad(
        &run(&d, &args),
        &[
            "incoherent_dist.f32",
            "ray 1",
            "-1 is not a positive number",
        ],
    );
    // the face at z = 0 is 5 along: the feeler of length 10 is blocked, that of length 1 not
    feel(&[10.0, 1.0], &[1, 0]);
    let json = [&args[..], &["--json", "--repeat", "1"]].concat();
    let out = run(&d, &json);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("\"occluded_fraction\": 0.50000"), "{text}");
    assert!(text.contains("\"occluded_agreement\": 1.000000"), "{text}");
    feel(&[10.0, 1.0], &[0, 0]);
    let text = String::from_utf8_lossy(&run(&d, &json).stdout).to_string();
    assert!(text.contains("\"occluded_agreement\": 0.500000"), "{text}");
}

#[test]
fn item11_a_device_is_not_read_for_ever() {
    let d = tmp("devzero");
    let out = run_in(&d, &["check", "/dev/zero"], Duration::from_secs(30));
    assert_bad(&out, &["/dev/zero", "larger than 64 MiB"]);
    // a mesh or image that is a device
    std::os::unix::fs::symlink("/dev/zero", d.join("z.obj")).unwrap();
    std::fs::write(
        d.join("s.toml"),
        format!("{CAMERA}[[mesh]]\nfile = \"z.obj\"\n"),
    )
    .unwrap();
    let out = run_in(&d, &["check", "s.toml"], Duration::from_secs(30));
    assert_bad(&out, &["z.obj", "not a regular file"]);
}

#[test]
fn item12_one_obj_material_for_every_face_is_used() {
    let d = tmp("usemtl");
    std::fs::write(d.join("red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    std::fs::write(
        d.join("red.obj"),
        "mtllib red.mtl\nv -1 -1 -3\nv 1 -1 -3\nv 0 1 -3\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    let s = format!(
        "{CAMERA}[render]\nresolution = [9, 9]\n[world]\nambient_light = 1\n[[mesh]]\nfile = \"red.obj\"\n"
    );
    let img = render_ok(&d, &s);
    // the centre sees the triangle by its ambient term: red, not the default grey
    let c = img.get(4, 4);
    assert!(c[0] > 0.9 && c[1] == 0.0 && c[2] == 0.0, "{c:?}");
    // the MTL file is an input too
    std::fs::hard_link(d.join("red.mtl"), d.join("mtl-link.png")).unwrap();
    assert_bad(
        &run(&d, &["render", "s.toml", "-o", "mtl-link.png"]),
        &["mtl-link.png", "is an input of the render (", "red.mtl)"],
    );
}

#[test]
fn photon_counts_and_radii_out_of_range_are_errors_at_the_value() {
    let d = tmp("photons");
    for (key, value, want) in [
        ("photons", "0", "1 to 67108864"),
        ("caustic_photons", "0", "1 to 16777216"),
        ("photon_k", "0", "1 to 4096"),
        ("photon_k", "5000", "1 to 4096"),
        ("photon_radius", "-1", "positive"),
        ("photon_radius", "0", "positive"),
    ] {
        let s = format!("{CAMERA}[render]\nintegrator = \"photon\"\n{key} = {value}\n");
        std::fs::write(d.join("s.toml"), s).unwrap();
        let out = run(&d, &["render", "s.toml", "-o", "o.exr"]);
        assert_bad(&out, &["s.toml:7:", want, value]);
        assert!(!d.join("o.exr").exists());
    }
    // past what one map may be emitted for: an error before any photon is traced
    let s = format!("{CAMERA}[render]\nintegrator = \"photon\"\nphotons = 20000000\n[[point_light]]\nposition = [0, 1, 0]\n");
    std::fs::write(d.join("s.toml"), s).unwrap();
    let out = run(&d, &["render", "s.toml", "-o", "o.exr"]);
    assert_bad(&out, &["photons 20000000", "16777216"]);
}

#[test]
fn the_shapes_of_expressions_profiles_fields_csg_and_terrain_refuse_what_they_cannot_be() {
    let d = tmp("new-shapes");
    let ball = "[[sphere]]\nname = \"a\"\ncenter = [0, 0, -3]\nradius = 1\n";
    for (body, needles) in [
        (
            "[[implicit]]\nf = \"x^2 + cot(y)\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n".to_string(),
            &["s.toml:6:", "unknown function \"cot\""][..],
        ),
        (
            "[[implicit]]\nf = \"x / (1 - 1)\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n".to_string(),
            &["s.toml:6:", "division by zero"][..],
        ),
        (
            "[[implicit]]\nf = \"x + y\"\n".to_string(),
            &["s.toml:5:1", "needs its box"][..],
        ),
        (
            "[[lathe]]\npoints = [[0.5, 0], [0.5, 1], [-0.2, 2], [0.5, 3]]\n".to_string(),
            &["s.toml:5:1", "radius -0.2", "crosses the axis"][..],
        ),
        (
            "[[blob]]\nthreshold = -1\ncomponents = [{ center = [0, 0, -3], radius = 1, strength = 1 }]\n"
                .to_string(),
            &["s.toml:6:", "-1"][..],
        ),
        (
            "[[blob]]\nthreshold = 0.5\ncomponents = []\n".to_string(),
            &["s.toml:", "component"][..],
        ),
        (
            "[[heightfield]]\nmin = [-1, 0, -1]\nmax = [1, 1, 1]\nnoise = \"ridged\"\noctaves = 0\n"
                .to_string(),
            &["s.toml:9:11", "octaves 0"][..],
        ),
        (
            "[[heightfield]]\nmin = [-1, 0, -1]\nmax = [1, 1, 1]\nimage = \"nowhere.png\"\n"
                .to_string(),
            &["s.toml:8:9", "nowhere.png"][..],
        ),
        (
            format!("{ball}[[csg]]\nop = \"union\"\nchildren = [\"a\"]\n"),
            &["s.toml:11:12", "a union of 1 child"][..],
        ),
        (
            format!("{ball}[[quad]]\nname = \"q\"\ncorner = [0, 0, -2]\nedge_u = [1, 0, 0]\nedge_v = [0, 1, 0]\n[[csg]]\nop = \"difference\"\nchildren = [\"a\", \"q\"]\n"),
            &["s.toml:", "child \"q\" is a quad, an open surface"][..],
        ),
    ] {
        std::fs::write(d.join("s.toml"), format!("{CAMERA}{body}")).unwrap();
        let out = run(&d, &["render", "s.toml", "-o", "o.exr"]);
        assert_bad(&out, needles);
        assert!(!d.join("o.exr").exists());
    }
}

#[test]
fn gltf_errors_name_the_element_and_leave_no_image() {
    let d = tmp("gltf");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../raydiant/tests/data/gltf/Box");
    for f in ["Box.gltf", "Box0.bin"] {
        std::fs::copy(src.join(f), d.join(f)).unwrap();
    }
    // it renders as it is
    let out = run(
        &d,
        &[
            "render",
            "Box.gltf",
            "-o",
            "o.png",
            "--resolution",
            "16x16",
            "--spp",
            "1",
            "-q",
        ],
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    std::fs::remove_file(d.join("o.png")).unwrap();
    let text = std::fs::read_to_string(d.join("Box.gltf")).unwrap();
    let cases = [
        // the buffer's file is gone
        (
            text.replace("Box0.bin", "gone.bin"),
            vec!["Box.gltf#/buffers/0", "gone.bin"],
        ),
        // an extension that must be read and is not
        (
            text.replacen('{', "{\"extensionsRequired\": [\"KHR_draco_mesh_compression\"], \"extensionsUsed\": [\"KHR_draco_mesh_compression\"],", 1),
            vec!["Box.gltf#/extensionsRequired/0", "KHR_draco_mesh_compression"],
        ),
        // JSON cut short
        (text[..text.len() / 2].to_string(), vec!["Box.gltf:", "not a glTF 2.0 document"]),
    ];
    for (model, needles) in cases {
        std::fs::write(d.join("Box.gltf"), model).unwrap();
        for cmd in [
            &["check", "Box.gltf"][..],
            &["render", "Box.gltf", "-o", "o.png"][..],
        ] {
            assert_bad(&run(&d, cmd), &needles);
        }
        assert!(!d.join("o.png").exists());
    }
    // glTF's options are for glTF
    std::fs::write(d.join("s.toml"), CAMERA).unwrap();
    assert_bad(
        &run(&d, &["check", "s.toml", "--camera", "1"]),
        &["are for glTF models"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}
