//! The torus in scenes: read from the scene file, rendered by every integrator, and as an area
//! light sampled by area as its density says.

mod common;

use raydiant::scene::IntegratorKind;
use raydiant::RenderOptions;
use std::path::Path;

/// A floor under a fat glowing torus, seen from above.
fn glowing_ring(light: bool, integrator: &str) -> raydiant::Scene {
    common::glowing_over_floor(
        "[[torus]]\ncenter = [0, 1.2, 0]\naxis = [0.2, 1, 0.1]\nmajor_radius = 1.2\nminor_radius = 0.5\n",
        light,
        integrator,
    )
}

#[test]
fn a_torus_light_sampled_by_area_gives_what_its_rays_find() {
    // next-event estimation toward the torus (a point uniform by area, density 1 / area) and
    // MIS against the BSDF's rays, against the BSDF's rays alone finding a glowing surface:
    // two estimates of the same image
    let render = |s: &raydiant::Scene| {
        raydiant::render(s, &RenderOptions::default(), None)
            .unwrap()
            .image
    };
    let sampled = render(&glowing_ring(true, "path"));
    let mut s = glowing_ring(false, "path");
    s.settings_mut().spp = 4096;
    let found = render(&s);
    common::assert_means_within(&sampled, &found, 0.02);
    // and the light tracer, from the same light, sees the same floor
    let light = render(&glowing_ring(true, "light"));
    common::assert_means_within(&light, &found, 0.03);
}

#[test]
fn the_torus_scene_renders_the_same_bytes_on_one_and_two_threads() {
    let s = common::scene_at("torus.toml", 24, 16, 4);
    common::assert_same_bytes_on_one_and_two_threads(&s);
    for integrator in [IntegratorKind::Whitted, IntegratorKind::Bdpt] {
        let mut s = common::scene_at("torus.toml", 24, 16, 2);
        s.settings_mut().integrator = integrator;
        let img = raydiant::render(&s, &RenderOptions::default(), None)
            .unwrap()
            .image;
        assert!(img.mean()[1] > 0.0, "{integrator:?}");
    }
}

#[test]
fn a_tube_wider_than_its_ring_is_an_error() {
    let src = "[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n[[torus]]\ncenter = [0, 0, 0]\nmajor_radius = 1\nminor_radius = 1\n";
    let e = raydiant::parse_scene(src, Path::new("t.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.toml:6:1") && e.contains("minor_radius 1 must be less than major_radius 1"),
        "{e}"
    );
}

#[test]
fn the_povray_comparison_scenes_load_and_render() {
    // scenes/povray/NAME.toml beside NAME.pov (bench/shapes_vs_povray.sh compares them)
    let dir = common::root().join("scenes/povray");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        assert!(
            p.with_extension("pov").exists(),
            "{p:?} has its POV-Ray scene"
        );
        let mut s = raydiant::load_scene(&p).unwrap();
        (s.settings_mut().width, s.settings_mut().height) = (16, 16);
        let img = raydiant::render(&s, &RenderOptions::default(), None)
            .unwrap()
            .image;
        assert!(img.mean()[2] > 0.0, "{p:?}");
        n += 1;
    }
    assert!(n >= 3, "{n}");
}

#[test]
fn the_new_shapes_move_over_the_shutter() {
    // a torus, a lathe, an implicit surface, a height field and a CSG node each moving across the frame: their motion
    // blur spreads them over more pixels than they cover standing still
    let camera = "[camera]\nposition = [0, 0, -6]\nlook_at = [0, 0, 0]\nfov = 40\nshutter = [0, 1]\n\n[render]\nresolution = [32, 16]\nspp = 16\n\n[world]\nbackground = 0\n\n[material.w]\nemission = 1\ncolor = 0\ndiffuse = 0\nambient = 0\n\n";
    for shape in [
        "[[torus]]\ncenter = [0, 0, 0]\naxis = [0, 0, 1]\nmajor_radius = 0.6\nminor_radius = 0.2\n",
        "[[lathe]]\npoints = [[0.3, -0.7], [0.4, -0.5], [0.5, 0], [0.4, 0.5], [0.3, 0.7]]\n",
        "[[implicit]]\nf = \"x^2 + y^2 + z^2 - 0.25\"\nmin = [-0.6, -0.6, -0.6]\nmax = [0.6, 0.6, 0.6]\n",
        "[[heightfield]]\nmin = [-0.6, -0.6, -0.6]\nmax = [0.6, 0.6, 0.6]\nnoise = \"fbm\"\nresolution = 17\n",
        "[[sphere]]\nname = \"a\"\ncenter = [0, 0, 0]\nradius = 0.6\n\n[[box]]\nname = \"b\"\nmin = [-0.2, -1, -1]\nmax = [0.2, 1, 1]\n\n[[csg]]\nop = \"difference\"\nchildren = [\"a\", \"b\"]\n",
    ] {
        let covered = |moving: bool| {
            let end = if moving {
                "transform_end = [{ translate = [1.5, 0, 0] }]\n"
            } else {
                ""
            };
            let src = format!("{camera}{shape}material = \"w\"\n{end}");
            let s = raydiant::parse_scene(&src, Path::new("m.toml")).unwrap();
            let img = raydiant::render(&s, &RenderOptions::default(), None)
                .unwrap()
                .image;
            img.pixels.iter().filter(|p| p[1] > 0.01).count()
        };
        let (still, moving) = (covered(false), covered(true));
        assert!(still > 10 && moving > still + still / 2, "{shape}: {still} still, {moving} moving");
    }
}

#[test]
fn the_new_shapes_are_written_as_toml_and_read_back_to_the_same_picture() {
    use raydiant::math::Vec3;
    use raydiant::shape::{Blob, BlobComponent, Implicit, Lathe, Shape, Torus};
    let cam =
        raydiant::Camera::look_at(Vec3::new(0.0, 1.0, -7.0), Vec3::ZERO, Vec3::Y, 50.0).unwrap();
    let mut b = common::builder(cam);
    let params = [("r".to_string(), 0.6)].into_iter().collect();
    let implicit = Implicit::new(
        "x^2 + y^2 + z^2 - r^2",
        params,
        Vec3::splat(-1.0),
        Vec3::splat(1.0),
    )
    .unwrap();
    let shapes = [
        Shape::Torus(Torus::new(
            Vec3::new(-2.0, 0.0, 0.0),
            Vec3::new(0.3, 1.0, 0.0),
            0.7,
            0.2,
        )),
        Shape::Implicit(implicit.clone()),
        Shape::Implicit(
            Implicit::new(
                "length(x, y, z) - 0.5",
                Default::default(),
                Vec3::splat(-1.0),
                Vec3::splat(1.0),
            )
            .unwrap()
            .sphere_traced(1.0)
            .unwrap(),
        ),
        Shape::Lathe(
            Lathe::new(
                vec![[0.2, -1.0], [0.3, -0.8], [0.5, 0.0], [0.3, 0.8], [0.2, 1.0]],
                false,
            )
            .unwrap(),
        ),
        Shape::Blob(Blob::new(
            vec![
                BlobComponent {
                    center: Vec3::new(1.8, 0.0, 0.0),
                    radius: 0.8,
                    strength: 1.0,
                },
                BlobComponent {
                    center: Vec3::new(2.3, 0.3, 0.0),
                    radius: 0.7,
                    strength: 1.0,
                },
            ],
            0.4,
        )),
    ];
    // a ball with a slot cut through it (a CSG difference of children added by handle)
    let ball = common::add_object(
        &mut b,
        raydiant::scene::ObjectSpec::new(Shape::Sphere(raydiant::shape::Sphere::new(
            Vec3::new(0.0, 1.2, 1.0),
            0.6,
        ))),
    );
    let slot = common::add_object(
        &mut b,
        raydiant::scene::ObjectSpec::new(Shape::Cuboid(raydiant::shape::Cuboid::new(
            Vec3::new(-0.15, 0.0, 0.0),
            Vec3::new(0.15, 2.5, 2.0),
        ))),
    );
    common::add_object(
        &mut b,
        raydiant::scene::ObjectSpec::csg(
            raydiant::shape::CsgOp::Difference,
            vec![
                raydiant::scene::ObjectRef::Id(ball),
                raydiant::scene::ObjectRef::Id(slot),
            ],
        ),
    );
    for (k, shape) in shapes.into_iter().enumerate() {
        // (each moved apart, so that all are seen)
        // (the default material: a finished one has no TOML)
        let spec = raydiant::scene::ObjectSpec::new(shape);
        let spec = if k == 1 || k == 2 || k == 3 {
            let at = Vec3::new(k as f32 - 2.0, if k == 2 { 1.3 } else { -0.8 }, 0.0);
            let m = raydiant::math::Affine3A::from_translation(at.into());
            spec.with_transform(raydiant::math::Transform::new(m).unwrap())
        } else {
            spec
        };
        common::add_object(&mut b, spec);
    }
    b.light(
        raydiant::scene::LightSpec::Point {
            position: Vec3::new(2.0, 4.0, -5.0),
            intensity: raydiant::math::Color::splat(40.0),
            falloff: raydiant::light::Falloff::InverseSquare,
            body: None,
        },
        &raydiant::scene::Location::in_code(),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("raydiant-new-shapes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shapes.toml");
    b.write_toml(&path).unwrap();
    let mut original = b.build().unwrap();
    let mut read = raydiant::load_scene(&path).unwrap();
    for s in [&mut original, &mut read] {
        (s.settings_mut().width, s.settings_mut().height) = (48, 32);
    }
    assert_eq!(read.objects().len(), 6);
    let a = common::render_rgb8(&original, 1, 16);
    let b = common::render_rgb8(&read, 1, 16);
    assert!(a.iter().any(|&v| v > 0));
    assert_eq!(a, b, "the scene written as TOML renders other bytes");
    let _ = std::fs::remove_dir_all(&dir);
}
