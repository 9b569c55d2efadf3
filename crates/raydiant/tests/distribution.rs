//! Distribution ray tracing against known answers: the penumbra of a disk light behind an edge,
//! the smear of a moving sphere, and determinism of the stochastic scenes.

mod common;

use raydiant::integrator::{Integrator, Stats, Whitted};
use raydiant::light::{Emitter, Light};
use raydiant::material::Material;
use raydiant::math::{Color, Ray, Transform, Vec3};
use raydiant::sampler::{SampleRef, SamplerKind};
use raydiant::scene::{LightSpec, Location, ObjectRef, ObjectSpec};
use raydiant::shape::{Disk, Plane, Quad, Shape, Sphere};
use raydiant::texture::Texture;
use raydiant::{Camera, Scene};

/// The share of a disk of radius `r` (centred at 0) where `x >= c`: a circular segment.
fn segment_fraction(r: f32, c: f32) -> f32 {
    let c = c.clamp(-r, r);
    (r * r * (c / r).acos() - c * (r * r - c * c).sqrt()) / (std::f32::consts::PI * r * r)
}

fn penumbra_scene(occluder: bool) -> Scene {
    disk_light_scene(occluder, false, false)
}

/// The floor and the disk light at height 10, facing down (or up, away from the floor), one- or
/// two-sided, with an occluder over x < 0 or none.
fn disk_light_scene(occluder: bool, facing_up: bool, two_sided: bool) -> Scene {
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, -1.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
    let mut b = common::builder(cam);
    let white = common::material(
        &mut b,
        Material {
            color: Texture::Constant(Color::ONE),
            ambient: 0.0,
            ..Material::default()
        },
    );
    let lamp = common::material(
        &mut b,
        Material {
            emission: Color::splat(100.0),
            ..Material::default()
        },
    );
    common::add(&mut b, Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)), white);
    // the light: a disk of radius 0.5 at height 10, facing down
    let (r, h) = (0.5, 10.0);
    let normal = if facing_up { Vec3::Y } else { -Vec3::Y };
    let disk = Shape::Disk(Disk::new(Vec3::new(0.0, h, 0.0), normal, r, 0.0));
    let disk = common::add(&mut b, disk, lamp);
    if occluder {
        // an opaque half-plane at height 5 over x < 0
        let quad = Shape::Quad(Quad::new(
            Vec3::new(-100.0, 5.0, -100.0),
            Vec3::new(100.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 200.0),
        ));
        common::add(&mut b, quad, white);
    }
    let light = LightSpec::Area {
        object: ObjectRef::Id(disk),
        samples: 64,
        two_sided,
    };
    b.light(light, &Location::in_code()).unwrap();
    let s = b.build().unwrap();
    // the builder made the disk's emitter as it is
    assert_eq!(
        s.lights()[0],
        Light::Area {
            object: 1,
            emitter: Emitter::Disk {
                center: Vec3::new(0.0, h, 0.0),
                normal,
                radius: r,
                inner_radius: 0.0,
            },
            radiance: Color::splat(100.0),
            samples: 64,
            two_sided,
        }
    );
    s
}

fn floor_radiance(scene: &Scene, x: f32) -> f32 {
    let w = Whitted { max_depth: 2 };
    let sample = SampleRef::new(SamplerKind::Stratified, 1, 0, 0, 0, 1);
    let ray = Ray::new(Vec3::new(x, 1.0, 0.0), -Vec3::Y);
    w.li(scene, &ray, &sample, &mut Stats::default()).x
}

#[test]
fn penumbra_matches_the_visible_fraction_of_the_disk_light() {
    let (open, shaded) = (penumbra_scene(false), penumbra_scene(true));
    // A shadow feeler from (x, 0, 0) to the light point q crosses height 5 at (x + q_x) / 2, so the
    // edge at 0 blocks it when q_x < -x: the visible part of the disk is the segment q_x >= -x.
    for x in [-0.6f32, -0.4, -0.25, -0.1, 0.0, 0.1, 0.25, 0.4, 0.6] {
        let ratio = floor_radiance(&shaded, x) / floor_radiance(&open, x);
        let want = segment_fraction(0.5, -x);
        assert!((ratio - want).abs() < 0.015, "x = {x}: {ratio} vs {want}");
    }
}

#[test]
fn unoccluded_disk_light_gives_the_analytic_irradiance() {
    // A disk of radius r and radiance L seen from distance h on its axis gives E = pi L r^2 /
    // (h^2 + r^2); a white Lambertian reflects E / pi.
    let open = penumbra_scene(false);
    let (r, h, l) = (0.5f32, 10.0f32, 100.0f32);
    let want = l * r * r / (h * h + r * r);
    let got = floor_radiance(&open, 0.0);
    assert!((got - want).abs() < 0.005 * want, "{got} vs {want}");
}

#[test]
fn a_two_sided_area_light_lights_what_its_back_faces() {
    // the disk turned to face away from the floor: one-sided it leaves the floor dark, two-sided
    // it gives the floor what it gave facing it, for the Whitted and the path tracer alike
    let (r, h, l) = (0.5f32, 10.0f32, 100.0f32);
    let want = l * r * r / (h * h + r * r);
    let away = disk_light_scene(false, true, false);
    let both = disk_light_scene(false, true, true);
    assert_eq!(floor_radiance(&away, 0.0), 0.0);
    let got = floor_radiance(&both, 0.0);
    assert!((got - want).abs() < 0.005 * want, "{got} vs {want}");
    let path = |s: &Scene| {
        let p = raydiant::integrator::PathTracer {
            max_depth: 1,
            hide_emitters: false,
        };
        let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), -Vec3::Y);
        let n = 4096;
        (0..n)
            .map(|i| {
                let sample = SampleRef::new(SamplerKind::Sobol, 7, 0, 0, i, n);
                p.li(s, &ray, &sample, &mut Stats::default()).x
            })
            .sum::<f32>()
            / n as f32
    };
    assert_eq!(path(&away), 0.0);
    let got = path(&both);
    assert!((got - want).abs() < 0.02 * want, "path: {got} vs {want}");
    // and the disk seen from above, from its glowing front, looks the same from below
    let seen = |s: &Scene, from: f32| {
        let p = raydiant::integrator::PathTracer {
            max_depth: 1,
            hide_emitters: false,
        };
        let dir = if from > 10.0 { -Vec3::Y } else { Vec3::Y };
        let ray = Ray::new(Vec3::new(0.0, from, 0.0), dir);
        let sample = SampleRef::new(SamplerKind::Sobol, 7, 0, 0, 0, 1);
        p.li(s, &ray, &sample, &mut Stats::default()).x
    };
    assert_eq!((seen(&away, 12.0), seen(&away, 8.0)), (l, 0.0));
    assert_eq!((seen(&both, 12.0), seen(&both, 8.0)), (l, l));
}

#[test]
fn light_through_a_diffuse_transmitter_is_t_times_the_irradiance_over_pi() {
    // a translucent floor (reflectance 0.2, transmittance 0.6) under the disk light, seen from
    // below: L = T E / pi with E = pi L r^2 / (h^2 + r^2). Light sampling must reach the light
    // on the far side of the surface (and MIS count the BSDF's hits of it accordingly).
    let cam = Camera::look_at(Vec3::new(0.0, -1.0, -1.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
    let mut b = common::builder(cam);
    let sheet = common::material(
        &mut b,
        Material {
            model: raydiant::material::Model::DiffuseTransmission {
                transmittance: Texture::Constant(Color::splat(0.6)),
            },
            color: Texture::Constant(Color::splat(0.2)),
            ..Material::default()
        },
    );
    let lamp = common::material(
        &mut b,
        Material {
            emission: Color::splat(100.0),
            ..Material::default()
        },
    );
    common::add(&mut b, Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)), sheet);
    let (r, h, l) = (0.5f32, 10.0f32, 100.0f32);
    let disk = Shape::Disk(Disk::new(Vec3::new(0.0, h, 0.0), -Vec3::Y, r, 0.0));
    let disk = common::add(&mut b, disk, lamp);
    let light = LightSpec::Area {
        object: ObjectRef::Id(disk),
        samples: 4,
        two_sided: false,
    };
    b.light(light, &Location::in_code()).unwrap();
    let s = b.build().unwrap();
    let want = 0.6 * l * r * r / (h * h + r * r);
    for depth in [1, 3] {
        let p = raydiant::integrator::PathTracer {
            max_depth: depth,
            hide_emitters: false,
        };
        let ray = Ray::new(Vec3::new(0.0, -1.0, 0.0), Vec3::Y);
        let n = 4096;
        let got = (0..n)
            .map(|i| {
                let sample = SampleRef::new(SamplerKind::Sobol, 3, 0, 0, i, n);
                p.li(&s, &ray, &sample, &mut Stats::default()).x
            })
            .sum::<f32>()
            / n as f32;
        assert!(
            (got - want).abs() < 0.02 * want,
            "depth {depth}: {got} vs {want}"
        );
    }
}

#[test]
fn moving_sphere_smear_follows_its_path() {
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
    let mut b = common::builder(cam);
    let r = 0.25;
    let at = |x: f32| {
        Transform::new(glam::Affine3A::from_translation(glam::Vec3::new(
            x, 0.0, 0.0,
        )))
        .unwrap()
    };
    let mut obj = ObjectSpec::new(Shape::Sphere(Sphere::new(Vec3::ZERO, r)));
    obj.transform = Some(at(-1.0));
    obj.transform_end = Some(at(1.0));
    common::add_object(&mut b, obj);
    let s = b.build().unwrap();
    // the centre is at -1 + 2t: a ray along z at x is covered while |x - (-1 + 2t)| <= r
    let n = 4000;
    for x in [-1.3f32, -1.1, -0.9, -0.5, 0.0, 0.3, 0.8, 1.05, 1.2, 1.4] {
        let hits = (0..n)
            .filter(|&i| {
                let t = (i as f32 + 0.5) / n as f32;
                let ray = Ray::new(Vec3::new(x, 0.0, -5.0), Vec3::Z).at_time(t);
                s.intersect(&ray, f32::INFINITY).is_some()
            })
            .count() as f32
            / n as f32;
        let want = ((x + 1.0 + r) / 2.0).clamp(0.0, 1.0) - ((x + 1.0 - r) / 2.0).clamp(0.0, 1.0);
        assert!((hits - want).abs() < 0.002, "x = {x}: {hits} vs {want}");
    }
}

#[test]
fn stochastic_scenes_are_the_same_bytes_on_any_threads_and_tiles() {
    for name in [
        "soft-shadows.toml",
        "depth-of-field.toml",
        "motion-blur.toml",
        "glossy.toml",
    ] {
        let mut scene = common::scene_at(name, 48, 32, 4);
        let one = common::render_rgb8(&scene, 1, 16);
        assert!(
            one == common::render_rgb8(&scene, 3, 16),
            "{name}: 1 vs 3 threads"
        );
        assert!(
            one == common::render_rgb8(&scene, 2, 5),
            "{name}: tile size 16 vs 5"
        );
        scene.settings_mut().sampler = SamplerKind::Sobol;
        let a = common::render_rgb8(&scene, 1, 16);
        assert!(a == common::render_rgb8(&scene, 2, 7), "{name}: sobol");
    }
}

#[test]
fn the_example_scenes_for_stochastic_effects_load() {
    for name in [
        "soft-shadows.toml",
        "soft-shadows-3x3.toml",
        "soft-shadows-128x128.toml",
        "depth-of-field.toml",
        "motion-blur.toml",
        "glossy.toml",
        "business-card.toml",
    ] {
        let s = common::scene(name);
        assert!(!s.objects().is_empty(), "{name}");
    }
    let card = common::scene("business-card.toml");
    let spheres = card
        .objects()
        .iter()
        .filter(|o| matches!(o.shape, Shape::Sphere(_)))
        .count();
    assert_eq!(spheres, 49, "the card's G[] has 49 bits set");
    assert!(card.camera().lens_radius > 0.0);
}
