//! Splitting a render for a farm and merging it back: `render --crop / --tile / --samples`
//! write parts, `merge` joins them into the same bytes as the render on one machine, and
//! refuses parts that do not belong together.

mod common;

use common::Scratch;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn raydiant_env(args: &[&str], dir: &Path, env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_raydiant"));
    c.args(args).current_dir(dir);
    c.env_remove("SLURM_ARRAY_TASK_ID");
    c.env_remove("JOB_COMPLETION_INDEX");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("runs")
}

fn raydiant(args: &[&str], dir: &Path) -> Output {
    raydiant_env(args, dir, &[])
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn bad(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(needle), "{err:?} should contain {needle:?}");
}

/// The Cornell box, small, copied into `d` (with the settings given on the command line).
fn scene(d: &Path) -> String {
    let s = root().join("scenes/cornell-box.toml");
    std::fs::copy(&s, d.join("cb.toml")).unwrap();
    "cb.toml".into()
}

const SMALL: [&str; 4] = ["--resolution", "23x17", "--spp", "6"];

fn render(d: &Path, extra: &[&str], out: &str) -> Output {
    let mut args = vec!["render", "cb.toml", "-q", "-o", out];
    args.extend(SMALL);
    args.extend(extra);
    raydiant(&args, d)
}

#[test]
fn tiles_and_sample_ranges_merge_into_the_bytes_of_one_render() {
    let d = Scratch::new("farm", "merge");
    scene(&d);
    for integrator in ["path", "bdpt"] {
        let i = ["--integrator", integrator];
        ok(&render(&d, &i, "whole.png"));
        ok(&render(&d, &i, "whole.exr"));
        // three tiles by cost, on one and two threads
        let mut parts = Vec::new();
        for t in 0..3 {
            let name = format!("tile{t}.exr");
            let threads = if t == 1 { "1" } else { "2" };
            let tile = format!("{t}/3");
            ok(&render(
                &d,
                &[i[0], i[1], "--tile", &tile, "--threads", threads],
                &name,
            ));
            parts.push(name);
        }
        let mut args = vec!["merge", "-q", "-o", "merged.png"];
        args.extend(parts.iter().map(|s| s.as_str()));
        ok(&raydiant(&args, &d));
        assert!(
            std::fs::read(d.join("merged.png")).unwrap()
                == std::fs::read(d.join("whole.png")).unwrap(),
            "{integrator}: merged tiles differ from the single render"
        );
        // crops crossing the filter's reach, each with two ranges of samples, in reverse
        let mut parts = Vec::new();
        for (k, crop) in ["0,0,23,8", "0,8,10,17", "10,8,23,17"].iter().enumerate() {
            for (j, samples) in ["0..2", "2..6"].iter().enumerate() {
                let name = format!("c{k}s{j}.exr");
                ok(&render(
                    &d,
                    &[i[0], i[1], "--crop", crop, "--samples", samples],
                    &name,
                ));
                parts.push(name);
            }
        }
        parts.reverse();
        let mut args = vec!["merge", "-q", "-o", "merged.exr"];
        args.extend(parts.iter().map(|s| s.as_str()));
        ok(&raydiant(&args, &d));
        assert!(
            std::fs::read(d.join("merged.exr")).unwrap()
                == std::fs::read(d.join("whole.exr")).unwrap(),
            "{integrator}: merged crops and sample ranges differ from the single render"
        );
    }
    // the scheduler's index: Slurm's, then Kubernetes'
    ok(&render(&d, &["--tile", "1/3"], "t1.exr"));
    for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"] {
        let mut args = vec![
            "render", "cb.toml", "-q", "-o", "auto.exr", "--tile", "auto/3",
        ];
        args.extend(SMALL);
        ok(&raydiant_env(&args, &d, &[(var, "1")]));
        let (a, b) = (d.join("auto.exr"), d.join("t1.exr"));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{var}: --tile auto/3 is not tile 1/3"
        );
        std::fs::remove_file(a).unwrap();
    }
}

#[test]
fn parts_that_do_not_belong_together_are_refused() {
    let d = Scratch::new("farm", "refuse");
    scene(&d);
    ok(&render(&d, &["--crop", "0,0,23,9"], "top.exr"));
    ok(&render(&d, &["--crop", "0,9,23,17"], "bottom.exr"));
    ok(&render(&d, &["--crop", "0,5,23,17"], "overlap.exr"));
    ok(&render(
        &d,
        &["--crop", "0,9,23,17", "--seed", "9"],
        "seed.exr",
    ));
    ok(&render(
        &d,
        &["--crop", "0,9,23,17", "--samples", "0..3"],
        "half.exr",
    ));
    std::fs::write(d.join("keep.png"), b"not overwritten").unwrap();
    let merge = |parts: &[&str]| {
        let mut args = vec!["merge", "-o", "keep.png"];
        args.extend(parts);
        raydiant(&args, &d)
    };
    bad(
        &merge(&["top.exr"]),
        "no part holds samples 0.. of pixel (0, 9)",
    );
    bad(
        &merge(&["top.exr", "overlap.exr"]),
        "overlap.exr: its samples 0..6 of pixel (0, 5) overlap those of top.exr",
    );
    bad(
        &merge(&["top.exr", "seed.exr"]),
        "seed.exr: a part of another render than top.exr: its settings",
    );
    bad(
        &merge(&["top.exr", "half.exr"]),
        "no part holds samples 3.. of pixel (0, 9)",
    );
    bad(&merge(&["top.exr", "top.exr"]), "given twice");
    // a part of another scene: the same crop of a scene that differs by one light's colour
    let other = std::fs::read_to_string(d.join("cb.toml"))
        .unwrap()
        .replacen("[material.", "# another scene\n[material.", 1);
    std::fs::write(d.join("other.toml"), other).unwrap();
    let mut args = vec![
        "render",
        "other.toml",
        "-q",
        "-o",
        "other.exr",
        "--crop",
        "0,9,23,17",
    ];
    args.extend(SMALL);
    ok(&raydiant(&args, &d));
    bad(
        &merge(&["top.exr", "other.exr"]),
        "other.exr: a part of another render than top.exr: its scene",
    );
    // a corrupt, a truncated and a foreign file
    let bytes = std::fs::read(d.join("bottom.exr")).unwrap();
    std::fs::write(d.join("cut.exr"), &bytes[..bytes.len() / 2]).unwrap();
    bad(&merge(&["top.exr", "cut.exr"]), "cut.exr");
    ok(&render(&d, &[], "plain.exr"));
    bad(
        &merge(&["top.exr", "plain.exr"]),
        "plain.exr: not a part of a raydiant render",
    );
    assert_eq!(
        std::fs::read(d.join("keep.png")).unwrap(),
        b"not overwritten"
    );
    // and what render refuses
    for (args, needle) in [
        (&["--tile", "9/8"][..], "tile 9/8: the index runs from 0"),
        (
            &["--tile", "0/18"][..],
            "more tiles than the image's 17 rows",
        ),
        (
            &["--tile", "auto/4"][..],
            "neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX",
        ),
        (
            &["--samples", "5..3"][..],
            "samples 5..3 is empty or outside",
        ),
        (
            &["--samples", "0..7"][..],
            "samples 0..7 is empty or outside the 6 samples",
        ),
        (
            &["--crop", "0,0,24,17"][..],
            "crop 0,0,24,17 is empty or outside the 23x17 image",
        ),
        (&["--crop", "3,3,3,9"][..], "crop 3,3,3,9 is empty"),
        (&["--crop", "1,2,3"][..], "four whole numbers"),
    ] {
        bad(&render(&d, args, "new.exr"), needle);
        assert!(!d.join("new.exr").exists());
    }
    bad(
        &render(&d, &["--crop", "0,0,4,4"], "keep.png"),
        "a part of a render (--crop, --tile, --samples) is written as OpenEXR",
    );
    let mut args = vec![
        "render",
        "cb.toml",
        "-q",
        "-o",
        "s.exr",
        "--samples",
        "0..2",
    ];
    args.extend(SMALL);
    args.extend(["--integrator", "sppm"]);
    bad(&raydiant(&args, &d), "splits by crop or tile only");
    assert_eq!(
        std::fs::read(d.join("keep.png")).unwrap(),
        b"not overwritten"
    );
}

#[test]
fn the_kubernetes_manifest_is_an_indexed_job_whose_counts_agree() {
    let path = root().join("deploy/kubernetes/raydiant-farm.json");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).expect("valid JSON");
    let items = m["items"].as_array().expect("a List of items");
    let job = |name: &str| {
        items
            .iter()
            .find(|i| i["kind"] == "Job" && i["metadata"]["name"] == name)
            .unwrap_or_else(|| panic!("a Job named {name}"))
    };
    let render = job("raydiant-render");
    let spec = &render["spec"];
    assert_eq!(spec["completionMode"], "Indexed");
    let n = spec["completions"].as_u64().expect("completions");
    assert!(spec["parallelism"].as_u64().unwrap() <= n);
    let args = |job: &serde_json::Value, containers: &str| -> String {
        job["spec"]["template"]["spec"][containers][0]["args"][0]
            .as_str()
            .expect("a command line")
            .to_string()
    };
    let cmd = args(render, "containers");
    assert!(cmd.contains(&format!("--tile auto/{n}")), "{cmd}");
    assert!(cmd.contains("tile-$JOB_COMPLETION_INDEX.exr"), "{cmd}");
    let merge = job("raydiant-merge");
    let wait = args(merge, "initContainers");
    assert!(wait.contains(&format!("-ge {n}")), "{wait}");
    let cmd = args(merge, "containers");
    assert!(
        cmd.contains("raydiant merge") && cmd.contains("tile-*.exr"),
        "{cmd}"
    );
    // both mount the same claim at the same place
    for j in [render, merge] {
        let t = &j["spec"]["template"]["spec"];
        assert_eq!(
            t["volumes"][0]["persistentVolumeClaim"]["claimName"],
            "raydiant-work"
        );
        assert_eq!(t["containers"][0]["volumeMounts"][0]["mountPath"], "/work");
    }
    // and the render's command line, run here with the index Kubernetes gives pod 1 (the
    // scene and folders in a scratch folder, the frame small), writes that tile
    let d = Scratch::new("farm", "k8s");
    std::fs::create_dir_all(d.join("work/scene")).unwrap();
    std::fs::copy(
        root().join("scenes/cornell-box.toml"),
        d.join("work/scene/cornell-box.toml"),
    )
    .unwrap();
    let cmd = args(render, "containers")
        .replace("/work", d.join("work").to_str().unwrap())
        .replace(
            "raydiant render",
            &format!(
                "{} render -q --resolution 16x8 --spp 2",
                env!("CARGO_BIN_EXE_raydiant")
            ),
        );
    let out = Command::new("/bin/sh")
        .args(["-c", &cmd])
        .env("JOB_COMPLETION_INDEX", "1")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    ok(&out);
    assert!(d.join("work/parts/tile-1.exr").exists());
}
