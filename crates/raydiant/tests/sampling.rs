//! The sampling harness (the BSDFs' chi-square test, `common::chi_square_directions`) on the
//! other samplers of directions: each light's emitted rays, the sky's, and the camera's rays,
//! against the densities they report (`pdf_le`, `pdf_we`).

mod common;

use raydiant::light::{Emitter, Environment, Falloff, Light};
use raydiant::math::{Color, Vec3};
use raydiant::sampler::uniform;
use raydiant::Camera;

const BOUNDS: (Vec3, f32) = (Vec3::new(0.0, 0.0, 0.0), 3.0);

/// The 99.9% quantile of chi-square is below this for these degrees of freedom.
fn limit(dof: usize) -> f64 {
    dof as f64 + 4.4 * (2.0 * dof as f64).sqrt() + 10.0
}

fn check(name: &str, n: Vec3, draw: impl Fn(u32) -> Option<Vec3>, pdf: impl Fn(Vec3) -> f32) {
    let (chi2, dof) = common::chi_square_directions(n, 200_000, draw, pdf);
    assert!(
        chi2 < limit(dof),
        "{name}: chi2 {chi2:.1} with {dof} dof (limit {:.1})",
        limit(dof)
    );
}

#[test]
fn every_lights_emitted_directions_follow_their_density() {
    let quad = Emitter::Quad {
        corner: Vec3::ZERO,
        edge_u: Vec3::X,
        edge_v: Vec3::Z,
    };
    let lights = [
        (
            "point",
            Light::Point {
                position: Vec3::ONE,
                intensity: Color::ONE,
                falloff: Falloff::InverseSquare,
                body: None,
            },
        ),
        (
            "spot",
            Light::Spot {
                position: Vec3::ZERO,
                axis: Vec3::new(1.0, -1.0, 0.0).normalize(),
                intensity: Color::ONE,
                falloff: Falloff::InverseSquare,
                cos_outer: 50f32.to_radians().cos(),
                cos_inner: 40f32.to_radians().cos(),
                edge: raydiant::light::SpotEdge::Smooth,
                pattern: None,
            },
        ),
        (
            "one-sided quad",
            Light::Area {
                object: 0,
                emitter: quad.clone(),
                radiance: Color::ONE,
                samples: 1,
                two_sided: false,
            },
        ),
        (
            "two-sided quad",
            Light::Area {
                object: 0,
                emitter: quad,
                radiance: Color::ONE,
                samples: 1,
                two_sided: true,
            },
        ),
    ];
    // (the quad's normal is edge_u x edge_v = -y: its emitted cosine lobe faces down)
    let quad_normal = -Vec3::Y;
    for (name, light) in lights {
        let draw = |k: u32| {
            let u = |d| uniform(11, k, 0, 0, d);
            light
                .sample_le((u(0), u(1)), (u(2), u(3)), BOUNDS)
                .map(|e| e.ray.d)
        };
        let pdf = |w: Vec3| {
            let ray = raydiant::math::Ray::new(Vec3::ZERO, w);
            light.pdf_le(&ray, quad_normal, BOUNDS).1
        };
        check(name, Vec3::Y, draw, pdf);
    }
}

#[test]
fn the_skys_emitted_directions_follow_its_density() {
    // a sky brighter toward +x and at the zenith: importance sampled by luminance
    let (w, h) = (32u32, 16u32);
    let pixels = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            let v = 0.1 + (x as f32 / w as f32) + if y < 3 { 4.0 } else { 0.0 };
            [v; 3]
        })
        .collect();
    let env = Environment::new(
        raydiant::Image {
            width: w,
            height: h,
            pixels,
        },
        1.0,
        0.0,
    );
    check(
        "sky",
        Vec3::Y,
        |k| {
            let u = |d| uniform(12, k, 0, 0, d);
            env.sample_le((u(0), u(1)), (u(2), u(3)), BOUNDS)
                .map(|e| e.ray.d)
        },
        |d| {
            env.pdf_le(&raydiant::math::Ray::new(Vec3::ZERO, d), BOUNDS)
                .1
        },
    );
}

#[test]
fn the_cameras_ray_directions_follow_its_importance_density() {
    // raster positions uniform over the image give directions of density 1 / (A cos^3)
    let cam = Camera::look_at(Vec3::ZERO, Vec3::new(0.3, -0.2, 1.0), Vec3::Y, 70.0).unwrap();
    let (w, h) = (64, 40);
    check(
        "pinhole camera",
        cam.forward,
        |k| {
            let u = |d| uniform(13, k, 0, 0, d);
            Some(cam.ray(w, h, u(0) * w as f32, u(1) * h as f32).d)
        },
        |d| cam.pdf_we(w, h, d).1,
    );
}

#[test]
fn next_event_estimation_draws_directions_by_the_density_it_reports() {
    // From the origin: a one-sided quad above facing down, an annulus below facing up, a sphere
    // to one side, a two-sided quad facing away on the other, a one-sided triangle seen from
    // behind (drawn, but giving nothing), and the sky. Light sampling chooses one by power and
    // draws a direction toward it: the directions against the mixture density, each direction's
    // density the sky's plus that of the light it meets (the lights do not overlap as seen from
    // the origin); and each sample's pdf against pdf_li / pdf_env for the point it drew.
    let text = r#"
        [camera]
        position = [0, 0, -8]
        look_at = [0, 0, 0]
        fov = 40
        [render]
        integrator = "path"
        [world]
        environment = "sky.hdr"
        [material.glow]
        emission = 2
        [material.blue]
        emission = [0.5, 1, 3]
        [[quad]]
        name = "above"
        corner = [-1, 2, -1]
        edge_u = [2, 0, 0]
        edge_v = [0, 0, 2]
        material = "glow"
        [[disk]]
        name = "below"
        center = [0, -2, 0]
        normal = [0, 1, 0]
        radius = 1.2
        inner_radius = 0.4
        material = "blue"
        [[sphere]]
        name = "ball"
        center = [3, 0, 0]
        radius = 0.8
        material = "glow"
        [[quad]]
        name = "away"
        corner = [-3, -1, -1]
        edge_u = [0, 0, 2]
        edge_v = [0, 2, 0]
        material = "blue"
        [[polygon]]
        name = "behind"
        vertices = [[-1, -1, 3], [1, -1, 3], [0, 1, 3]]
        material = "glow"
        [[area_light]]
        object = "above"
        [[area_light]]
        object = "below"
        [[area_light]]
        object = "ball"
        [[area_light]]
        object = "away"
        two_sided = true
        [[area_light]]
        object = "behind"
    "#;
    let scene = raydiant::parse_scene(text, &common::root().join("scenes/nee-test.toml")).unwrap();
    let lights = scene.light_power();
    let raydiant::scene::Background::Environment(env) = scene.background() else {
        panic!("the sky is the environment");
    };
    let from = Vec3::ZERO;
    let draw = |k: u32| {
        let u = |d| uniform(14, k, 0, 0, d);
        lights.sample_li(&scene, from, || u(0), (u(1), u(2)))
    };
    // the density of each strategy toward w: the light that w meets, and the sky
    let area_pdf = |w: Vec3| {
        let hit = scene.intersect(&raydiant::math::Ray::new(from, w), f32::INFINITY)?;
        let k = lights.index_of(hit.object)?;
        Some(lights.pdf_li(&scene, k, from, &hit))
    };
    check(
        "light sampling",
        Vec3::Y,
        |k| draw(k).map(|s| s.wi),
        |w| area_pdf(w).unwrap_or(0.0) + lights.pdf_env(env, w),
    );
    let (mut area, mut sky) = (0, 0);
    for k in 0..20_000 {
        let Some(s) = draw(k) else { continue };
        let want = if s.dist.is_finite() {
            area += 1;
            area_pdf(s.wi).expect("the drawn point is on a light")
        } else {
            sky += 1;
            lights.pdf_env(env, s.wi)
        };
        // (not at a grazing angle on the ball, where a ray's hit is found by a quadratic whose
        // discriminant is nearly 0, and its point and normal are then off by ~1e-4)
        if s.cos_light < 0.02 {
            continue;
        }
        assert!(
            (s.pdf / want - 1.0).abs() < 2e-3,
            "sample {k}: pdf {} vs {want} ({s:?})",
            s.pdf
        );
        assert!(!s.delta && s.li.max_element() > 0.0);
    }
    // both kinds drawn: half the sky; of the other half, all but the far side of the ball and
    // the triangle seen from behind (their share of the power, 0.2 + 0.1)
    assert!(area > 6_000 && sky > 9_000, "{area} {sky}");
}
