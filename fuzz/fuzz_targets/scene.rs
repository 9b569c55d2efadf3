//! A scene file: parsed and built (as `raydiant check` does) and, when it builds, rendered at a
//! few pixels. Nothing may panic, and every pixel must be finite and not negative. Relative paths
//! resolve against `scenes/`, so the example meshes and textures are in reach.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/fuzz.toml"));
    if let Ok(scene) = raydiant::parse_scene(src, path) {
        small_render::render_small(scene);
    }
});

#[path = "../../crates/raydiant/tests/common/small_render.rs"]
mod small_render;
