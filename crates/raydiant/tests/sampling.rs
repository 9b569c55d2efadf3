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
