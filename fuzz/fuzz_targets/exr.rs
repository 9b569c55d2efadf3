//! An OpenEXR file, decoded and, when it decodes, made into an environment light as a scene does;
//! its radiance and sampling must stay finite and not negative.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.exr");
    if let Ok(img) = raydiant::image_io::decode_exr(data, path) {
        raydiant_fuzz_common::environment(img, path);
    }
});

#[path = "common.rs"]
mod raydiant_fuzz_common;
