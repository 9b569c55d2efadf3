//! A PLY file (ascii or binary), read and, when it reads, built into a mesh with its BVH.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = raydiant::scene::import::read_ply(data, Path::new("fuzz.ply")) {
        if mesh.indices.len() <= 1 << 16 {
            let _ = raydiant::shape::Mesh::new(mesh);
        }
    }
});
