//! A glTF model (JSON or binary .glb): read and built (as `raydiant check model.glb` does) and,
//! when it builds, rendered at a few pixels. Nothing may panic, and every pixel must be finite
//! and not negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let options = raydiant::scene::gltf::GltfOptions::default();
    if let Ok(b) = raydiant::scene::gltf::parse_gltf(data, Path::new("fuzz.gltf"), &options) {
        if let Ok(scene) = b.build() {
            small_render::render_small(scene);
        }
    }
});

#[path = "../../crates/raydiant/tests/common/small_render.rs"]
mod small_render;
