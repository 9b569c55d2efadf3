//! Height fields in scenes: from fractal noise or a greyscale image, rendered by every
//! integrator, written back as TOML, and their bad input at its place.

mod common;

use raydiant::math::Vec3;
use raydiant::scene::IntegratorKind;
use raydiant::shape::{Heightfield, Shape};
use std::path::Path;
use std::sync::Arc;

const CAMERA: &str = "[camera]\nposition = [0, 3, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n";

fn error(body: &str) -> String {
    raydiant::parse_scene(&format!("{CAMERA}{body}"), Path::new("t.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn a_level_field_is_seen_by_every_integrator_as_the_quad_it_is() {
    use raydiant::math::Color;
    // heights all 0.5 in a box from y = -1 to 1: the square at y = 0, against a quad there
    let scene = |field: bool, integrator: IntegratorKind| {
        let cam = raydiant::Camera::look_at(Vec3::new(0.0, 3.0, -4.0), Vec3::ZERO, Vec3::Y, 45.0)
            .unwrap();
        let mut b = common::builder(cam);
        let grey = common::material(
            &mut b,
            raydiant::material::Material {
                color: raydiant::texture::Texture::Constant(Color::splat(0.6)),
                ..Default::default()
            },
        );
        let shape = if field {
            Shape::Heightfield(Arc::new(
                Heightfield::new(
                    vec![0.5; 9 * 7],
                    9,
                    7,
                    Vec3::new(-1.5, -1.0, -1.0),
                    Vec3::new(1.5, 1.0, 1.0),
                    false,
                )
                .unwrap(),
            ))
        } else {
            Shape::Quad(raydiant::shape::Quad::new(
                Vec3::new(-1.5, 0.0, -1.0),
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(3.0, 0.0, 0.0),
            ))
        };
        common::add(&mut b, shape, grey);
        common::point_light(&mut b, Vec3::new(0.5, 3.0, -1.0), 20.0);
        let mut s = b.build().unwrap();
        let set = s.settings_mut();
        (set.width, set.height, set.spp, set.max_depth) = (16, 16, 16, 3);
        set.integrator = integrator;
        s
    };
    for integrator in common::EVERY_INTEGRATOR {
        let (a, b) = (
            common::render_image(&scene(true, integrator)),
            common::render_image(&scene(false, integrator)),
        );
        assert!(a.mean()[1] > 0.0, "{integrator:?}");
        common::assert_means_within(&a, &b, 0.03);
        common::assert_same_bytes_on_one_and_two_threads(&scene(true, integrator));
    }
}

#[test]
fn noise_fields_are_the_same_on_any_number_of_threads_and_read_back_from_toml() {
    let src = format!("{CAMERA}[render]\nresolution = [24, 16]\n\n[[heightfield]]\nmin = [-2, -0.5, -2]\nmax = [2, 0.5, 2]\nnoise = \"ridged\"\nresolution = 65\noctaves = 6\nseed = 3\n\n[[heightfield]]\nmin = [-4, -1, 2]\nmax = [4, 0, 6]\nnoise = \"fbm\"\nresolution = 33\nh = 0.6\n\n[[point_light]]\nposition = [1, 4, -2]\nintensity = 30\n");
    let load = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| raydiant::parse_scene(&src, Path::new("n.toml")).unwrap())
    };
    let (one, two) = (load(1), load(2));
    let fields = |s: &raydiant::Scene| -> Vec<Vec<f32>> {
        s.objects()
            .iter()
            .filter_map(|o| match &o.shape {
                Shape::Heightfield(h) => Some(h.heights.clone()),
                _ => None,
            })
            .collect()
    };
    assert_eq!(fields(&one).len(), 2);
    assert_eq!(fields(&one), fields(&two));
    // the heights span [0, 1]: scaled to the box
    for h in fields(&one) {
        let (lo, hi) = h
            .iter()
            .fold((1f32, 0f32), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo == 0.0 && hi == 1.0, "{lo} {hi}");
    }
    let img = common::render_rgb8(&one, 1, 16);
    assert!(img.iter().any(|&v| v > 0));
    // made in code, written as TOML (the noise's parameters, not its heights) and read back:
    // the same heights, the same bytes
    use raydiant::shape::HeightSource;
    let source = HeightSource::Noise {
        ridged: true,
        resolution: 65,
        fractal: raydiant::noise::Fractal {
            octaves: 6,
            lacunarity: 2.0,
            h: 1.0,
            offset: 1.0,
            gain: 2.0,
        },
        frequency: 4.0,
        seed: 3,
    };
    let mut field = Heightfield::new(
        source.noise_heights().unwrap(),
        65,
        65,
        Vec3::new(-2.0, -0.5, -2.0),
        Vec3::new(2.0, 0.5, 2.0),
        true,
    )
    .unwrap();
    assert_eq!(
        field.heights,
        fields(&one)[0],
        "the scene file's field is the same"
    );
    field.source = Some(source);
    let cam =
        raydiant::Camera::look_at(Vec3::new(0.0, 3.0, -5.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
    let mut b = common::builder(cam);
    common::add_object(
        &mut b,
        raydiant::scene::ObjectSpec::new(Shape::Heightfield(Arc::new(field))),
    );
    common::point_light(&mut b, Vec3::new(1.0, 4.0, -2.0), 30.0);
    let dir = std::env::temp_dir().join(format!("raydiant-terrain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("back.toml");
    b.write_toml(&path).unwrap();
    let mut made = b.build().unwrap();
    let mut read = raydiant::load_scene(&path).unwrap();
    for s in [&mut made, &mut read] {
        (s.settings_mut().width, s.settings_mut().height) = (24, 16);
    }
    let a = common::render_rgb8(&made, 1, 16);
    assert!(a.iter().any(|&v| v > 0));
    assert_eq!(a, common::render_rgb8(&read, 1, 16));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_example_scene_and_the_povray_image_field_render() {
    let s = common::scene_at("terrain.toml", 24, 14, 2);
    common::assert_same_bytes_on_one_and_two_threads(&s);
    assert!(common::render_image(&s).mean()[1] > 0.0);
    // the 16-bit PNG of the POV-Ray comparison: its bottom row at z = min.z, heights over 65535
    let s = raydiant::load_scene(&common::root().join("scenes/povray/height_field.toml")).unwrap();
    let field = s
        .objects()
        .iter()
        .find_map(|o| match &o.shape {
            Shape::Heightfield(h) => Some(h.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!((field.nx, field.nz), (129, 129));
    assert!(field.heights.iter().any(|&h| h > 0.6) && field.heights.iter().all(|&h| h < 1.0));
}

#[test]
fn bad_fields_are_errors_at_their_place() {
    let field = |rest: &str| format!("[[heightfield]]\nmin = [-1, 0, -1]\nmax = [1, 1, 1]\n{rest}");
    for (rest, at, what) in [
        (
            "noise = \"fbm\"\noctaves = 0\n",
            "t.toml:10:11",
            "octaves 0: must be 1 to 24",
        ),
        (
            "noise = \"ridged\"\nlacunarity = 1\n",
            "t.toml:10:14",
            "lacunarity 1",
        ),
        (
            "noise = \"fbm\"\nlacunarity = 0.5\n",
            "t.toml:10:14",
            "must be above 1",
        ),
        (
            "noise = \"fbm\"\nresolution = 1\n",
            "t.toml:10:14",
            "resolution 1",
        ),
        (
            "noise = \"fbm\"\nfrequency = 0\n",
            "t.toml:10:13",
            "frequency 0",
        ),
        ("noise = \"fbm\"\nh = -1\n", "t.toml:10:5", "h -1"),
        ("noise = \"perlin\"\n", "t.toml:9:9", "perlin"),
        (
            "",
            "t.toml:6:1",
            "give its heights, an `image` or a `noise`",
        ),
        (
            "image = \"a.png\"\nnoise = \"fbm\"\n",
            "t.toml:10:9",
            "not both",
        ),
        ("image = \"missing.png\"\n", "t.toml:9:9", "missing.png"),
    ] {
        let e = error(&field(rest));
        assert!(e.contains(at) && e.contains(what), "{rest:?}: {e}");
    }
    // an empty file, a colour image and one pixel, each named
    let dir = std::env::temp_dir().join(format!("raydiant-badhf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("empty.png"), b"").unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([10, 200, 30]))
        .save(dir.join("colour.png"))
        .unwrap();
    image::GrayImage::from_pixel(1, 5, image::Luma([7]))
        .save(dir.join("thin.png"))
        .unwrap();
    for (file, what) in [
        ("empty.png", "not a readable image"),
        ("colour.png", "not greyscale: the image is Rgb8"),
        (
            "thin.png",
            "the image is 1x5: a height field needs at least 2x2",
        ),
    ] {
        let p = dir.join("s.toml");
        std::fs::write(
            &p,
            format!("{CAMERA}{}", field(&format!("image = \"{file}\"\n"))),
        )
        .unwrap();
        let e = raydiant::load_scene(&p).unwrap_err().to_string();
        assert!(
            e.contains("s.toml:9:9") && e.contains(file) && e.contains(what),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_glowing_field_sampled_by_area_gives_what_its_rays_find() {
    // a small field of steep glowing hills floating over the floor: next-event estimation toward its triangles, each by area, against
    // the BSDF's rays alone finding it
    let hills = "[[heightfield]]\nmin = [-1.0, 0.8, -1.0]\nmax = [1.0, 2.4, 1.0]\nnoise = \"fbm\"\nresolution = 9\noctaves = 3\nsmooth = false\ntransform = [{ rotate_y = 20 }]\n";
    // (an open sheet that glows, not a light, glows on both sides: so does this light)
    let light = "[[area_light]]\nobject = \"glow\"\ntwo_sided = true\n";
    let sampled = common::render_image(&common::glowing_over_floor_with(hills, light, "path"));
    let mut s = common::glowing_over_floor(hills, false, "path");
    s.settings_mut().spp = 4096;
    common::assert_means_within(&sampled, &common::render_image(&s), 0.02);
}

#[test]
fn an_exr_of_heights_is_read_bottom_row_first_and_a_coloured_one_refused() {
    let dir = std::env::temp_dir().join(format!("raydiant-exrhf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, pixels: Vec<[f32; 3]>| {
        let img = raydiant::image_io::Image {
            width: 3,
            height: 2,
            pixels,
        };
        raydiant::image_io::write_image(
            &img,
            &dir.join(name),
            &raydiant::image_io::OutputSettings::default(),
        )
        .unwrap();
    };
    // top row 0.1 0.2 0.3, bottom row 0.7 0.8 0.9
    write(
        "grey.exr",
        [0.1, 0.2, 0.3, 0.7, 0.8, 0.9].map(|v| [v; 3]).to_vec(),
    );
    let (w, h, v) = raydiant::image_io::read_heights(&dir.join("grey.exr")).unwrap();
    assert_eq!((w, h), (3, 2));
    assert_eq!(v, vec![0.7, 0.8, 0.9, 0.1, 0.2, 0.3]);
    write(
        "colour.exr",
        vec![
            [0.5, 0.5, 0.5],
            [0.5, 0.4, 0.5],
            [0.0; 3],
            [0.0; 3],
            [0.0; 3],
            [0.0; 3],
        ],
    );
    let e = raydiant::image_io::read_heights(&dir.join("colour.exr"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("colour.exr") && e.contains("not greyscale: pixel (1, 0)"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
