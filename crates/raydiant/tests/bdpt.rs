//! Bidirectional path tracing: against Tungsten's Cornell box, the weights of its strategies'
//! images, and the same bytes on any number of threads; vertex connection and merging against
//! the same box and against a known answer that no connection can find (a point light in a
//! mirror, seen in the mirror).

mod common;

use raydiant::math::Vec3;
use raydiant::scene::IntegratorKind;
use raydiant::{Camera, RenderOptions};

#[test]
fn bdpt_matches_the_cornell_box_reference() {
    matches_the_cornell_box_reference(IntegratorKind::Bdpt);
}

#[test]
fn vcm_matches_the_cornell_box_reference() {
    matches_the_cornell_box_reference(IntegratorKind::Vcm);
}

fn matches_the_cornell_box_reference(integrator: IntegratorKind) {
    // 32x32 against Tungsten's 1024x1024 render box-filtered to 32x32: means within 1%
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 128);
    s.settings_mut().integrator = integrator;
    // (the reference is box-filtered: so is this render)
    s.settings_mut().filter = raydiant::film::Filter::Box { radius: 0.5 };
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = common::cornell_reference();
    common::assert_means_within(&img, &reference, 0.01);
    // and pixel by pixel, away from the light, within the noise of 128 samples
    let d: f64 = img
        .pixels
        .iter()
        .zip(&reference.pixels)
        .filter(|(_, q)| q[1] < 2.0)
        .map(|(p, q)| ((p[1] - q[1]) as f64).powi(2))
        .sum::<f64>()
        / img.pixels.len() as f64;
    assert!(d.sqrt() < 0.02, "rmse {}", d.sqrt());
}

#[test]
fn bdpt_and_vcm_give_the_same_bytes_on_one_and_two_threads() {
    for integrator in [IntegratorKind::Bdpt, IntegratorKind::Vcm] {
        let mut s = common::scene_at("cornell-box.toml", 20, 16, 4);
        s.settings_mut().integrator = integrator;
        common::assert_same_bytes_on_one_and_two_threads(&s);
    }
}

/// The floor and mirror of [`common::mirror_room`], seen from height 1 looking up into the
/// mirror: the camera sees the floor in the mirror, lit by the light and by the light's image.
fn floor_in_a_mirror(rho: f32, i: f32, h: f32, top: f32) -> (raydiant::Scene, Camera) {
    let up = Vec3::new(0.0, 2.0, 0.0);
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 0.0), up, Vec3::Z, 50.0).unwrap();
    (common::mirror_room(cam.clone(), rho, i, h, top), cam)
}

#[test]
fn vcm_merges_what_no_connection_makes_a_point_light_in_a_mirror_seen_in_the_mirror() {
    // each pixel sees, by way of the mirror, a floor point q lit by the light (camera -> mirror
    // -> q -> light: light sampling) and by its image at height 2 top - h (camera -> mirror -> q
    // -> mirror -> light: both neighbours of q are a mirror, so no connection makes it, nor can
    // a camera path hit a point; only merging); max_depth 3 leaves out the rest
    let (rho, i, h, top) = (0.5f32, 8.0f32, 2.0f32, 3.0f32);
    let (mut s, cam) = floor_in_a_mirror(rho, i, h, top);
    let (w, hh) = (24u32, 24u32);
    let set = s.settings_mut();
    (set.width, set.height, set.spp, set.max_depth) = (w, hh, 128, 3);
    set.integrator = IntegratorKind::Vcm;
    set.photon_radius = 0.1;
    set.filter = raydiant::film::Filter::Box { radius: 0.5 };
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
            // up to the mirror, then down to the floor
            let m = r.at((top - r.o.y) / r.d.y);
            let q = m + Vec3::new(r.d.x, -r.d.y, r.d.z) * (top / r.d.y);
            let n = (w * hh) as f64;
            direct += (rho / std::f32::consts::PI * irradiance(q, h)) as f64 / n;
            mirrored += (rho / std::f32::consts::PI * irradiance(q, 2.0 * top - h)) as f64 / n;
        }
    }
    let got = img.mean()[1];
    let want = direct + mirrored;
    assert!(mirrored > 0.15 * want);
    assert!(
        (got - want).abs() < 0.03 * want,
        "{got} vs {want} ({direct} direct)"
    );
    // BDPT, without merging, finds the direct light only
    s.settings_mut().integrator = IntegratorKind::Bdpt;
    s.settings_mut().spp = 16;
    let bdpt = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image
        .mean()[1];
    assert!((bdpt - direct).abs() < 0.03 * direct, "{bdpt} vs {direct}");
}

#[test]
fn what_bdpt_and_vcm_cannot_render_is_an_error() {
    // the sky is not a bdpt light yet; nor is a light that does not dim with distance
    for (scene, want, integrator) in [
        ("materials.toml", "environment", IntegratorKind::Bdpt),
        ("whitted.toml", "falloff = \"none\"", IntegratorKind::Bdpt),
        (
            "materials.toml",
            "vcm does not take an environment",
            IntegratorKind::Vcm,
        ),
        ("whitted.toml", "falloff = \"none\"", IntegratorKind::Vcm),
    ] {
        let mut s = common::scene_at(scene, 8, 8, 1);
        s.settings_mut().integrator = integrator;
        let e = raydiant::render(&s, &RenderOptions::default(), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{scene}: {e}");
    }
}

#[test]
fn the_strategies_images_sum_to_the_image() {
    // each strategy's weighted contribution as its own image: one for each (s, t) of every
    // depth, summing to the render; light sampling (s = 1) carries most of the direct light,
    // and light vertices joined to the camera (t = 1) are there too
    let mut s = common::scene_at("cornell-box.toml", 12, 12, 16);
    let set = s.settings_mut();
    set.integrator = IntegratorKind::Bdpt;
    set.max_depth = 3;
    set.strategy_images = true;
    let done = raydiant::render(&s, &RenderOptions::default(), None).unwrap();
    let want = raydiant::integrator::bdpt::strategies(3);
    assert_eq!(
        done.strategies
            .iter()
            .map(|(st, _)| *st)
            .collect::<Vec<_>>(),
        want
    );
    for (i, p) in done.image.pixels.iter().enumerate() {
        for (k, v) in p.iter().enumerate() {
            let sum: f32 = done
                .strategies
                .iter()
                .map(|(_, img)| img.pixels[i][k])
                .sum();
            assert!(
                (sum - v).abs() <= 1e-4 * v.max(1.0),
                "pixel {i}: {sum} vs {v}"
            );
        }
    }
    let mean = |st: (u32, u32)| {
        done.strategies
            .iter()
            .find(|(x, _)| *x == st)
            .unwrap()
            .1
            .mean()[1]
    };
    assert!(mean((1, 2)) > mean((0, 3)) && mean((1, 2)) > mean((2, 1)));
    assert!(mean((2, 1)) > 0.0);
    // past the depth for which they are written, an error
    s.settings_mut().max_depth = 40;
    let e = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("strategy_images"), "{e}");
}

#[test]
fn each_strategys_own_estimate_sees_the_same_light() {
    // without their weights (pbrt's visualizestrategies), the strategies of one depth each
    // estimate all the light of the paths of that depth: in the Cornell box, where every
    // surface is diffuse and the light has an area, every strategy can make every path, so the
    // one-bounce images of a camera path hitting the light (0, 3), light sampling (1, 2) and a
    // light vertex joined to the camera (2, 1) have the same mean (but not the same noise)
    let mut s = common::scene_at("cornell-box.toml", 24, 24, 64);
    let set = s.settings_mut();
    set.integrator = IntegratorKind::Bdpt;
    set.max_depth = 1;
    set.strategy_images = true;
    set.strategy_weights = false;
    let done = raydiant::render(&s, &RenderOptions::default(), None).unwrap();
    let mean = |st: (u32, u32)| {
        done.strategies
            .iter()
            .find(|(x, _)| *x == st)
            .unwrap()
            .1
            .mean()[1]
    };
    let (a, b, c) = (mean((0, 3)), mean((1, 2)), mean((2, 1)));
    for (name, v) in [("(0, 3)", a), ("(2, 1)", c)] {
        assert!((v - b).abs() < 0.05 * b, "{name} {v} against (1, 2) {b}");
    }
    // and the image is the weighted sum, as ever: the unweighted images sum to about three
    // times the one-bounce light
    let total: f64 = done.strategies.iter().map(|(_, img)| img.mean()[1]).sum();
    let image = done.image.mean()[1];
    assert!(total > 1.5 * image, "{total} vs {image}");
}
