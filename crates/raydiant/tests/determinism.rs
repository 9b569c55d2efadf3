//! A render is a pure function of scene, options and seed: the same bytes on 1 thread or 4, and
//! for any tile size.

mod common;

#[test]
fn same_bytes_on_one_thread_and_four() {
    for name in ["whitted.toml", "shapes.toml"] {
        let scene = common::scene_at(name, 96, 64, 4);
        let one = common::render_rgb8(&scene, 1, 16);
        let four = common::render_rgb8(&scene, 4, 16);
        let odd_tiles = common::render_rgb8(&scene, 4, 7);
        assert!(one == four, "{name}: 1 vs 4 threads");
        assert!(one == odd_tiles, "{name}: tile size 16 vs 7");
    }
}

#[test]
fn seed_changes_the_samples_not_the_picture() {
    let mut scene = common::scene_at("whitted.toml", 64, 48, 4);
    let a = common::render_rgb8(&scene, 2, 16);
    scene.settings_mut().seed = 99;
    let b = common::render_rgb8(&scene, 2, 16);
    assert!(a != b, "a different seed jitters differently");
    let mean = |v: &[u8]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&a), mean(&b));
    assert!(
        (ma - mb).abs() < 0.01 * ma,
        "but the picture is the same: means {ma} and {mb}"
    );
}

#[test]
fn splatted_filter_is_the_same_on_any_number_of_threads() {
    // a tent of radius 1 splats each sample over its neighbours, across tile borders: tiles are
    // gathered in their fixed order, so the thread count cannot change a bit of the result
    let scene = common::scene_at("cornell-box.toml", 40, 24, 4);
    assert!(scene.settings().filter.radius() > 0.5);
    let render = |threads, tile_size| {
        let opts = raydiant::RenderOptions {
            threads: Some(threads),
            tile_size,
        };
        raydiant::render(&scene, &opts, None).unwrap().image.pixels
    };
    let one = render(1, 8);
    assert!(one == render(4, 8), "1 vs 4 threads");
    // another tile size only regroups the float sums at tile borders
    let other = render(3, 5);
    let worst = one
        .iter()
        .zip(&other)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs() / a[k].abs().max(1e-3)))
        .fold(0.0f32, f32::max);
    assert!(
        worst < 1e-5,
        "tile size 8 vs 5: relative difference {worst}"
    );
}
