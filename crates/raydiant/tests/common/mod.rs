//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod small_render;

use raydiant::{RenderOptions, Scene};
use std::path::{Path, PathBuf};

/// The repository's root (two levels above this crate).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn scene(name: &str) -> Scene {
    raydiant::load_scene(&root().join("scenes").join(name)).expect("example scene loads")
}

/// An example scene at another resolution and number of samples.
pub fn scene_at(name: &str, width: u32, height: u32, spp: u32) -> Scene {
    let mut s = scene(name);
    s.settings_mut().width = width;
    s.settings_mut().height = height;
    s.settings_mut().spp = spp;
    s
}

pub fn render_rgb8(scene: &Scene, threads: usize, tile_size: u32) -> Vec<u8> {
    let opts = RenderOptions {
        threads: Some(threads),
        tile_size,
    };
    let done = raydiant::render(scene, &opts, None).expect("renders");
    done.image.to_rgb8(scene.output())
}

/// Tungsten's render of Bitterli's Cornell box, box-filtered from 1024x1024 down to 32x32
/// (`tests/data/cornell-32.exr`): what the integrators are checked against.
pub fn cornell_reference() -> raydiant::Image {
    raydiant::image_io::read_exr(&root().join("crates/raydiant/tests/data/cornell-32.exr"))
        .expect("the Cornell box reference")
}

/// Each channel's mean of `img` within `tol` (relative) of `reference`'s.
pub fn assert_means_within(img: &raydiant::Image, reference: &raydiant::Image, tol: f64) {
    let (a, b) = (img.mean(), reference.mean());
    for k in 0..3 {
        assert!(
            (a[k] / b[k] - 1.0).abs() < tol,
            "channel {k}: mean {} vs {}",
            a[k],
            b[k]
        );
    }
}

/// The scene renders the same 8-bit bytes on one thread (16-pixel tiles) and two (8-pixel).
pub fn assert_same_bytes_on_one_and_two_threads(scene: &Scene) {
    assert_eq!(render_rgb8(scene, 1, 16), render_rgb8(scene, 2, 8));
}

/// Error statistics of an 8-bit image against a reference of the same size.
pub struct Diff {
    /// Root mean square difference over all channels, in 8-bit steps.
    pub rmse: f64,
    /// Fraction of pixels whose largest channel difference exceeds the threshold.
    pub outliers: f64,
    pub max: u8,
}

pub fn diff(a: &[u8], b: &[u8], threshold: u8) -> Diff {
    assert_eq!(a.len(), b.len(), "image sizes differ");
    let mut se = 0.0f64;
    let mut out = 0usize;
    let mut max = 0u8;
    for (pa, pb) in a.chunks(3).zip(b.chunks(3)) {
        let d = (0..3).map(|k| pa[k].abs_diff(pb[k])).max().unwrap();
        max = max.max(d);
        if d > threshold {
            out += 1;
        }
        se += (0..3)
            .map(|k| (pa[k] as f64 - pb[k] as f64).powi(2))
            .sum::<f64>();
    }
    Diff {
        rmse: (se / a.len() as f64).sqrt(),
        outliers: out as f64 / (a.len() / 3) as f64,
        max,
    }
}

/// A builder for a scene made in a test, seen by `cam`.
pub fn builder(cam: raydiant::Camera) -> raydiant::scene::SceneBuilder {
    let mut b = raydiant::scene::SceneBuilder::new(raydiant::scene::Location::in_code());
    b.camera = Some(cam);
    b
}

/// Adds a finished material.
pub fn material(
    b: &mut raydiant::scene::SceneBuilder,
    m: raydiant::material::Material,
) -> raydiant::scene::MaterialId {
    b.finished_material(m, &raydiant::scene::Location::in_code())
        .expect("a material without references")
}

/// Adds a shape of material `m` in world coordinates.
pub fn add(
    b: &mut raydiant::scene::SceneBuilder,
    shape: raydiant::shape::Shape,
    m: raydiant::scene::MaterialId,
) -> raydiant::scene::ObjectId {
    add_object(b, raydiant::scene::ObjectSpec::new(shape).with_material(m))
}

/// Adds an object.
pub fn add_object(
    b: &mut raydiant::scene::SceneBuilder,
    o: raydiant::scene::ObjectSpec,
) -> raydiant::scene::ObjectId {
    b.object(o, &raydiant::scene::Location::in_code())
        .expect("a shape that can be rendered")
}

/// Chi-square goodness of fit of sampled directions against their density, over a grid of
/// theta x phi cells on the sphere about `n` (Mitsuba's approach): `draw(k)` is sample `k` (or
/// none), `pdf(w)` the density it claims (solid angle); the expected count of each cell is the
/// pdf integrated over it (by a fine quadrature); cells expecting fewer than 5 are pooled.
/// Returns the statistic and its degrees of freedom. For every sampler of directions: BSDFs,
/// lights' emission, the camera's rays.
pub fn chi_square_directions(
    n: raydiant::math::Vec3,
    samples: u32,
    draw: impl Fn(u32) -> Option<raydiant::math::Vec3>,
    pdf: impl Fn(raydiant::math::Vec3) -> f32,
) -> (f64, usize) {
    use raydiant::math::Vec3;
    let (nt, np) = (16usize, 32usize);
    let (t, b) = raydiant::math::orthonormal_basis(n);
    let cell = |w: Vec3| {
        let (x, y, z) = (w.dot(t), w.dot(b), w.dot(n));
        let theta = z.clamp(-1.0, 1.0).acos();
        let phi = y.atan2(x) + std::f32::consts::PI;
        let i = ((theta / std::f32::consts::PI) * nt as f32) as usize;
        let j = ((phi / (2.0 * std::f32::consts::PI)) * np as f32) as usize;
        i.min(nt - 1) * np + j.min(np - 1)
    };
    let mut observed = vec![0f64; nt * np];
    for k in 0..samples {
        if let Some(w) = draw(k) {
            observed[cell(w)] += 1.0;
        }
    }
    let mut expected = vec![0f64; nt * np];
    let q = 8; // quadrature points per cell side
    for i in 0..nt {
        for j in 0..np {
            let mut e = 0.0f64;
            for a in 0..q {
                for c in 0..q {
                    let theta =
                        (i as f32 + (a as f32 + 0.5) / q as f32) / nt as f32 * std::f32::consts::PI;
                    let phi = (j as f32 + (c as f32 + 0.5) / q as f32) / np as f32
                        * 2.0
                        * std::f32::consts::PI
                        - std::f32::consts::PI;
                    let w = t * (theta.sin() * phi.cos())
                        + b * (theta.sin() * phi.sin())
                        + n * theta.cos();
                    let area = theta.sin()
                        * (std::f32::consts::PI / nt as f32)
                        * (2.0 * std::f32::consts::PI / np as f32)
                        / (q * q) as f32;
                    e += (pdf(w) * area) as f64;
                }
            }
            expected[i * np + j] = e * samples as f64;
        }
    }
    let (mut chi2, mut dof, mut pool_o, mut pool_e) = (0.0, 0usize, 0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pool_o += o;
            pool_e += e;
        } else {
            chi2 += (o - e).powi(2) / e;
            dof += 1;
        }
    }
    if pool_e >= 5.0 {
        chi2 += (pool_o - pool_e).powi(2) / pool_e;
        dof += 1;
    }
    (chi2, dof.saturating_sub(1))
}

/// A Lambertian floor (albedo `rho`) at height 0, a point light of intensity `i` at height `h`,
/// and a perfect mirror facing down at height `top`, seen by `cam`: the floor is lit by the
/// light and by its image in the mirror, at height `2 top - h`.
pub fn mirror_room(cam: raydiant::Camera, rho: f32, i: f32, h: f32, top: f32) -> Scene {
    use raydiant::material::{Material, Model};
    use raydiant::math::{Color, Vec3};
    use raydiant::scene::{LightSpec, Location};
    use raydiant::shape::{Plane, Shape};
    use raydiant::texture::Texture;
    let mut b = builder(cam);
    let floor = material(
        &mut b,
        Material {
            model: Model::Diffuse,
            color: Texture::Constant(Color::splat(rho)),
            ..Material::default()
        },
    );
    let mirror = material(
        &mut b,
        Material {
            model: Model::Classic,
            color: Texture::Constant(Color::ZERO),
            diffuse: 0.0,
            specular: Color::ZERO,
            reflect: Color::ONE,
            ..Material::default()
        },
    );
    add(&mut b, Shape::Plane(Plane::new(Vec3::ZERO, Vec3::Y)), floor);
    add(
        &mut b,
        Shape::Plane(Plane::new(Vec3::new(0.0, top, 0.0), -Vec3::Y)),
        mirror,
    );
    b.light(
        LightSpec::Point {
            position: Vec3::new(0.0, h, 0.0),
            intensity: Color::splat(i),
            falloff: raydiant::light::Falloff::InverseSquare,
            body: None,
        },
        &Location::in_code(),
    )
    .unwrap();
    b.build().unwrap()
}

/// A floor under a glowing object (`shape`: one TOML table, given the name `glow` and the
/// emissive material here), seen from above at 16x16, 1024 spp, direct light only; `light` says
/// whether the object is also an `[[area_light]]` (sampled by area) or only a glowing surface
/// (found by the BSDF's rays). The two are estimates of the same image.
pub fn glowing_over_floor(shape: &str, light: bool, integrator: &str) -> Scene {
    let light = if light {
        "[[area_light]]\nobject = \"glow\"\n"
    } else {
        ""
    };
    glowing_over_floor_with(shape, light, integrator)
}

/// [`glowing_over_floor`] with the area light's table as given (`""`: none): an open surface,
/// which glows on both sides when it is not a light, is compared as a two-sided light.
pub fn glowing_over_floor_with(shape: &str, light: &str, integrator: &str) -> Scene {
    let src = format!(
        r#"
[camera]
position = [0, 6, -0.01]
look_at = [0, 0, 0]
fov = 50

[render]
resolution = [16, 16]
spp = 1024
max_depth = 1
integrator = "{integrator}"
sampler = "independent"

[material.floor]
type = "diffuse"
color = 0.5

[material.glow]
type = "diffuse"
color = 0
emission = 2

[[plane]]
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"

{shape}name = "glow"
material = "glow"
{light}
"#
    );
    raydiant::parse_scene(&src, std::path::Path::new("glow.toml")).unwrap()
}

/// The integrators a new shape must render alike (VCM shares BDPT's code).
pub const EVERY_INTEGRATOR: [raydiant::scene::IntegratorKind; 5] = [
    raydiant::scene::IntegratorKind::Whitted,
    raydiant::scene::IntegratorKind::Path,
    raydiant::scene::IntegratorKind::Light,
    raydiant::scene::IntegratorKind::Bdpt,
    raydiant::scene::IntegratorKind::Sppm,
];

/// Adds a point light of `intensity` that dims with the square of the distance.
pub fn point_light(
    b: &mut raydiant::scene::SceneBuilder,
    position: raydiant::math::Vec3,
    intensity: f32,
) {
    b.light(
        raydiant::scene::LightSpec::Point {
            position,
            intensity: raydiant::math::Color::splat(intensity),
            falloff: raydiant::light::Falloff::InverseSquare,
            body: None,
        },
        &raydiant::scene::Location::in_code(),
    )
    .expect("a point light");
}

/// The image of a scene rendered with the default options.
pub fn render_image(scene: &Scene) -> raydiant::Image {
    raydiant::render(scene, &RenderOptions::default(), None)
        .expect("the scene renders")
        .image
}

/// How many pixels of two images of one size differ by more than `tol` in some channel.
pub fn pixels_differing(a: &raydiant::Image, b: &raydiant::Image, tol: f32) -> usize {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| (0..3).any(|k| (p[k] - q[k]).abs() > tol))
        .count()
}
