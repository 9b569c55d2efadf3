//! A deterministic fuzz pass, so that CI catches a regression of what `fuzz/` found: the example
//! scenes (and the test meshes and images), mutated by a fixed-seed generator, must load or fail
//! with an error, never panic, and what loads must render to finite, non-negative pixels.
//! `cargo fuzz` (see `fuzz/README.md`) searches far wider; this pass replays a fixed sample.

mod common;

use std::path::Path;

/// xorshift64*: a small generator whose sequence is fixed by its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that have broken parsers and renderers before: huge, tiny, negative, not numbers.
const TOKENS: &[&str] = &[
    "0",
    "-1",
    "1e38",
    "-1e38",
    "1e-38",
    "1e30",
    "nan",
    "inf",
    "-inf",
    "4294967295",
    "18446744073709551615",
    "65536",
    "5000",
    "[]",
    "[0, 0, 0]",
    "[1e38, 0, 0]",
    "\"\"",
    "=",
    "[",
    "]",
    "{",
    "}",
    "\"blend\"",
    "\"two_sided\"",
    "\"mitchell\"",
    "\"path\"",
    "\"sobol\"",
    "true",
    "#",
    "\n",
    "\"/dev/zero\"",
    "\"sky.hdr\"",
    "\"meshes/bunny.ply\"",
];

/// One mutation of `src`: bytes flipped, deleted or repeated, a token put in, or lines swapped.
fn mutate(src: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut v = src.to_vec();
    for _ in 0..1 + rng.below(2) {
        let at = rng.below(v.len() + 1);
        match rng.below(10) {
            // (most often) a value of `key = value` replaced by a token: the file stays TOML
            // more often than not, and the value reaches the builder and the renderer
            6..=9 => {
                let eqs: Vec<usize> = (0..v.len()).filter(|&i| v[i] == b'=').collect();
                if let Some(&eq) = eqs.get(rng.below(eqs.len())) {
                    let end = (eq..v.len()).find(|&i| v[i] == b'\n').unwrap_or(v.len());
                    let t = TOKENS[rng.below(TOKENS.len())];
                    v.splice(eq + 1..end, format!(" {t}").bytes());
                }
            }
            0 if at < v.len() => v[at] ^= 1 << rng.below(8),
            1 if at < v.len() => {
                let n = rng.below(16).min(v.len() - at);
                v.drain(at..at + n);
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                v.splice(at..at, t.bytes());
            }
            3 => {
                // replace the number (or word) that starts here with a token
                let end = (at..v.len())
                    .find(|&i| !(v[i].is_ascii_alphanumeric() || b".-+".contains(&v[i])))
                    .unwrap_or(v.len());
                let t = TOKENS[rng.below(TOKENS.len())];
                v.splice(at..end, t.bytes());
            }
            4 => {
                let lines: Vec<&[u8]> = v.split(|&b| b == b'\n').collect();
                if lines.len() > 2 {
                    let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
                    let mut l: Vec<Vec<u8>> = lines.iter().map(|x| x.to_vec()).collect();
                    l.swap(a, b);
                    v = l.join(&b'\n');
                }
            }
            _ if at < v.len() => {
                let n = rng.below(32).min(v.len() - at);
                let piece = v[at..at + n].to_vec();
                v.splice(at..at, piece);
            }
            _ => {}
        }
    }
    v
}

/// Loads a mutated scene (from `scenes/`, so its relative paths resolve) and renders what loads
/// at 4x4; panics with the mutant's text if anything panics or a pixel is bad. True when it
/// loaded and rendered.
fn try_scene(src: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(src) else {
        return false;
    };
    let path = common::root().join("scenes/fuzz-pass.toml");
    let result = std::panic::catch_unwind(|| {
        let Ok(scene) = raydiant::parse_scene(text, &path) else {
            return false;
        };
        common::small_render::render_small(scene);
        true
    });
    match result {
        Ok(rendered) => rendered,
        Err(_) => panic!("this mutant of an example scene panicked:\n{text}"),
    }
}

#[test]
fn mutated_example_scenes_load_or_fail_cleanly() {
    let mut rng = Rng(0x5eed_cafe_f00d_d00d);
    let mut scenes: Vec<(String, Vec<u8>)> = std::fs::read_dir(common::root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        // (the dragon is read from ../shared, and 400 bunnies take long to build)
        .filter(|p| {
            !["dragon.toml", "instances.toml"]
                .iter()
                .any(|n| p.ends_with(n))
        })
        .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 15, "the example scenes: {}", scenes.len());
    let (mut n, mut rendered) = (0, 0);
    for (name, src) in &scenes {
        // the bunny's BVH is built each time it loads, the terrain's million samples of noise
        // too: fewer mutants of their scenes
        let count = if name.ends_with("bunny.toml") || name.ends_with("terrain.toml") {
            20
        } else {
            1000
        };
        for _ in 0..count {
            rendered += try_scene(&mutate(src, &mut rng)) as usize;
            n += 1;
        }
    }
    // enough mutants should still load, so that building and rendering are tried as well as
    // parsing (about one in eight does)
    eprintln!("{rendered} of {n} mutants loaded and rendered");
    assert!(
        n > 10_000 && rendered * 16 > n,
        "{rendered} of {n} rendered"
    );
}

/// Mutants of a small file, each given to `read`, which must not panic.
fn mutants_of(file: &Path, count: usize, seed: u64, read: impl Fn(&[u8])) {
    let src = std::fs::read(file).unwrap();
    let mut rng = Rng(seed);
    for _ in 0..count {
        let m = mutate(&src, &mut rng);
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read(&m))).is_err() {
            panic!(
                "a mutant of {} panicked: {:?}",
                file.display(),
                String::from_utf8_lossy(&m)
            );
        }
    }
}

#[test]
fn mutated_meshes_and_images_read_or_fail_cleanly() {
    use raydiant::scene::import;
    let data = common::root().join("crates/raydiant/tests/data");
    for ply in ["tetra_ascii.ply", "tetra_binary.ply"] {
        mutants_of(&data.join("mesh").join(ply), 3000, 1, |b| {
            if let Ok(m) = import::read_ply(b, Path::new("m.ply")) {
                let _ = raydiant::shape::Mesh::new(m);
            }
        });
    }
    let mtl = std::fs::read(data.join("mesh/two_quads.mtl")).unwrap();
    mutants_of(&data.join("mesh/two_quads.obj"), 3000, 2, |b| {
        let _ = import::read_obj(b, Path::new("m.obj"), &|_| import::read_mtl(&mtl));
    });
    let obj = std::fs::read(data.join("mesh/two_quads.obj")).unwrap();
    mutants_of(&data.join("mesh/two_quads.mtl"), 3000, 3, |b| {
        let _ = import::read_obj(&obj, Path::new("m.obj"), &|_| import::read_mtl(b));
    });
    mutants_of(
        &data.join("mitsuba/suite/meshes.serialized"),
        3000,
        6,
        |b| {
            for index in 0..3 {
                if let Ok((m, _)) = raydiant::scene::serialized::read_serialized(
                    b,
                    Path::new("m.serialized"),
                    index,
                ) {
                    if !m.indices.is_empty() {
                        let _ = raydiant::shape::Mesh::new(m);
                    }
                }
            }
        },
    );
    mutants_of(&data.join("cornell-32.exr"), 300, 4, |b| {
        if let Ok(mut img) = raydiant::image_io::decode_exr(b, Path::new("i.exr")) {
            let _ = raydiant::image_io::clamp_radiance(&mut img, Path::new("i.exr"));
        }
    });
    mutants_of(&common::root().join("scenes/sky.hdr"), 300, 5, |b| {
        if let Ok(img) = raydiant::image_io::decode_hdr(b, Path::new("i.hdr")) {
            let env = raydiant::light::Environment::new(img, 1.0, 0.0);
            assert!(env.eval(raydiant::math::Vec3::Y).is_finite());
        }
    });
}
