//! A scene rendered small, as the fuzzers and the fuzz pass render what they load: its size, not
//! its kind, held down (up to 4x4 pixels, 2 samples, depth 6, 2x2 area-light feelers, 64
//! photons, one thread), and every pixel checked finite and not negative. Shared by `tests/fuzz_pass.rs` and
//! `fuzz/fuzz_targets/scene.rs` (which includes this file by path).

/// Renders `scene` small and panics if the render fails or a pixel is NaN, infinite or negative.
pub fn render_small(mut scene: raydiant::Scene) {
    let s = scene.settings_mut();
    s.width = s.width.min(4);
    s.height = s.height.min(4);
    s.spp = s.spp.min(2);
    s.max_depth = s.max_depth.min(6);
    let few = |n: u32| if n == 0 { 64 } else { n.min(64) };
    s.photons = few(s.photons);
    s.caustic_photons = few(s.caustic_photons);
    scene.cap_area_samples(2);
    let options = raydiant::RenderOptions {
        threads: Some(1),
        ..Default::default()
    };
    // (an integrator that cannot render what the scene holds, a light tracer given lights that
    // do not dim, says so: a clean error, as bad input is)
    let done = match raydiant::render(&scene, &options, None) {
        Ok(done) => done,
        Err(raydiant::Error::Options(_)) => return,
        Err(e) => panic!("a scene that loads renders, or says why it cannot: {e}"),
    };
    for p in &done.image.pixels {
        assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0), "pixel {p:?}");
    }
}
