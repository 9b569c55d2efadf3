//! A render is a pure function of scene, options and seed: the same bytes on 1 thread or 4, and
//! for any tile size.

mod common;

#[test]
fn same_bytes_on_one_thread_and_four() {
    for name in ["whitted.toml", "shapes.toml"] {
        let mut scene = common::scene(name);
        scene.settings.width = 96;
        scene.settings.height = 64;
        scene.settings.spp = 4;
        let one = common::render_rgb8(&scene, 1, 16);
        let four = common::render_rgb8(&scene, 4, 16);
        let odd_tiles = common::render_rgb8(&scene, 4, 7);
        assert!(one == four, "{name}: 1 vs 4 threads");
        assert!(one == odd_tiles, "{name}: tile size 16 vs 7");
    }
}

#[test]
fn seed_changes_the_samples_not_the_picture() {
    let mut scene = common::scene("whitted.toml");
    scene.settings.width = 64;
    scene.settings.height = 48;
    scene.settings.spp = 4;
    let a = common::render_rgb8(&scene, 2, 16);
    scene.settings.seed = 99;
    let b = common::render_rgb8(&scene, 2, 16);
    assert!(a != b, "a different seed jitters differently");
    let mean = |v: &[u8]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&a), mean(&b));
    assert!(
        (ma - mb).abs() < 0.01 * ma,
        "but the picture is the same: means {ma} and {mb}"
    );
}
