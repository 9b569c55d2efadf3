//! Mitsuba's serialized meshes: the first four meshes of the file asked for (past the table's
//! count too) and, each that reads, built with its BVH.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for index in 0..4 {
        if let Ok((mesh, _)) =
            raydiant::scene::serialized::read_serialized(data, Path::new("fuzz.serialized"), index)
        {
            if !mesh.indices.is_empty() && mesh.indices.len() <= 1 << 16 {
                let _ = raydiant::shape::Mesh::new(mesh);
            }
        }
    }
});
