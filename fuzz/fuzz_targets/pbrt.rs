//! A pbrt-v4 file: tokenized, parsed and built (as `raydiant check scene.pbrt` does) and, when it
//! builds, rendered at a few pixels. Nothing may panic, and every pixel must be finite and not
//! negative. Relative paths resolve against the test data's `pbrt/` folder.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../crates/raydiant/tests/data/pbrt/fuzz.pbrt"
    ));
    let options = raydiant::scene::pbrt::PbrtOptions::default();
    if let Ok(scene) = raydiant::scene::pbrt::parse_pbrt(src, path, options) {
        small_render::render_small(scene);
    }
});

#[path = "../../crates/raydiant/tests/common/small_render.rs"]
mod small_render;
