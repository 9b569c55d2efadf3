//! Builds a scene in code (no scene file) and renders it: three spheres on a checkered floor.
//!
//! `cargo run --release --example spheres -- spheres.png`
//!
//! (`tests/examples.rs` builds this scene through [`build`] and checks its picture.)

use raydiant::light::{Falloff, Light};
use raydiant::material::Material;
use raydiant::math::{Color, Vec3};
use raydiant::scene::{Background, Object};
use raydiant::shape::{Plane, Shape, Sphere};
use raydiant::texture::Texture;
use raydiant::{Camera, RenderOptions, Scene};
use std::path::PathBuf;

/// The scene: a checkered floor, a red, a mirror and a glass sphere, one point light.
pub fn build() -> Result<Scene, raydiant::camera::CameraError> {
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.5, -5.0),
        Vec3::new(0.0, 0.7, 0.0),
        Vec3::Y,
        50.0,
    )?;
    let mut scene = Scene::new(camera);
    scene.settings.width = 480;
    scene.settings.height = 320;
    scene.settings.spp = 4;
    scene.background = Background::Gradient {
        top: Color::new(0.3, 0.5, 0.9),
        bottom: Color::new(0.9, 0.9, 1.0),
        up: Vec3::Y,
        power: 1.0,
    };
    scene.ambient_light = Color::splat(0.1);

    let floor = scene.add_material(Material {
        color: Texture::Checker {
            even: Color::splat(0.9),
            odd: Color::splat(0.2),
            scale: 1.0,
        },
        ..Material::default()
    });
    let red = scene.add_material(Material {
        color: Texture::Constant(Color::new(0.8, 0.1, 0.1)),
        specular: Color::splat(0.6),
        shininess: 80.0,
        ..Material::default()
    });
    let mirror = scene.add_material(Material {
        diffuse: 0.05,
        reflect: Color::splat(0.9),
        ..Material::default()
    });
    let glass = scene.add_material(Material {
        diffuse: 0.0,
        ambient: 0.0,
        transmit: Color::splat(0.95),
        reflect: Color::splat(0.05),
        ior: 1.5,
        ..Material::default()
    });

    scene.objects.push(Object::new(
        Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)),
        floor,
    ));
    for (x, m) in [(-1.6, red), (0.0, mirror), (1.6, glass)] {
        let s = Sphere::new(Vec3::new(x, 0.7, 0.0), 0.7);
        scene.objects.push(Object::new(Shape::Sphere(s), m));
    }
    scene.lights.push(Light::Point {
        position: Vec3::new(-4.0, 6.0, -4.0),
        intensity: Color::splat(60.0),
        falloff: Falloff::InverseSquare,
        body: None,
    });
    // the BVH and the light sampler, after the last object and light
    scene.commit();
    Ok(scene)
}

#[allow(dead_code)] // (a test includes this file for `build`)
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "spheres.png".into()),
    );
    let scene = build()?;
    let progress = |done: usize, total: usize| {
        if done == total {
            eprintln!("rendered {total} tiles");
        }
    };
    let done = raydiant::render(&scene, &RenderOptions::default(), Some(&progress))?;
    raydiant::write_image(&done.image, &out, &scene.output)?;
    eprintln!(
        "{}: {:.3} s, {:.1} M rays/s",
        out.display(),
        done.seconds,
        done.stats.total_rays() as f64 * 1e-6 / done.seconds
    );
    Ok(())
}
