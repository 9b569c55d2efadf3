//! # raydiant
//!
//! A ray tracer that follows the classic ray-tracing lecture (ray casting, ray-object intersection,
//! Whitted recursion with shadow rays, reflection and refraction, Phong lighting) and grows toward
//! physically based rendering.
//!
//! ```no_run
//! use std::path::Path;
//! let scene = raydiant::load_scene(Path::new("scenes/whitted.toml"))?;
//! let done = raydiant::render(&scene, &raydiant::RenderOptions::default(), None)?;
//! raydiant::write_image(&done.image, Path::new("whitted.png"), scene.output())?;
//! # Ok::<(), raydiant::Error>(())
//! ```
//!
//! A scene can also be built in code, through [`scene::SceneBuilder`] (the one way to a scene, that
//! every front end takes): see `examples/spheres.rs`.
//!
//! Data flow: scene file -> [`scene::desc::SceneDesc`] (serde) -> [`scene::SceneBuilder`] ->
//! [`Scene`] -> [`render()`]: tiles
//! in parallel, a camera ray per sample -> integrator ([`integrator::Whitted`]) -> [`Image`] ->
//! [`write_image`].

#![warn(missing_docs)]
// `!(a <= b)` is how this crate says "not (a <= b), or a NaN": it is meant, not a slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod aov;
pub mod camera;
pub mod error;
pub mod expr;
pub mod files;
pub mod film;
pub mod image_io;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod names;
pub mod noise;
pub mod part;
pub mod render;
pub mod sampler;
pub mod scene;
pub mod shape;
pub mod texture;

pub use camera::Camera;
pub use error::Error;
pub use image_io::{check_output_path, read_rgb8, write_image, Image};
pub use names::Named;
pub use render::{
    render, render_part, render_rounds, RenderOptions, Rendered, RenderedPart, RenderedRounds,
    Rounds,
};
pub use scene::{load_scene, parse_scene, Scene};
