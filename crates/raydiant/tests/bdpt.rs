//! Bidirectional path tracing: against Tungsten's Cornell box, the weights of its strategies'
//! images, and the same bytes on any number of threads.

mod common;

use raydiant::scene::IntegratorKind;
use raydiant::RenderOptions;

#[test]
fn bdpt_matches_the_cornell_box_reference() {
    // 32x32 against Tungsten's 1024x1024 render box-filtered to 32x32: means within 1%
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 128);
    s.settings_mut().integrator = IntegratorKind::Bdpt;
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
fn bdpt_gives_the_same_bytes_on_one_and_two_threads() {
    let mut s = common::scene_at("cornell-box.toml", 20, 16, 4);
    s.settings_mut().integrator = IntegratorKind::Bdpt;
    common::assert_same_bytes_on_one_and_two_threads(&s);
}

#[test]
fn what_bdpt_cannot_render_is_an_error() {
    // the sky is not a bdpt light yet; nor is a light that does not dim with distance
    for (scene, want) in [
        ("materials.toml", "environment"),
        ("whitted.toml", "falloff = \"none\""),
    ] {
        let mut s = common::scene_at(scene, 8, 8, 1);
        s.settings_mut().integrator = IntegratorKind::Bdpt;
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
