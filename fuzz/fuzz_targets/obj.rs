//! An OBJ file and the MTL library it names: the bytes before the first NUL are the OBJ, the rest
//! is whatever library it asks for. When it reads, it is built into a mesh with its BVH.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let split = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    let (obj, mtl) = (&data[..split], data.get(split + 1..).unwrap_or(&[]));
    let load_mtl = |_: &Path| tobj_mtl(mtl);
    if let Ok(file) = raydiant::scene::import::read_obj(obj, Path::new("fuzz.obj"), &load_mtl) {
        if file.data.indices.len() <= 1 << 16 {
            let _ = raydiant::shape::Mesh::new(file.data);
        }
    }
});

fn tobj_mtl(bytes: &[u8]) -> raydiant::scene::import::MtlResult {
    raydiant::scene::import::read_mtl(bytes)
}
