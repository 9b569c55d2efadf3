//! Integrators: given a camera ray, the light that comes back along it.

pub mod light;
mod path;
pub mod whitted;

pub use light::LightTracer;
pub use path::{power_heuristic, PathTracer};
pub use whitted::Whitted;

use crate::math::{Color, Ray};
use crate::sampler::SampleRef;
use crate::scene::Scene;

/// Where a path meets a surface, as its BSDF sees it: the shading normal (bent by the material's
/// normal map) and the geometric normal, both turned to the side the ray arrives from, with the
/// hit's surface coordinates and tangent.
pub(crate) fn shading_point(
    m: &crate::material::Material,
    hit: &crate::scene::Hit,
) -> (crate::material::ShadingPoint, crate::math::Vec3) {
    let ns = m.shading_normal(hit.ns, hit.dpdu, hit.uv);
    let (n, ng) = if hit.front_face {
        (ns, hit.ng)
    } else {
        (-ns, -hit.ng)
    };
    let sp = crate::material::ShadingPoint {
        n,
        uv: hit.uv,
        dpdu: hit.dpdu,
        front_face: hit.front_face,
    };
    (sp, ng)
}

/// Rays traced, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Rays from the camera, one per sample.
    pub camera_rays: u64,
    /// Reflected and refracted rays.
    pub secondary_rays: u64,
    /// Shadow feelers toward lights.
    pub shadow_rays: u64,
    /// Samples that came out NaN or infinite and were dropped.
    pub bad_samples: u64,
    /// Camera samples whose Whitted ray tree reached [`whitted::MAX_TREE_RAYS`] rays and was cut
    /// there.
    pub cut_trees: u64,
}

impl Stats {
    /// Camera, secondary and shadow rays together.
    pub fn total_rays(&self) -> u64 {
        self.camera_rays + self.secondary_rays + self.shadow_rays
    }

    /// Adds another tile's counts to these.
    pub fn add(&mut self, o: &Stats) {
        self.camera_rays += o.camera_rays;
        self.secondary_rays += o.secondary_rays;
        self.shadow_rays += o.shadow_rays;
        self.bad_samples += o.bad_samples;
        self.cut_trees += o.cut_trees;
    }
}

/// One call per camera sample, so a trait object.
pub trait Integrator: Sync {
    /// Radiance arriving along the camera ray `ray`; `sample` gives the sample's random numbers.
    fn li(&self, scene: &Scene, ray: &Ray, sample: &SampleRef, stats: &mut Stats) -> Color;
}
