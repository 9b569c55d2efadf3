//! Arbitrary output variables (AOVs): images of what the camera sees beside the beauty image,
//! for denoisers and compositing.
//!
//! - **albedo** and **normal** are defined as denoisers (Intel Open Image Denoise, OptiX) expect
//!   them: at the *first non-specular hit*. A camera ray is followed through perfect mirrors and
//!   clear glass (BSDFs with no smooth part: the direction they scatter to is drawn, and its
//!   weight, the mirror's or glass's tint, multiplies the albedo), to the first surface with a
//!   smooth lobe. There the albedo is the BSDF's directional albedo `rho(w_o) = integral f |cos|`,
//!   estimated by one BSDF sample's weight `f |cos| / pdf` for each AOV sample (exact for a
//!   Lambertian surface, whose cosine-sampled weight is its reflectance). The normal is that
//!   surface's shading normal (after bump and normal maps), in world space, pointing out of the
//!   surface. A ray that leaves the scene gives albedo 0 and normal 0.
//! - **depth**, **position**, **object_id** and **material_id** are of the *first* hit.
//!   Depth is the distance along the camera's forward axis, `(p - eye) . forward` (a plane
//!   facing the camera has one depth); position is the world-space point. The ids are the
//!   object's and the material's index in the scene plus one, 0 where the ray hits nothing,
//!   and come from the ray through the pixel's centre (an id is not averaged).
//! - **variance** and **samples** come from the beauty render's own samples
//!   ([`crate::film::Film::moments`]): the variance of the pixel's mean, `s^2 / n` per channel
//!   (`s^2` the sample variance of its `n` samples' radiance), and `n`.
//!
//! Albedo, normal, depth and position are the box-filtered mean over the pixel's first
//! [`AOV_SAMPLES`] samples (the same positions in the pixel, lens points and moments as the
//! beauty image's samples), so edges are antialiased as the image is.

use crate::error::Error;
use crate::film::Film;
use crate::math::Ray;
use crate::sampler::SampleRef;
use crate::scene::Scene;
use rayon::prelude::*;

/// An AOV, by name in scene files and on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Aov {
    /// The first non-specular hit's directional albedo (RGB).
    Albedo,
    /// The first non-specular hit's shading normal, world space (XYZ).
    Normal,
    /// The first hit's distance along the camera's forward axis (Z).
    Depth,
    /// The first hit's world-space position (XYZ).
    Position,
    /// The first hit's object index plus one (0: nothing).
    ObjectId,
    /// The first hit's material index plus one (0: nothing).
    MaterialId,
    /// The variance of the pixel's value, per channel (RGB).
    Variance,
    /// The samples the pixel took (its own, as adaptive sampling counts them).
    Samples,
}

crate::names::named!(Aov, "AOV" {
    Albedo = "albedo",
    Normal = "normal",
    Depth = "depth",
    Position = "position",
    ObjectId = "object_id",
    MaterialId = "material_id",
    Variance = "variance",
    Samples = "samples",
});

/// Most samples of a pixel that the geometric AOVs (albedo, normal, depth, position) average:
/// they converge long before the beauty image, and cost a camera ray (and the specular chain)
/// each.
pub const AOV_SAMPLES: u32 = 64;

/// Longest chain of specular bounces followed to the first non-specular hit.
const MAX_SPECULAR: u32 = 16;

impl Aov {
    /// The channels' names in an OpenEXR file: `albedo.R`, `normal.X`, `depth.Z`, ...
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            Aov::Normal => &["normal.X", "normal.Y", "normal.Z"],
            Aov::Depth => &["depth.Z"],
            Aov::Position => &["position.X", "position.Y", "position.Z"],
            Aov::ObjectId => &["object_id.id"],
            Aov::MaterialId => &["material_id.id"],
            Aov::Variance => &["variance.R", "variance.G", "variance.B"],
            Aov::Samples => &["samples.N"],
        }
    }

    /// True for the AOVs made from the beauty render's sample moments.
    pub fn from_moments(self) -> bool {
        matches!(self, Aov::Variance | Aov::Samples)
    }
}

/// One AOV's image: its channels, each a row-major plane of `width x height` values.
#[derive(Clone, Debug, PartialEq)]
pub struct AovImage {
    /// Which AOV.
    pub aov: Aov,
    /// One plane per channel of [`Aov::channels`].
    pub planes: Vec<Vec<f32>>,
}

/// What one camera sample sees for the geometric AOVs.
#[derive(Clone, Copy, Default)]
struct Seen {
    albedo: [f32; 3],
    normal: [f32; 3],
    depth: f32,
    position: [f32; 3],
}

/// Follows `ray` to its first hit and on through specular surfaces to the first non-specular
/// one. `None` where the camera ray hits nothing.
fn trace(scene: &Scene, ray: &Ray, sample: &SampleRef) -> Option<Seen> {
    let cam = &scene.camera;
    let first = scene.intersect(ray, ray.t_max)?;
    let mut seen = Seen {
        depth: (first.p - cam.position).dot(cam.forward),
        position: first.p.to_array(),
        ..Seen::default()
    };
    let mut hit = first;
    let mut ray = *ray;
    let mut tint = crate::math::Color::ONE;
    for bounce in 0..MAX_SPECULAR {
        let m = &scene.materials[hit.material as usize];
        let wo = -ray.d;
        let (sp, ng) = crate::integrator::shading_point(m, &hit, wo);
        let bsdf = crate::material::Bsdf::new(&scene.materials, hit.material, &sp);
        let dim = crate::sampler::dims::PATH.at(bounce, 3);
        let u_lobe = sample.get1(crate::sampler::dims::PATH.at(bounce, 2));
        let drawn = bsdf.sample(wo, u_lobe, sample.get2(dim));
        if bsdf.has_smooth_part() {
            // the outward normal: the shading point's faces the viewer
            let n = if hit.front_face { sp.n } else { -sp.n };
            seen.normal = n.to_array();
            if let Some(bs) = drawn {
                seen.albedo = (tint * bs.weight).to_array();
            }
            return Some(seen);
        }
        let Some(bs) = drawn else {
            return Some(seen);
        };
        tint *= bs.weight;
        ray = Ray::new(crate::math::offset_ray_origin(hit.p, ng, bs.wi), bs.wi).at_time(ray.time);
        match scene.intersect(&ray, f32::INFINITY) {
            Some(h) => hit = h,
            None => return Some(seen),
        }
    }
    Some(seen)
}

/// The geometric AOVs of `aovs` (albedo, normal, depth, position, object and material ids;
/// the others are left out) of the whole image, on `threads` worker threads.
pub fn render_aovs(
    scene: &Scene,
    threads: Option<usize>,
    aovs: &[Aov],
) -> Result<Vec<AovImage>, Error> {
    let wanted: Vec<Aov> = aovs.iter().copied().filter(|a| !a.from_moments()).collect();
    if wanted.is_empty() {
        return Ok(Vec::new());
    }
    let s = scene.settings();
    let (w, h) = (s.width, s.height);
    let n = s.spp.min(AOV_SAMPLES);
    // per pixel: albedo 3, normal 3, depth, position 3, object, material
    let rows = || {
        (0..h)
            .into_par_iter()
            .map(|y| {
                let mut row = Vec::with_capacity(w as usize);
                for x in 0..w {
                    let mut sum = [0.0f32; 10];
                    let mut sample = SampleRef::new(s.sampler, s.seed, x, y, 0, s.spp);
                    for i in 0..n {
                        sample.set_index(i);
                        let (u, v) = if s.spp == 1 {
                            (0.5, 0.5)
                        } else {
                            sample.get2(crate::sampler::dims::PIXEL)
                        };
                        let ray =
                            crate::render::camera_ray(scene, &sample, x as f32 + u, y as f32 + v);
                        if let Some(seen) = trace(scene, &ray, &sample) {
                            let v = seen
                                .albedo
                                .iter()
                                .chain(&seen.normal)
                                .chain([&seen.depth])
                                .chain(&seen.position);
                            for (a, b) in sum.iter_mut().zip(v) {
                                *a += b;
                            }
                        }
                    }
                    let mut px = sum.map(|v| v / n as f32);
                    // the ids: of the ray through the centre (the lens's centre, the shutter's
                    // opening)
                    let centre = cam_centre_ray(scene, x, y);
                    let ids = scene.intersect(&centre, centre.t_max);
                    let ids = ids.map_or([0.0, 0.0], |hit| {
                        [(hit.object + 1) as f32, (hit.material + 1) as f32]
                    });
                    for v in &mut px {
                        if !v.is_finite() {
                            *v = 0.0;
                        }
                    }
                    row.push((px, ids));
                }
                row
            })
            .collect::<Vec<_>>()
    };
    let rows = crate::render::on_threads(threads, rows)?;
    let pixels: Vec<&Px> = rows.iter().flatten().collect();
    Ok(wanted
        .iter()
        .map(|&aov| {
            let plane = |f: &dyn Fn(&Px) -> f32| pixels.iter().map(|p| f(p)).collect::<Vec<f32>>();
            let planes = match aov {
                Aov::Albedo => (0..3).map(|k| plane(&|p| p.0[k])).collect(),
                Aov::Normal => (3..6).map(|k| plane(&|p| p.0[k])).collect(),
                Aov::Depth => vec![plane(&|p| p.0[6])],
                Aov::Position => (7..10).map(|k| plane(&|p| p.0[k])).collect(),
                Aov::ObjectId => vec![plane(&|p| p.1[0])],
                Aov::MaterialId => vec![plane(&|p| p.1[1])],
                Aov::Variance | Aov::Samples => unreachable!("left out above"),
            };
            AovImage { aov, planes }
        })
        .collect())
}

/// A pixel's geometric AOVs: albedo, normal, depth, position (10 values), and its object and
/// material ids.
type Px = ([f32; 10], [f32; 2]);

/// The camera ray through the centre of pixel `(x, y)`, the lens's centre and the shutter's
/// opening.
fn cam_centre_ray(scene: &Scene, x: u32, y: u32) -> Ray {
    let s = scene.settings();
    let cam = &scene.camera;
    cam.generate_ray(
        s.width,
        s.height,
        x as f32 + 0.5,
        y as f32 + 0.5,
        (0.5, 0.5),
        0.0,
    )
}

/// The AOVs of `aovs` made from the film's sample moments (variance, samples); an error where
/// the film has none.
pub fn moment_aovs(film: &Film, aovs: &[Aov]) -> Result<Vec<AovImage>, Error> {
    let wanted: Vec<Aov> = aovs.iter().copied().filter(|a| a.from_moments()).collect();
    if wanted.is_empty() {
        return Ok(Vec::new());
    }
    let Some(m) = film.moments() else {
        return Err(Error::Options(
            "the variance and samples AOVs need the film's sample moments, which this render did not keep".into(),
        ));
    };
    Ok(wanted
        .iter()
        .map(|&aov| {
            let planes = match aov {
                Aov::Samples => vec![m.iter().map(|p| p.count() as f32).collect()],
                _ => (0..3)
                    .map(|k| m.iter().map(|p| p.variance_of_mean()[k]).collect())
                    .collect(),
            };
            AovImage { aov, planes }
        })
        .collect())
}
