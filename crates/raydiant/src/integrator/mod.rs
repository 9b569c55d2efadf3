//! Integrators: given a camera ray, the light that comes back along it.

pub mod bdpt;
mod grid;
pub mod light;
mod path;
pub mod photon;
pub mod sppm;
pub mod whitted;

pub use bdpt::vcm;
pub use light::LightTracer;
pub use path::{power_heuristic, PathTracer};
pub use sppm::Sppm;
pub use whitted::Whitted;

use crate::math::{offset_ray_origin, Color, Ray, Vec3};
use crate::sampler::SampleRef;
use crate::scene::Scene;

/// Where a path meets a surface, as its BSDF sees it: the shading normal (bent by the material's
/// normal map) and the geometric normal, both turned to the side the ray arrives from, with the
/// hit's surface coordinates and tangent. `toward` is the direction back along the ray.
pub(crate) fn shading_point(
    m: &crate::material::Material,
    hit: &crate::scene::Hit,
    toward: Vec3,
) -> (crate::material::ShadingPoint, crate::math::Vec3) {
    let tex = hit.tex();
    let ns = m
        .bump_normal(hit.ns, hit.ng, hit.dpdu, hit.dpdv, &tex)
        .unwrap_or_else(|| m.shading_normal(hit.ns, hit.dpdu, hit.bitangent_sign, &tex));
    let (mut n, ng) = if hit.front_face {
        (ns, hit.ng)
    } else {
        (-ns, -hit.ng)
    };
    let unbent = (m.normal_map_mitsuba && m.bends_normal()).then(|| {
        let n0 = if hit.front_face { hit.ns } else { -hit.ns };
        // a bent normal facing away from the viewer (on the other side of the view direction
        // from the unbent one) is mirrored about the unbent normal, its tilt turned back
        // (Schüssler et al. 2017, as Mitsuba's normalmap does)
        if m.normal_map_flip && toward.dot(n0) * toward.dot(n) <= 0.0 {
            n = (n0 * (2.0 * n0.dot(n)) - n).normalize_or(n0);
        }
        n0
    });
    let sp = crate::material::ShadingPoint {
        n,
        tex,
        dpdu: hit.dpdu,
        front_face: hit.front_face,
        unbent,
    };
    (sp, ng)
}

/// A surface point of a camera path, for next-event estimation: where it is, its shading and
/// geometric normals (on the side the path arrives from), the direction back along the path,
/// the BSDF there and the moment.
pub(crate) struct Vertex<'a> {
    pub(crate) p: Vec3,
    pub(crate) n: Vec3,
    pub(crate) ng: Vec3,
    pub(crate) wo: Vec3,
    pub(crate) bsdf: &'a crate::material::Bsdf,
    pub(crate) time: f32,
}

impl Vertex<'_> {
    /// The direct light: the light `drawn` for next-event estimation (where the BSDF has a
    /// part that is not a delta; weighted against the BSDF's sampling if `mis`) and every point,
    /// spot and directional light, added to `l` times `beta`.
    pub(crate) fn add_direct(
        &self,
        scene: &Scene,
        drawn: Option<crate::scene::LightDraw>,
        mis: bool,
        beta: Color,
        l: &mut Color,
        stats: &mut Stats,
    ) {
        if self.bsdf.has_smooth_part() {
            if let Some(ls) = drawn.and_then(|d| d.toward(scene, self.p)) {
                self.add_light(scene, &ls, mis, beta, l, stats);
            }
        }
        self.add_delta_lights(scene, beta, l, stats);
    }

    /// The light sample `ls` (an area light's or the sky's), shadowed, through the BSDF: adds
    /// `beta f L_i T |cos| w / pdf` to `l`, with `w` Veach's power heuristic against the BSDF's
    /// chance of drawing the same direction if `mis` (the path goes on and may find the light
    /// itself), else 1.
    #[inline]
    pub(crate) fn add_light(
        &self,
        scene: &Scene,
        ls: &crate::light::LightSample,
        mis: bool,
        beta: Color,
        l: &mut Color,
        stats: &mut Stats,
    ) {
        let cos_s = self.n.dot(ls.wi).abs();
        let f = if cos_s > 0.0 {
            self.bsdf.eval(self.wo, ls.wi)
        } else {
            Color::ZERO
        };
        if f == Color::ZERO {
            return;
        }
        stats.shadow_rays += 1;
        let o = offset_ray_origin(self.p, self.ng, ls.wi);
        // (stopping short of the light's own surface)
        let t_max = if ls.dist.is_finite() {
            (ls.point - o).length() * (1.0 - 1e-3)
        } else {
            f32::INFINITY
        };
        let through =
            scene.shadow_transmittance(&Ray::new(o, ls.wi).at_time(self.time), t_max, None);
        if through != Color::ZERO {
            let w = if mis {
                power_heuristic(ls.pdf, self.bsdf.pdf(self.wo, ls.wi))
            } else {
                1.0
            };
            *l += beta * f * ls.li * through * (cos_s * w / ls.pdf);
        }
    }

    /// Every point, spot and directional light, shadowed, through the BSDF: adds
    /// `beta f I_light T |cos|` to `l` for each (no other strategy finds them).
    pub(crate) fn add_delta_lights(
        &self,
        scene: &Scene,
        beta: Color,
        l: &mut Color,
        stats: &mut Stats,
    ) {
        for light in scene.lights() {
            if matches!(light, crate::light::Light::Area { .. }) {
                continue;
            }
            let Some(ls) = light.sample_li(self.p, (0.5, 0.5), 1.0) else {
                continue;
            };
            let cos_s = self.n.dot(ls.wi).abs();
            if cos_s <= 0.0 {
                continue;
            }
            let f = self.bsdf.eval(self.wo, ls.wi);
            if f == Color::ZERO {
                continue;
            }
            stats.shadow_rays += 1;
            let o = offset_ray_origin(self.p, self.ng, ls.wi);
            let t_max = if ls.dist.is_finite() {
                (ls.dist - (o - self.p).length()) * (1.0 - 1e-4)
            } else {
                f32::INFINITY
            };
            let through = scene.shadow_transmittance(
                &Ray::new(o, ls.wi).at_time(self.time),
                t_max,
                light.body(),
            );
            *l += beta * f * ls.li * through * cos_s;
        }
    }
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
