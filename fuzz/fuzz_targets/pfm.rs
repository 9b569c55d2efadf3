//! A portable float map (`decode_pfm`): decoded, clamped as a scene clamps its images, and made
//! into an environment light that is evaluated and sampled. Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.pfm");
    let Ok(mut img) = raydiant::image_io::decode_pfm(data, path) else {
        return;
    };
    if raydiant::image_io::clamp_radiance(&mut img, path).is_err() {
        return;
    }
    let env = raydiant::light::Environment::new(img, 1.0, 0.0);
    let _ = env.eval(raydiant::math::Vec3::Y);
    let _ = env.sample((0.3, 0.7));
});
