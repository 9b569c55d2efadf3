//! Photon mapping: stochastic progressive photon mapping against Tungsten's Cornell box and the
//! path tracer, against a known answer only photons can find (a point light seen in a mirror),
//! and the same bytes on any number of threads.

mod common;

use raydiant::math::Vec3;
use raydiant::scene::IntegratorKind;
use raydiant::{Camera, RenderOptions};

#[test]
fn sppm_matches_the_cornell_box_reference() {
    // Bitterli's Cornell box at 32x32 against Tungsten's render box-filtered to 32x32 (the
    // reference the path tracer and the light tracer are checked against): means within 1%
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 128);
    let set = s.settings_mut();
    set.integrator = IntegratorKind::Sppm;
    set.photons = 16_384;
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = common::cornell_reference();
    common::assert_means_within(&img, &reference, 0.01);
}

/// The floor and mirror of [`common::mirror_room`], seen from above (no camera path can reach
/// the light by way of the mirror).
fn mirror_room(rho: f32, i: f32, h: f32, top: f32) -> (raydiant::Scene, Camera) {
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::Z, 60.0).unwrap();
    (common::mirror_room(cam.clone(), rho, i, h, top), cam)
}

#[test]
fn a_point_light_seen_in_a_mirror_lights_the_floor_as_its_image_would() {
    // at a floor point q a pixel sees: (rho / pi) I (cos / r^2) for the light at height h and
    // for its mirror image at 2 top - h (two bounces: the image's light reaches q by way of the
    // mirror; max_depth 2 leaves out the floor-mirror-floor paths)
    let (rho, i, h, top) = (0.5f32, 8.0f32, 2.0f32, 3.0f32);
    let (mut s, cam) = mirror_room(rho, i, h, top);
    let (w, hh) = (16u32, 16u32);
    let set = s.settings_mut();
    (set.width, set.height, set.spp, set.max_depth) = (w, hh, 96, 2);
    set.integrator = IntegratorKind::Sppm;
    set.photons = 20_000;
    set.photon_radius = 0.05;
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let irradiance = |q: Vec3, y: f32| {
        let d = (Vec3::new(0.0, y, 0.0) - q).length();
        i * (y / d) / (d * d)
    };
    let (mut direct, mut mirrored) = (0.0f64, 0.0f64);
    for y in 0..hh {
        for x in 0..w {
            let r = cam.ray(w, hh, x as f32 + 0.5, y as f32 + 0.5);
            let q = r.at(-r.o.y / r.d.y);
            let n = (w * hh) as f64;
            direct += (rho / std::f32::consts::PI * irradiance(q, h)) as f64 / n;
            mirrored += (rho / std::f32::consts::PI * irradiance(q, 2.0 * top - h)) as f64 / n;
        }
    }
    let got = img.mean()[1];
    let want = direct + mirrored;
    // (the mirror's share is a fifth of the whole: a photon map that lost it is far off)
    assert!(mirrored > 0.15 * want);
    assert!(
        (got - want).abs() < 0.03 * want,
        "{got} vs {want} ({direct} direct)"
    );
    // the path tracer cannot see the light in the mirror: the direct light only
    s.settings_mut().integrator = IntegratorKind::Path;
    s.settings_mut().spp = 16;
    let path = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image
        .mean()[1];
    assert!((path - direct).abs() < 0.03 * direct, "{path} vs {direct}");
}

#[test]
fn sppm_gives_the_same_bytes_on_one_and_two_threads() {
    let mut s = common::scene_at("caustic.toml", 24, 18, 4);
    s.settings_mut().integrator = IntegratorKind::Sppm;
    s.settings_mut().photons = 3_000;
    common::assert_same_bytes_on_one_and_two_threads(&s);
}

#[test]
fn what_photon_mapping_cannot_render_is_an_error() {
    // the classic scene's lights do not dim with distance: no physical emission
    let mut s = common::scene_at("whitted.toml", 8, 8, 1);
    s.settings_mut().integrator = IntegratorKind::Sppm;
    let e = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("falloff = \"none\""), "{e}");
    // and a photon count or radius out of range set in code
    let mut s = common::scene_at("caustic.toml", 8, 8, 1);
    s.settings_mut().integrator = IntegratorKind::Sppm;
    s.settings_mut().photon_radius = -1.0;
    let e = raydiant::render(&s, &RenderOptions::default(), None).unwrap_err();
    assert!(e.to_string().contains("photon radius -1"), "{e}");
}

#[test]
fn photon_mapping_matches_the_cornell_box_reference_within_its_bias() {
    // Jensen's photon mapping is biased (the density estimate blurs the light over its disk and
    // loses some at corners): its means within 3% of Tungsten's
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 32);
    let set = s.settings_mut();
    set.integrator = IntegratorKind::Photon;
    set.photons = 100_000;
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = common::cornell_reference();
    common::assert_means_within(&img, &reference, 0.03);
}

#[test]
fn the_caustic_map_finds_a_point_light_in_a_mirror() {
    // the mirror room: the light by way of the mirror is in the caustic map (L S D)
    let (rho, i, h, top) = (0.5f32, 8.0f32, 2.0f32, 3.0f32);
    let (mut s, cam) = mirror_room(rho, i, h, top);
    let (w, hh) = (16u32, 16u32);
    let set = s.settings_mut();
    (set.width, set.height, set.spp, set.max_depth) = (w, hh, 16, 2);
    set.integrator = IntegratorKind::Photon;
    set.photons = 1_000;
    set.caustic_photons = 400_000;
    set.photon_radius = 0.1;
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let mut want = 0.0f64;
    for y in 0..hh {
        for x in 0..w {
            let r = cam.ray(w, hh, x as f32 + 0.5, y as f32 + 0.5);
            let q = r.at(-r.o.y / r.d.y);
            for height in [h, 2.0 * top - h] {
                let d = (Vec3::new(0.0, height, 0.0) - q).length();
                want += (rho / std::f32::consts::PI * i * (height / d) / (d * d)) as f64
                    / (w * hh) as f64;
            }
        }
    }
    let got = img.mean()[1];
    assert!((got - want).abs() < 0.03 * want, "{got} vs {want}");
}

#[test]
fn photon_mapping_gives_the_same_bytes_on_one_and_two_threads() {
    let mut s = common::scene_at("caustic.toml", 24, 18, 2);
    s.settings_mut().integrator = IntegratorKind::Photon;
    s.settings_mut().photons = 5_000;
    common::assert_same_bytes_on_one_and_two_threads(&s);
}
