//! Surfaces of revolution in scenes: read from the scene file, rendered, and a profile that
//! cannot be turned an error at its table.

mod common;

use raydiant::RenderOptions;
use std::path::Path;

#[test]
fn the_lathe_scene_renders_the_same_bytes_on_one_and_two_threads() {
    let s = common::scene_at("lathe.toml", 24, 20, 4);
    common::assert_same_bytes_on_one_and_two_threads(&s);
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    // (something is seen)
    assert!(img.mean()[1] > 0.0);
}

#[test]
fn a_profile_that_crosses_the_axis_is_an_error_at_its_table() {
    let camera = "[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n";
    for (points, what) in [
        (
            "[[0.5, 0], [0.5, 1], [-0.2, 2], [0.5, 3]]",
            "point 2 has radius -0.2",
        ),
        ("[[0.5, 0], [0.5, 1], [0.5, 1], [0.5, 3]]", "y must rise"),
        ("[[0.5, 0], [0.5, 1], [0.5, 2]]", "at least 4"),
    ] {
        let src = format!("{camera}[[lathe]]\npoints = {points}\n");
        let e = raydiant::parse_scene(&src, Path::new("l.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("l.toml:6:1") && e.contains(what),
            "{points}: {e}"
        );
    }
}

#[test]
fn a_lathe_light_sampled_by_area_gives_what_its_rays_find() {
    // a vase-shaped lamp, tilted, shrunk and moved: next-event estimation toward points uniform
    // in its area (density 1 / area) with MIS, against the BSDF's rays alone finding it
    let lamp = "[[lathe]]\npoints = [[0.2, -0.5], [0.3, 0], [0.8, 0.6], [0.9, 1], [0.4, 1.8], [0.5, 2.2], [0.7, 2.6]]\ntransform = [{ rotate_z = 25 }, { scale = 0.8 }, { translate = [0.2, 0.6, 0] }]\n";
    let render = |s: &raydiant::Scene| {
        raydiant::render(s, &RenderOptions::default(), None)
            .unwrap()
            .image
    };
    let sampled = render(&common::glowing_over_floor(lamp, true, "path"));
    let mut s = common::glowing_over_floor(lamp, false, "path");
    s.settings_mut().spp = 4096;
    let found = render(&s);
    common::assert_means_within(&sampled, &found, 0.02);
    let light = render(&common::glowing_over_floor(lamp, true, "light"));
    common::assert_means_within(&light, &found, 0.03);
}
