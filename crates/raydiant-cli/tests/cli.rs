//! The command line, tested by running the binary: exit codes, messages, and files left behind.

mod common;

use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn raydiant(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raydiant"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh folder for one test, removed when it passes.
fn tmp(name: &str) -> Scratch {
    Scratch::new("cli", name)
}

const CAMERA: &str = "[camera]\nposition = [0, 1, -5]\nlook_at = [0, 0, 0]\nfov = 40\n";

/// Writes `scene.toml` with `body` after a valid camera, renders it, and checks that it fails with
/// exit code 2, a one-line message holding each of `needles`, no panic and no image written.
fn bad_scene(name: &str, body: &str, needles: &[&str]) {
    let d = tmp(name);
    std::fs::write(d.join("scene.toml"), format!("{CAMERA}{body}")).unwrap();
    for cmd in [
        &["check", "scene.toml"][..],
        &["render", "scene.toml", "-o", "out.png"][..],
    ] {
        let out = raydiant(cmd, &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{name}: exit code; stderr: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: panicked: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {err:?} should contain {n:?}");
        }
    }
    assert!(!d.join("out.png").exists(), "{name}: no image written");
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "{name}: only the scene file remains: {leftovers:?}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn malformed_toml() {
    bad_scene(
        "malformed",
        "[[sphere]\ncenter = [0, 0, 0]\n",
        &["scene.toml:5:9", "invalid table header"],
    );
}

#[test]
fn unknown_key() {
    bad_scene(
        "unknown",
        "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\ncolour = 3\n",
        &["scene.toml:8:1", "unknown field `colour`"],
    );
}

#[test]
fn name_that_refers_to_nothing() {
    bad_scene(
        "noname",
        "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"nope\"\n",
        &["scene.toml:8:12", "unknown material \"nope\""],
    );
    bad_scene(
        "nobody",
        "[[point_light]]\nposition = [0, 2, 0]\nbody = \"ghost\"\n",
        &["scene.toml:7:8", "\"ghost\""],
    );
}

#[test]
fn negative_radius() {
    bad_scene(
        "negradius",
        "[[sphere]]\ncenter = [0, 0, 0]\nradius = -1\n",
        &["scene.toml:7:10", "positive", "-1"],
    );
}

#[test]
fn zero_vector() {
    bad_scene(
        "zerovec",
        "[[plane]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n",
        &["scene.toml:7:10", "non-zero", "[0.0, 0.0, 0.0]"],
    );
}

#[test]
fn nan_and_infinity() {
    bad_scene(
        "nan",
        "[[sphere]]\ncenter = [0, nan, 0]\nradius = 1\n",
        &["scene.toml:6:10", "finite", "NaN"],
    );
    bad_scene(
        "inf",
        "[[sphere]]\ncenter = [0, 0, 0]\nradius = inf\n",
        &["scene.toml:7:10", "inf"],
    );
}

#[test]
fn resolution_zero_and_too_large() {
    bad_scene(
        "res0",
        "[render]\nresolution = [0, 10]\n",
        &["scene.toml:6:14", "0x10"],
    );
    bad_scene(
        "reshuge",
        "[render]\nresolution = [100000, 100000]\n",
        &["scene.toml:6:14", "100000x100000"],
    );
    let d = tmp("resflag");
    std::fs::write(d.join("s.toml"), CAMERA).unwrap();
    for r in ["0x5", "100000x100000", "12", "axb"] {
        let out = raydiant(&["render", "s.toml", "-o", "o.png", "--resolution", r], &d);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--resolution") && err.contains(r), "{err}");
        assert!(!d.join("o.png").exists());
    }
}

#[test]
fn missing_scene_file() {
    let d = tmp("missing");
    let out = raydiant(&["render", "nothere.toml", "-o", "o.png"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("nothere.toml") && err.contains("No such file"),
        "{err}"
    );
    let out = raydiant(&["check", "nothere.toml"], &d);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn output_that_cannot_be_written() {
    let d = tmp("unwritable");
    std::fs::write(d.join("s.toml"), CAMERA).unwrap();
    let out = raydiant(&["render", "s.toml", "-o", "no/such/dir/o.png"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no/such/dir/o.png"), "{err}");
    let out = raydiant(&["render", "s.toml", "-o", "o.gif"], &d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("o.gif") && err.contains("gif"), "{err}");
    let out = raydiant(&["render", "s.toml"], &d);
    assert_eq!(out.status.code(), Some(2), "no output file given");
}

#[test]
fn bad_flag_values_are_usage_errors() {
    let d = tmp("flags");
    std::fs::write(d.join("s.toml"), CAMERA).unwrap();
    for args in [
        ["--spp", "0"],
        ["--threads", "0"],
        ["--seed", "-1"],
        ["--integrator", "mlt"],
        ["--sampler", "halton"],
    ] {
        let mut a = vec!["render", "s.toml", "-o", "o.png"];
        a.extend(args);
        let out = raydiant(&a, &d);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        if args[0] == "--integrator" {
            // the names come from the library's list
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains("whitted") && err.contains("path"), "{err}");
        }
    }
}

#[test]
fn renders_png_and_ppm_with_overrides() {
    let d = tmp("ok");
    let scene = root().join("scenes/whitted.toml");
    let scene = scene.to_str().unwrap();
    for name in ["w.png", "w.ppm"] {
        let out = raydiant(
            &[
                "render",
                scene,
                "-o",
                name,
                "--resolution",
                "40x30",
                "--spp",
                "2",
                "--seed",
                "3",
            ],
            &d,
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("40x30") && err.contains("rays/s"),
            "summary: {err}"
        );
        let (w, h, _) = raydiant::read_rgb8(&d.join(name)).unwrap();
        assert_eq!((w, h), (40, 30));
    }
    let out = raydiant(
        &[
            "render",
            scene,
            "-o",
            "q.png",
            "--resolution",
            "8x8",
            "--quiet",
        ],
        &d,
    );
    assert!(out.status.success());
    assert!(out.stderr.is_empty(), "--quiet prints nothing");
    let out = raydiant(&["check", scene], &d);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok"));
}

#[test]
fn same_bytes_on_one_thread_and_four() {
    let d = tmp("threads");
    let scene = root().join("scenes/shapes.toml");
    let scene = scene.to_str().unwrap();
    for t in ["1", "4"] {
        let out = raydiant(
            &[
                "render",
                scene,
                "-o",
                &format!("t{t}.ppm"),
                "--resolution",
                "64x40",
                "--spp",
                "3",
                "--threads",
                t,
                "-q",
            ],
            &d,
        );
        assert!(out.status.success());
    }
    assert_eq!(
        std::fs::read(d.join("t1.ppm")).unwrap(),
        std::fs::read(d.join("t4.ppm")).unwrap()
    );
}

/// The traversal's SSE path (held to by `RAYDIANT_SIMD=sse`) and the AVX path chosen on a CPU
/// that has AVX give the same bytes: a mesh in a BVH, and the scene of shapes in its own.
#[test]
fn same_bytes_at_every_simd_level() {
    let d = tmp("simd");
    for scene in ["scenes/bunny.toml", "scenes/shapes.toml"] {
        let path = root().join(scene);
        let mut images = Vec::new();
        for level in ["sse", "native"] {
            let out = Command::new(env!("CARGO_BIN_EXE_raydiant"))
                .args([
                    "render",
                    path.to_str().unwrap(),
                    "-o",
                    &format!("{level}.ppm"),
                    "--resolution",
                    "96x72",
                    "--spp",
                    "2",
                    "-q",
                ])
                .env("RAYDIANT_SIMD", level)
                .current_dir(&*d)
                .output()
                .expect("runs");
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            images.push(std::fs::read(d.join(format!("{level}.ppm"))).unwrap());
        }
        assert!(images[0] == images[1], "{scene}: SSE and native differ");
    }
}

#[test]
fn bad_material_models() {
    bad_scene(
        "badtype",
        "[material.m]\ntype = \"velvet\"\n",
        &["scene.toml:6:8", "velvet"],
    );
    bad_scene(
        "blendcycle",
        "[material.a]\ntype = \"blend\"\na = \"b\"\nb = \"b\"\n[material.b]\ntype = \"two_sided\"\nfront = \"a\"\nback = \"a\"\n",
        &["scene.toml:5:1", "material \"a\" contains itself: a -> b -> a"],
    );
    bad_scene(
        "blendref",
        "[material.a]\ntype = \"blend\"\na = \"ghost\"\nb = \"a2\"\n[material.a2]\n",
        &["scene.toml:7:5", "unknown material \"ghost\""],
    );
    bad_scene(
        "blendweight",
        "[material.a]\ntype = \"blend\"\na = \"a2\"\nb = \"a2\"\nweight = 1.5\n[material.a2]\n",
        &["scene.toml:9:10", "weight must be in [0, 1], found 1.5"],
    );
    bad_scene(
        "conductornometal",
        "[material.a]\ntype = \"conductor\"\n",
        &["scene.toml:5:1", "a conductor needs metal"],
    );
}

#[test]
fn one_source_per_parameter_and_one_thing_per_name() {
    // a roughness and a roughness texture: which would be read? (an error at the texture's key)
    bad_scene(
        "rough2",
        "[checker.c]\neven = 1\nodd = 0\n[material.m]\ntype = \"plastic\"\nroughness = 0.3\nroughness_texture = \"c\"\n",
        &["scene.toml:11:21", "give roughness or roughness_texture, not both"],
    );
    // a checker and an image texture of one name
    bad_scene(
        "texname",
        "[checker.t]\neven = 1\nodd = 0\n[image_texture.t]\nfile = \"t.png\"\n",
        &["scene.toml:9:8", "two textures are named \"t\""],
    );
    // two objects of one name: an error at the second name
    bad_scene(
        "objname",
        "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nname = \"s\"\n[[sphere]]\ncenter = [0, 0, 3]\nradius = 1\nname = \"s\"\n",
        &["scene.toml:12:8", "two objects are named \"s\""],
    );
}

#[test]
fn bench_scene_traces_rays_from_inside_the_cornell_box() {
    let d = tmp("bench-scene");
    let scene = root().join("scenes/cornell-box.toml");
    let out = raydiant(
        &[
            "bench",
            "scene",
            scene.to_str().unwrap(),
            "--count",
            "4000",
            "--repeat",
            "1",
            "--threads",
            "1",
            "--json",
        ],
        &d,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let field = |k: &str| -> f64 {
        let at = text.find(&format!("\"{k}\": ")).expect(k) + k.len() + 4;
        let rest = &text[at..];
        rest[..rest.find([',', '}']).unwrap()].parse().unwrap()
    };
    // the box is open at the front only: most rays from inside hit a wall, some leave
    let hit = field("hit_fraction");
    assert!(hit > 0.7 && hit < 1.0, "{text}");
    // a feeler stopping short of the nearest hit meets nothing
    assert_eq!(field("feelers_blocked"), 0.0, "{text}");
    assert!(field("nearest_ns_per_ray") > 0.0 && field("feeler_ns_per_ray") > 0.0);
    assert_eq!(field("rays"), 4000.0);

    // a scene with nothing bounded to trace among is bad input
    std::fs::write(d.join("empty.toml"), CAMERA).unwrap();
    let out = raydiant(&["bench", "scene", "empty.toml"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("empty.toml"));
}

#[test]
fn every_material_key_is_read_by_its_type() {
    // a diffuse material's ior, shininess and roughness would be ignored: each is an error at
    // its key, naming what the type does read
    for key in ["ior = 1.5", "shininess = 20", "roughness = 0.3"] {
        bad_scene(
            "keys",
            &format!("[material.d]\ntype = \"diffuse\"\n{key}\n"),
            &[
                "scene.toml:7:1",
                "is not read by a \"diffuse\" material",
                "(it reads type, emission, emission_texture, normal_map, normal_scale, normal_map_mitsuba, normal_map_flip, normal_map_shadowing, bump_map, bump_scale, absorption, ambient, transmit_shadows, color, texture)",
            ],
        );
    }
    bad_scene(
        "keys-front",
        "[material.d]\ntype = \"diffuse\"\nfront = \"nonexistent\"\n",
        &["scene.toml:7:1", "\"front\""],
    );
    bad_scene(
        "keys-metal",
        "[material.m]\nmetal = \"gold\"\nspecular = 1\n",
        &["scene.toml:7:1", "a conductor (it names a metal)"],
    );
    // what each type reads passes: the classic keys of a blend count (the Whitted integrator
    // shows them), and an untyped material is classic
    let d = tmp("keys-ok");
    let s = format!(
        "{CAMERA}[material.c]\ncolor = 0.5\nspecular = 0.2\nshininess = 30\nreflect = 0.1\n\
         [material.g]\ntype = \"dielectric\"\nior = 1.33\nroughness = 0.1\n\
         [material.b]\ntype = \"blend\"\na = \"c\"\nb = \"g\"\nweight = 0.3\ndiffuse = 0.5\n\
         [material.m]\nmetal = \"gold\"\nroughness = 0.2\n"
    );
    std::fs::write(d.join("s.toml"), s).unwrap();
    let out = raydiant(&["check", "s.toml"], &d);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn renders_and_checks_pbrt_files() {
    let d = tmp("pbrt");
    let scene = root().join("crates/raydiant/tests/data/pbrt/cornell-box.pbrt");
    let s = scene.to_str().unwrap();
    let out = raydiant(&["check", s], &d);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("8 objects, 1 lights") && text.contains("1024x1024 at 64 spp"),
        "{text}"
    );
    let out = raydiant(
        &[
            "render",
            s,
            "-o",
            "cb.png",
            "--resolution",
            "16x16",
            "--spp",
            "2",
            "-q",
        ],
        &d,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(d.join("cb.png").exists());
    // a bad file: exit 2, one line naming the place; --strict turns a warning into that
    std::fs::write(
        d.join("bad.pbrt"),
        "WorldBegin\nShape \"sphere\" \"float radius\" [ 1 2 ]\n",
    )
    .unwrap();
    let out = raydiant(&["render", "bad.pbrt", "-o", "b.png"], &d);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.pbrt:2:16") && err.contains("expects one value"),
        "{err}"
    );
    std::fs::write(
        d.join("warn.pbrt"),
        "Integrator \"mlt\"\nWorldBegin\nShape \"sphere\"\n",
    )
    .unwrap();
    assert!(raydiant(&["check", "warn.pbrt"], &d).status.success());
    let out = raydiant(&["check", "--strict", "warn.pbrt"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("b.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn convert_writes_a_toml_scene_that_renders_the_same_image() {
    let d = tmp("convert");
    let scene = root().join("crates/raydiant/tests/data/pbrt/cornell-box.pbrt");
    let s = scene.to_str().unwrap();
    let out = raydiant(&["convert", s, "-o", "cb.toml"], &d);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listed = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        listed.lines().count(),
        9,
        "8 meshes and the scene: {listed}"
    );
    assert!(d.join("cb-mesh0.ply").exists() && d.join("cb.toml").exists());
    let args = ["--resolution", "20x20", "--spp", "2", "-q"];
    for (input, image) in [(s, "a.exr"), ("cb.toml", "b.exr")] {
        let mut a = vec!["render", input, "-o", image];
        a.extend(args);
        let out = raydiant(&a, &d);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(
        std::fs::read(d.join("a.exr")).unwrap(),
        std::fs::read(d.join("b.exr")).unwrap()
    );
    // bad input: a TOML scene to convert, an output that is not TOML, a bad pbrt file
    for (args, needle) in [
        (
            vec!["convert", "cb.toml", "-o", "x.toml"],
            "convert reads pbrt-v4 files",
        ),
        (vec!["convert", s, "-o", "x.png"], "is a .toml file"),
    ] {
        let out = raydiant(&args, &d);
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains(needle));
    }
    std::fs::write(
        d.join("bad.pbrt"),
        "WorldBegin\nShape \"sphere\" \"float radius\" [ 1 2 ]\n",
    )
    .unwrap();
    let out = raydiant(&["convert", "bad.pbrt", "-o", "bad.toml"], &d);
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.join("bad.toml").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bdpt_writes_each_strategys_image_beside_the_output() {
    let d = tmp("strategies");
    let scene = format!(
        "{CAMERA}[render]\nresolution = [8, 8]\nspp = 2\nmax_depth = 1\nintegrator = \"bdpt\"\nstrategy_images = true\n\
         [material.lamp]\nemission = 5\n[[sphere]]\nname = \"lamp\"\ncenter = [0, 2, 0]\nradius = 0.5\nmaterial = \"lamp\"\n\
         [[area_light]]\nobject = \"lamp\"\n[[plane]]\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\n"
    );
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let out = raydiant(&["render", "s.toml", "-o", "o.exr", "--quiet"], &d);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // depth 0: (0, 2); depth 1: (0, 3), (1, 2), (2, 1)
    for name in [
        "o.exr",
        "o-s0-t2.exr",
        "o-s0-t3.exr",
        "o-s1-t2.exr",
        "o-s2-t1.exr",
    ] {
        assert!(d.join(name).exists(), "{name}");
    }
    assert!(!d.join("o-s1-t1.exr").exists());
    std::fs::remove_dir_all(&d).unwrap();
}
