//! An NFF file: read and built (as `raydiant check scene.nff` does) and, when it builds,
//! rendered at a few pixels. Nothing may panic, and every pixel must be finite and not negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = raydiant::scene::nff::parse_nff(src, Path::new("fuzz.nff")) {
        small_render::render_small(scene);
    }
});

#[path = "../../crates/raydiant/tests/common/small_render.rs"]
mod small_render;
