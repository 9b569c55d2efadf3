//! The light tracer: paths from the lights joined to the camera. Against Tungsten's Cornell box
//! (the reference the path tracer is checked against), against an analytic floor under a
//! point light, and the same bytes on any number of threads.

mod common;

use raydiant::film::Part;
use raydiant::material::{Material, Model};
use raydiant::math::{Color, Vec3};
use raydiant::scene::{IntegratorKind, LightSpec, Location};
use raydiant::shape::{Plane, Shape};
use raydiant::texture::Texture;
use raydiant::{Camera, RenderOptions};

#[test]
fn the_cornell_box_matches_the_reference_and_the_path_tracer() {
    // Bitterli's Cornell box at 32x32 against Tungsten's 1024x1024 render box-filtered to 32x32
    // (tests/data/cornell-32.exr): the means within 1.5% at 256 light paths a pixel
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 256);
    s.settings_mut().filter = raydiant::film::Filter::Box { radius: 0.5 };
    s.settings_mut().integrator = IntegratorKind::Light;
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = common::cornell_reference();
    common::assert_means_within(&img, &reference, 0.015);
    assert!(img
        .pixels
        .iter()
        .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0)));
}

#[test]
fn a_floor_under_a_point_light_is_rho_over_pi_times_the_irradiance() {
    // a Lambertian floor (albedo 0.5) seen from height 1 looking straight down (fov 60), a point
    // light of intensity I at height h: at the floor point q a pixel sees, the radiance is
    // (rho / pi) I cos / r^2 with r the distance to the light and cos = h / r. The image's mean
    // against those values at the pixels' centres.
    let (h, i, rho) = (2.0f32, 8.0f32, 0.5f32);
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::Z, 60.0).unwrap();
    let mut b = common::builder(cam.clone());
    let floor = common::material(
        &mut b,
        Material {
            model: Model::Diffuse,
            color: Texture::Constant(Color::splat(rho)),
            ..Material::default()
        },
    );
    common::add(&mut b, Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)), floor);
    let light = Vec3::new(0.0, h, 0.0);
    b.light(
        LightSpec::Point {
            position: light,
            intensity: Color::splat(i),
            falloff: raydiant::light::Falloff::InverseSquare,
            body: None,
        },
        &Location::in_code(),
    )
    .unwrap();
    let mut s = b.build().unwrap();
    let (w, hh) = (16u32, 16u32);
    let set = s.settings_mut();
    (set.width, set.height, set.spp, set.max_depth) = (w, hh, 2048, 2);
    set.integrator = IntegratorKind::Light;
    set.filter = raydiant::film::Filter::Box { radius: 0.5 };
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let mut want = 0.0f64;
    for y in 0..hh {
        for x in 0..w {
            let r = cam.ray(w, hh, x as f32 + 0.5, y as f32 + 0.5);
            let q = r.at(-r.o.y / r.d.y);
            let d = (light - q).length();
            want += (rho / std::f32::consts::PI * i * (h / d) / (d * d)) as f64 / (w * hh) as f64;
        }
    }
    let got = img.mean()[1];
    assert!((got - want).abs() < 0.03 * want, "{got} vs {want}");
}

#[test]
fn light_paths_give_the_same_bytes_on_one_and_two_threads() {
    let mut s = common::scene_at("cornell-box.toml", 24, 24, 8);
    s.settings_mut().integrator = IntegratorKind::Light;
    s.settings_mut().filter = raydiant::film::Filter::Gaussian {
        radius: 1.5,
        sigma: 0.5,
    };
    common::assert_same_bytes_on_one_and_two_threads(&s);
}

#[test]
fn what_light_paths_cannot_render_is_an_error() {
    // the classic scene's lights do not dim with distance: no physical emission
    let mut s = common::scene_at("whitted.toml", 8, 8, 1);
    s.settings_mut().integrator = IntegratorKind::Light;
    let e = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("falloff = \"none\""), "{e}");
}

#[test]
fn parts_of_crops_and_samples_merge_into_the_same_bits_in_any_order() {
    // the film contract for splats: light paths split by crops and by sample indices, rendered
    // apart on different thread counts and merged in reverse order, are the whole render's film
    let mut s = common::scene_at("cornell-box.toml", 20, 16, 6);
    s.settings_mut().integrator = IntegratorKind::Light;
    let lt = raydiant::integrator::LightTracer {
        max_depth: s.settings().max_depth,
    };
    let whole_part = Part::whole(20, 16, 6);
    let (whole, whole_stats) = lt.render_part(&s, &whole_part, Some(2), None).unwrap();
    let mut parts = Vec::new();
    for (k, crop) in [[0, 0, 20, 5], [0, 5, 7, 16], [7, 5, 20, 16]]
        .into_iter()
        .enumerate()
    {
        for samples in [0..2, 2..3, 3..6] {
            let threads = Some(1 + k % 2);
            let part = Part { crop, samples };
            parts.push(lt.render_part(&s, &part, threads, None).unwrap());
        }
    }
    let mut merged = raydiant::film::Film::new(20, 16).unwrap();
    let mut rays = 0;
    for (film, stats) in parts.iter().rev() {
        merged.merge(film).unwrap();
        rays += stats.total_rays();
    }
    assert_eq!(rays, whole_stats.total_rays());
    assert!(merged == whole, "the merged parts differ from the whole");
    // and the film is the image render() gives
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    assert!(
        img.pixels == whole.image(6),
        "render() differs from its film"
    );
    assert!(img.mean()[0] > 0.0);
    // a part outside the image is an error; so is merging films of two sizes
    let outside = Part {
        crop: [0, 0, 20, 17],
        samples: 0..6,
    };
    let e = lt.render_part(&s, &outside, None, None).unwrap_err();
    assert!(e.to_string().contains("crop 0,0,20,17"), "{e}");
    let other = raydiant::film::Film::new(16, 20).unwrap();
    assert!(merged.merge(&other).is_err());
}

#[test]
fn every_integrator_sees_past_the_near_clipping_plane() {
    // a closed diffuse sphere (albedo 1/2, radius 1) with a point light of intensity pi at its
    // centre: inside, the radiance is uniform, L = (rho / pi) (I / r^2 + pi L), so L = 1. The
    // camera's near plane cuts the cap facing it, and every pixel (the fov small enough) sees
    // the inside. Light paths joined to the camera must pass the cut cap as camera rays do.
    let src = r#"
[render]
resolution = [12, 12]
spp = 512
max_depth = 40
filter = { kind = "box" }

[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 15
near_clip = 4.5

[material.white]
type = "diffuse"
color = 0.5

[[sphere]]
center = [0, 0, 0]
radius = 1
material = "white"

[[point_light]]
position = [0, 0, 0]
intensity = 3.14159265
"#;
    let mut s = raydiant::parse_scene(src, std::path::Path::new("clipped.toml")).unwrap();
    use raydiant::scene::IntegratorKind::{Bdpt, Light, Path, Sppm, Vcm};
    for kind in [Path, Light, Bdpt, Vcm, Sppm] {
        s.settings_mut().integrator = kind;
        let img = common::render_image(&s);
        let got = img.mean()[1];
        assert!((got - 1.0).abs() < 0.03, "{kind:?}: {got}");
    }
}
