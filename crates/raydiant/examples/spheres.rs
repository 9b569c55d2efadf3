//! Builds a scene in code (no scene file) and renders it: three spheres on a checkered floor.
//!
//! `cargo run --release --example spheres -- spheres.png`
//!
//! (`tests/examples.rs` builds this scene through [`build`] and checks its picture.)

use raydiant::light::Falloff;
use raydiant::math::{Color, Vec3};
use raydiant::scene::{
    Background, Classic, Input, LightSpec, Location, MaterialSpec, ModelSpec, ObjectSpec,
    SceneBuilder, TextureSpec,
};
use raydiant::shape::{Plane, Shape, Sphere};
use raydiant::{Camera, RenderOptions, Scene};
use std::path::PathBuf;

/// The scene: a checkered floor, a red, a mirror and a glass sphere, one point light.
pub fn build() -> Result<Scene, Box<dyn std::error::Error>> {
    let here = Location::in_code();
    let mut b = SceneBuilder::new(here.clone());
    b.camera = Some(Camera::look_at(
        Vec3::new(0.0, 1.5, -5.0),
        Vec3::new(0.0, 0.7, 0.0),
        Vec3::Y,
        50.0,
    )?);
    b.settings.width = 480;
    b.settings.height = 320;
    b.settings.spp = 4;
    b.background = Background::Gradient {
        top: Color::new(0.3, 0.5, 0.9),
        bottom: Color::new(0.9, 0.9, 1.0),
        up: Vec3::Y,
        power: 1.0,
    };
    b.ambient_light = Color::splat(0.1);

    // classic (Whitted) materials: the lecture's coefficients
    let classic = |color: Option<Input>, classic: Classic| MaterialSpec {
        color,
        classic,
        ..MaterialSpec::new(ModelSpec::Classic)
    };
    let checker = TextureSpec::Checker {
        even: Color::splat(0.9),
        odd: Color::splat(0.2),
        scale: 1.0,
    };
    let checker = b.texture(None, checker, &here)?;
    let floor = classic(
        Some(Input::Texture(raydiant::scene::TextureRef::Id(checker))),
        Classic::default(),
    );
    let red = classic(
        Some(Input::Value(Color::new(0.8, 0.1, 0.1))),
        Classic {
            specular: Color::splat(0.6),
            shininess: 80.0,
            ..Classic::default()
        },
    );
    let mirror = classic(
        None,
        Classic {
            diffuse: 0.05,
            reflect: Color::splat(0.9),
            ..Classic::default()
        },
    );
    let glass = MaterialSpec {
        ambient: 0.0,
        ..classic(
            None,
            Classic {
                diffuse: 0.0,
                transmit: Color::splat(0.95),
                reflect: Color::splat(0.05),
                ior: 1.5,
                ..Classic::default()
            },
        )
    };
    let floor = b.material(Some("floor"), floor, &here)?;
    let floor_plane = Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y));
    b.object(ObjectSpec::new(floor_plane).with_material(floor), &here)?;
    for (x, (name, m)) in [
        (-1.6, ("red", red)),
        (0.0, ("mirror", mirror)),
        (1.6, ("glass", glass)),
    ] {
        let m = b.material(Some(name), m, &here)?;
        let s = Sphere::new(Vec3::new(x, 0.7, 0.0), 0.7);
        b.object(ObjectSpec::new(Shape::Sphere(s)).with_material(m), &here)?;
    }
    b.light(
        LightSpec::Point {
            position: Vec3::new(-4.0, 6.0, -4.0),
            intensity: Color::splat(60.0),
            falloff: Falloff::InverseSquare,
            body: None,
        },
        &here,
    )?;
    // names resolved, the BVH and the light sampler built: ready to render
    Ok(b.build()?)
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
    raydiant::write_image(&done.image, &out, scene.output())?;
    eprintln!(
        "{}: {:.3} s, {:.1} M rays/s",
        out.display(),
        done.seconds,
        done.stats.total_rays() as f64 * 1e-6 / done.seconds
    );
    Ok(())
}
