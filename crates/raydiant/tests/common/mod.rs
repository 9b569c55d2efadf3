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
