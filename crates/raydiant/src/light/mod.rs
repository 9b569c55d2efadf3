//! Light sources: the classic ray tracer's point, directional and spot lights, and area lights
//! (an emissive quad, disk, sphere, triangle, polygon or mesh) for soft shadows.

pub mod emit;
pub mod environment;

use crate::math::{concentric_disk, orthonormal_basis, Color, Vec3};
pub use emit::EmissionSample;
pub use environment::{EnvFilter, EnvOptions, Environment};

/// Most `samples` per side of an area light (256: 65,536 shadow feelers per shaded point).
pub const MAX_AREA_SAMPLES: u32 = 256;

/// How a point or spot light's intensity falls with distance `r`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Falloff {
    /// `I / r^2`: physically right.
    #[default]
    InverseSquare,
    /// `I`: the classic (and POV-Ray's default) choice.
    None,
}

crate::names::named!(Falloff, "falloff" {
    InverseSquare = "inverse_square",
    None = "none",
});

impl Falloff {
    #[inline]
    fn apply(self, i: Color, dist2: f32) -> Color {
        match self {
            Falloff::InverseSquare => i / dist2,
            Falloff::None => i,
        }
    }
}

/// The surface of an area light in world coordinates, sampled uniformly by area.
#[derive(Clone, Debug, PartialEq)]
pub enum Emitter {
    /// `corner + u edge_u + v edge_v`; emits on the side of `edge_u x edge_v`.
    Quad {
        /// One corner.
        corner: Vec3,
        /// The first edge from the corner.
        edge_u: Vec3,
        /// The second edge from the corner.
        edge_v: Vec3,
    },
    /// Emits on the side of `normal`.
    Disk {
        /// Centre of the disk.
        center: Vec3,
        /// Unit normal, toward the emitting side.
        normal: Vec3,
        /// Outer radius.
        radius: f32,
        /// Radius of the hole (0 for none).
        inner_radius: f32,
    },
    /// Emits outward.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// Triangles, each emitting on the side of `(b - a) x (c - a)` ([`Emitter::triangles`]).
    Triangles(TriangleSet),
    /// Emits outward.
    Torus(crate::shape::Torus),
    /// A surface of revolution, placed by a transform that scales all axes alike; emits outward.
    Lathe(Box<PlacedLathe>),
}

/// A [`crate::shape::Lathe`] (about its own y axis) where an area light puts it in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedLathe {
    /// The lathe in its own space.
    pub lathe: crate::shape::Lathe,
    /// Its place: a rotation, a translation and a scale the same on every axis.
    pub to_world: crate::math::Transform,
    /// That scale (areas grow by its square).
    pub scale: f32,
}

/// Triangles `(a, b, c)` laid out for picking one in proportion to its area in one read of
/// memory: Walker's alias table (Vose's construction), each entry holding its triangle, the
/// chance of keeping it and the entry to go to otherwise, in one 64-byte cache line. A number
/// `u` picks entry `floor(u n)`; its fraction decides between the entry's own triangle and its
/// alias, and is stretched back to `[0, 1)` for the point in the triangle. Picking by a search of
/// the cumulative areas read 17 scattered sums and then the triangle (a cache miss each: most
/// of an emissive bunny's light sampling); this reads one line, and a second where the alias
/// is taken (rarely, for triangles of about the same area).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleSet {
    entries: Vec<AliasTriangle>,
    /// The summed area, computed once (light sampling asks for it at every shaded point).
    area: f32,
}

/// One entry of a [`TriangleSet`]'s alias table.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
struct AliasTriangle {
    tri: [Vec3; 3],
    /// The chance of keeping this entry's triangle, in `[0, 1]`.
    keep: f32,
    /// The entry whose triangle is taken otherwise.
    alias: u32,
}

impl TriangleSet {
    /// The triangles, in the order they were given.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [Vec3; 3]> + '_ {
        self.entries.iter().map(|e| e.tri)
    }

    /// The triangle for `u` in `[0, 1)`, picked in proportion to its area, and `u`'s fraction
    /// within the pick, in `[0, 1)`.
    #[inline]
    fn pick(&self, u: f32) -> (&[Vec3; 3], f32) {
        let n = self.entries.len();
        let x = u * n as f32;
        let i = (x as usize).min(n - 1);
        let f = (x - i as f32).clamp(0.0, 1.0);
        let e = &self.entries[i];
        let below_one = 1.0 - f32::EPSILON / 2.0;
        if f < e.keep {
            (&e.tri, (f / e.keep).min(below_one))
        } else {
            let rest = 1.0 - e.keep;
            let g = if rest > 0.0 { (f - e.keep) / rest } else { 0.5 };
            (&self.entries[e.alias as usize].tri, g.clamp(0.0, below_one))
        }
    }
}

/// Vose's alias table for the weights `w` (non-negative, a positive sum): for each entry the
/// chance of keeping it and the entry to go to otherwise, so that entry `i` is the outcome of a
/// uniform pick with probability `w_i / sum(w)`.
fn alias_table(w: &[f32]) -> Vec<(f32, u32)> {
    let n = w.len();
    let total: f64 = w.iter().map(|&x| x as f64).sum();
    // each entry's share times n: 1 is an entry that keeps itself exactly
    let mut scaled: Vec<f64> = w.iter().map(|&x| x as f64 * n as f64 / total).collect();
    let mut out = vec![(1.0f32, 0u32); n];
    for (i, o) in out.iter_mut().enumerate() {
        o.1 = i as u32;
    }
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        // s keeps its share and gives the rest of its slot to l
        out[s] = (scaled[s] as f32, l as u32);
        scaled[l] -= 1.0 - scaled[s];
        if scaled[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // what is left keeps itself (1, up to rounding)
    out
}

impl Emitter {
    /// Triangles with their alias table.
    pub fn triangles(tris: Vec<[Vec3; 3]>) -> Emitter {
        let areas: Vec<f32> = tris
            .iter()
            .map(|[a, b, c]| 0.5 * (*b - *a).cross(*c - *a).length())
            .collect();
        // (summed as the area was before it was kept, in the same order: the same bits)
        let area = areas.iter().sum::<f32>();
        let table = if area > 0.0 {
            alias_table(&areas)
        } else {
            (0..tris.len() as u32).map(|i| (1.0, i)).collect()
        };
        let entries = tris
            .into_iter()
            .zip(table)
            .map(|(tri, (keep, alias))| AliasTriangle { tri, keep, alias })
            .collect();
        Emitter::Triangles(TriangleSet { entries, area })
    }

    /// The surface area (the sum over triangles for a triangle set).
    pub fn area(&self) -> f32 {
        match self {
            Emitter::Quad { edge_u, edge_v, .. } => edge_u.cross(*edge_v).length(),
            Emitter::Disk {
                radius,
                inner_radius,
                ..
            } => std::f32::consts::PI * (radius * radius - inner_radius * inner_radius),
            Emitter::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
            Emitter::Triangles(set) => set.area,
            Emitter::Torus(t) => t.area(),
            Emitter::Lathe(l) => l.lathe.area() * l.scale * l.scale,
        }
    }

    /// Starts reading what [`Emitter::sample`] will read for `u` (a triangle set's entry, a
    /// random one of many: a cache miss), so that a caller that knows its numbers early has the
    /// memory arrive while it does other work. Changes nothing.
    #[inline]
    pub fn prefetch(&self, u: f32) {
        if let Emitter::Triangles(set) = self {
            let n = set.entries.len();
            crate::math::prefetch(&set.entries[((u * n as f32) as usize).min(n - 1)]);
        }
    }

    /// A point uniformly distributed over the surface for `(u, v)` uniform in `[0, 1)^2`, and the
    /// unit normal on the emitting side there. Strata of `(u, v)` map to compact patches.
    pub fn sample(&self, u: f32, v: f32) -> (Vec3, Vec3) {
        match self {
            Emitter::Quad {
                corner,
                edge_u,
                edge_v,
            } => (
                *corner + *edge_u * u + *edge_v * v,
                edge_u.cross(*edge_v).normalize(),
            ),
            Emitter::Disk {
                center,
                normal,
                radius,
                inner_radius,
            } => {
                // concentric map for the angle and a radius uniform in area between the rings
                let (x, y) = concentric_disk(u, v);
                let r01 = (x * x + y * y).sqrt();
                let (t, b) = orthonormal_basis(*normal);
                let r = (inner_radius * inner_radius
                    + r01 * r01 * (radius * radius - inner_radius * inner_radius))
                    .sqrt();
                let (cx, cy) = if r01 > 0.0 {
                    (x / r01, y / r01)
                } else {
                    (1.0, 0.0)
                };
                (*center + (t * cx + b * cy) * r, *normal)
            }
            Emitter::Sphere { center, radius } => {
                // z uniform in [-1, 1] and the angle uniform: uniform on the sphere (Archimedes)
                let z = 1.0 - 2.0 * u;
                let s = (1.0 - z * z).max(0.0).sqrt();
                let phi = 2.0 * std::f32::consts::PI * v;
                let n = Vec3::new(s * phi.cos(), s * phi.sin(), z);
                (*center + n * *radius, n)
            }
            Emitter::Triangles(set) => {
                let (&[a, b, c], uu) = set.pick(u);
                // uniform barycentrics: fold the unit square onto the triangle
                let (mut b1, mut b2) = (uu, v);
                if b1 + b2 > 1.0 {
                    b1 = 1.0 - b1;
                    b2 = 1.0 - b2;
                }
                (
                    a + (b - a) * b1 + (c - a) * b2,
                    (b - a).cross(c - a).normalize(),
                )
            }
            Emitter::Torus(t) => {
                // the area element is (R + r cos theta) dtheta r dphi: phi uniform, and theta by
                // inverting its distribution, (R theta + r sin theta) / (2 pi R) = v (Newton's
                // method; the function rises steadily, its slope R + r cos theta >= R - r > 0)
                let (rr, r) = (t.major_radius, t.minor_radius);
                let target = 2.0 * std::f32::consts::PI * rr * v;
                let mut theta = 2.0 * std::f32::consts::PI * v;
                for _ in 0..8 {
                    theta -= (rr * theta + r * theta.sin() - target) / (rr + r * theta.cos());
                }
                t.point(2.0 * std::f32::consts::PI * u, theta)
            }
            Emitter::Lathe(l) => {
                // uniform in the lathe's own space stays uniform under a similarity
                let (p, n) = l.lathe.sample(u, v);
                (l.to_world.point(p), l.to_world.normal(n))
            }
        }
    }
}

/// How a spot light fades from its full inner cone to its outer edge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpotEdge {
    /// `smoothstep` in the cosine of the angle from the axis (pbrt-v4's spot light).
    #[default]
    Smooth,
    /// Linearly in the angle itself (Mitsuba's `spot`).
    Linear,
}

crate::names::named!(SpotEdge, "spot light edge" {
    Smooth = "smooth",
    Linear = "linear",
});

/// A picture a spot light casts (a gobo, a slide): its intensity toward a direction `d` is
/// multiplied by a texture at the point where `d` pierces the picture's plane, one unit along
/// the light's axis. With the axis `a` and the picture's axes `x_u`, `x_v` (the directions in
/// which its `u` and `v` grow), that point is `d / (d.a)`, so
///
/// `u = 1/2 + (d.x_u / d.a) / (2 tan_u)`, `v = 1/2 + (d.x_v / d.a) / (2 tan_v)`:
///
/// the picture spans `tan_u` and `tan_v` either side of the axis at unit distance.
#[derive(Clone, Debug, PartialEq)]
pub struct Pattern {
    /// The direction across the picture in which `u` grows (perpendicular to the axis).
    pub u_axis: Vec3,
    /// The direction in which `v` grows.
    pub v_axis: Vec3,
    /// Half the picture's extent at unit distance, along `u` and `v`.
    pub tan_half: glam::Vec2,
    /// The picture.
    pub texture: crate::texture::Texture,
    /// A slide (a projector): nothing outside the picture, and the texture is the irradiance
    /// on the picture's plane, so the intensity carries `1 / cos^3` (a patch `dA` of the plane
    /// at distance `1 / cos` is seen at the angle `cos`: `dw = cos^3 dA`). Otherwise a gobo in
    /// a spot's cone: the texture multiplies the intensity (Mitsuba's spot `texture`).
    pub slide: bool,
}

impl Pattern {
    /// What the intensity toward the unit direction `d` is multiplied by; `axis` is the
    /// light's.
    pub fn factor(&self, d: Vec3, axis: Vec3) -> Color {
        let c = d.dot(axis);
        if c <= 0.0 {
            return Color::ZERO;
        }
        let x = glam::Vec2::new(d.dot(self.u_axis), d.dot(self.v_axis)) / c;
        let uv = glam::Vec2::splat(0.5) + x / (2.0 * self.tan_half);
        if self.slide {
            if !(0.0..=1.0).contains(&uv.x) || !(0.0..=1.0).contains(&uv.y) {
                return Color::ZERO;
            }
            return self.texture.eval(uv).max(Color::ZERO) / (c * c * c);
        }
        self.texture.eval(uv).max(Color::ZERO)
    }

    /// The cosine of the angle from the axis to the picture's corners: a slide's cone.
    pub fn cos_corner(&self) -> f32 {
        1.0 / (1.0 + self.tan_half.length_squared()).sqrt()
    }
}

/// A light source.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// A point light: intensity `I` from one point, falling off with distance as `falloff` says.
    Point {
        /// Where the light is.
        position: Vec3,
        /// Intensity (radiant intensity for the path tracer).
        intensity: Color,
        /// How the intensity falls with distance.
        falloff: Falloff,
        /// The object that is this light's visible body (a glowing sphere around it, as in
        /// Heckbert's program): a shadow feeler whose first hit is this object reaches the light.
        body: Option<u32>,
    },
    /// A light from infinitely far away, from one direction (the sun).
    Directional {
        /// Unit vector toward the light (opposite to the direction the light travels).
        to_light: Vec3,
        /// Radiance arriving along `-to_light` (irradiance on a surface facing it).
        radiance: Color,
    },
    /// A spot light: a point light limited to a cone, with a soft edge.
    Spot {
        /// Where the light is.
        position: Vec3,
        /// Unit vector along the cone's axis, away from the light.
        axis: Vec3,
        /// Intensity on the axis.
        intensity: Color,
        /// How the intensity falls with distance.
        falloff: Falloff,
        /// Cosine of the half-angle outside which there is no light.
        cos_outer: f32,
        /// Cosine of the half-angle inside which the light is full.
        cos_inner: f32,
        /// How it fades between the two.
        edge: SpotEdge,
        /// A picture it casts (a spot's gobo, a projector's slide); `None`: plain light.
        pattern: Option<std::sync::Arc<Pattern>>,
    },
    /// An emissive object seen as a light: the lecture's "area light as many point lights", with
    /// `samples x samples` shadow feelers to stratified points of it from each shaded point.
    Area {
        /// Index of the object in the scene.
        object: u32,
        /// Its surface in world coordinates, for sampling points on it.
        emitter: Emitter,
        /// Emitted radiance.
        radiance: Color,
        /// Shadow feelers per side: `samples^2` per shaded point (Whitted).
        samples: u32,
        /// Glows on both sides; else on the emitter's front (its normal's side) only.
        two_sided: bool,
    },
}

/// Light arriving at a point from one light, drawn by [`Light::sample_li`] (or, for the sky,
/// [`Environment::sample_li`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point toward the light, `L`.
    pub wi: Vec3,
    /// Distance to the light (infinite for a directional light or the sky).
    pub dist: f32,
    /// `dist^2`, as computed before its square root (the lecture's `1 / d^2`).
    pub dist2: f32,
    /// Incident light `I_light` at the point, before the cosine and shadowing: the radiance of
    /// an area light or the sky, the intensity over `r^2` of a point light.
    pub li: Color,
    /// The density of `wi` in solid angle, times the probability with which the caller chose
    /// this light (`p_choose`); for a point, spot or directional light (a delta in direction),
    /// `p_choose` alone.
    pub pdf: f32,
    /// True for a light that only this direction reaches the point from (point, spot,
    /// directional): no other strategy can find it, so no multiple importance sampling.
    pub delta: bool,
    /// The point of the light (`p + wi dist` where `dist` is finite).
    pub point: Vec3,
    /// `cos theta_light`, between the light's surface normal and `-wi` (1 for lights without a
    /// surface).
    pub cos_light: f32,
    /// The light's surface normal at `point`, toward its front (zero for lights without a
    /// surface).
    pub normal: Vec3,
}

/// From `p` toward a light at `position`: the unit direction, the distance and its square.
#[inline]
fn toward(position: Vec3, p: Vec3) -> (Vec3, f32, f32) {
    let v = position - p;
    let d2 = v.length_squared();
    let dist = d2.sqrt();
    (v / dist, dist, d2)
}

impl Light {
    /// The light arriving at `p`, or `None` where it gives none (outside a spot's cone, the back
    /// of a one-sided area light). For an area light, `u` picks the point (uniform by area, so
    /// strata of `u` are strata of the light); point, spot and directional lights ignore it.
    /// `p_choose` is the probability with which the caller chose this light among others
    /// (1 where it did not choose): the sample's pdf includes it.
    #[inline]
    pub fn sample_li(&self, p: Vec3, u: (f32, f32), p_choose: f32) -> Option<LightSample> {
        let delta = |wi: Vec3, dist: f32, d2: f32, li: Color, point: Vec3| LightSample {
            wi,
            dist,
            dist2: d2,
            li,
            pdf: p_choose,
            delta: true,
            point,
            cos_light: 1.0,
            normal: Vec3::ZERO,
        };
        match self {
            Light::Point {
                position,
                intensity,
                falloff,
                ..
            } => {
                let (wi, dist, d2) = toward(*position, p);
                Some(delta(
                    wi,
                    dist,
                    d2,
                    falloff.apply(*intensity, d2),
                    *position,
                ))
            }
            Light::Directional { to_light, radiance } => {
                Some(delta(*to_light, f32::INFINITY, f32::INFINITY, *radiance, p))
            }
            Light::Spot {
                position,
                axis,
                falloff,
                cos_outer,
                ..
            } => {
                let (wi, dist, d2) = toward(*position, p);
                if -wi.dot(*axis) <= *cos_outer {
                    return None;
                }
                // (with the smooth edge between the outer and inner cone)
                let li = falloff.apply(self.intensity_toward(-wi), d2);
                Some(delta(wi, dist, d2, li, *position))
            }
            Light::Area { emitter, .. } => {
                let (q, nq) = emitter.sample(u.0, u.1);
                self.li_from_point(p, q, nq, p_choose)
            }
        }
    }

    /// The light arriving at `p` from the point `q` of this area light, whose normal there is
    /// `nq` (a point from [`Emitter::sample`]: the second half of [`Light::sample_li`], for a
    /// caller that drew the point before it knew `p`). `None` for other lights, and from
    /// behind a one-sided light.
    #[inline]
    pub fn li_from_point(&self, p: Vec3, q: Vec3, nq: Vec3, p_choose: f32) -> Option<LightSample> {
        let Light::Area {
            emitter,
            radiance,
            two_sided,
            ..
        } = self
        else {
            return None;
        };
        let (wi, dist, d2) = toward(q, p);
        let cos_l = if *two_sided {
            nq.dot(wi).abs()
        } else {
            -nq.dot(wi)
        };
        if !(cos_l > 0.0) {
            return None;
        }
        Some(LightSample {
            wi,
            dist,
            dist2: d2,
            li: *radiance,
            // area to solid angle: a patch dA at distance d, tilted by theta_light, subtends
            // dw = cos(theta_light) dA / d^2, so pdf_w = d^2 / (cos A)
            pdf: p_choose * d2 / (cos_l * emitter.area()),
            delta: false,
            point: q,
            cos_light: cos_l,
            normal: nq,
        })
    }

    /// The density (solid angle, times `p_choose`) with which [`Light::sample_li`] from `from`
    /// draws the direction toward the point `q` of this light, whose surface there has the
    /// normal `ng` (either way out): 0 from behind a one-sided light, and for lights that are
    /// deltas in direction (no other strategy finds them).
    pub fn pdf_li(&self, from: Vec3, q: Vec3, ng: Vec3, p_choose: f32) -> f32 {
        let Light::Area {
            emitter, two_sided, ..
        } = self
        else {
            return 0.0;
        };
        let to = q - from;
        let d2 = to.length_squared();
        let c = ng.dot(to);
        if !*two_sided && c >= 0.0 {
            return 0.0;
        }
        let cos_l = c.abs() / d2.sqrt();
        if !(cos_l > 0.0) {
            return 0.0;
        }
        p_choose * d2 / (cos_l * emitter.area())
    }

    /// The object whose hit by a shadow feeler counts as reaching the light.
    pub fn body(&self) -> Option<u32> {
        match self {
            Light::Point { body, .. } => *body,
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square_and_none() {
        let l = |falloff| Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            intensity: Color::ONE,
            falloff,
            body: None,
        };
        let s = l(Falloff::InverseSquare)
            .sample_li(Vec3::ZERO, (0.5, 0.5), 1.0)
            .unwrap();
        assert!((s.li.x - 0.25).abs() < 1e-6 && (s.dist - 2.0).abs() < 1e-6);
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(
            l(Falloff::None)
                .sample_li(Vec3::ZERO, (0.5, 0.5), 1.0)
                .unwrap()
                .li,
            Color::ONE
        );
    }

    #[test]
    fn emitters_sample_their_area_uniformly() {
        // 1/pdf summed over stratified samples is the area; and the samples lie on the surface
        let sq = 2f32.sqrt();
        let emitters = [
            Emitter::Quad {
                corner: Vec3::ZERO,
                edge_u: Vec3::X * 2.0,
                edge_v: Vec3::Z * 3.0,
            },
            Emitter::Disk {
                center: Vec3::ONE,
                normal: Vec3::Y,
                radius: 2.0,
                inner_radius: 1.0,
            },
            Emitter::Sphere {
                center: Vec3::ZERO,
                radius: 1.5,
            },
            Emitter::triangles(vec![
                [Vec3::ZERO, Vec3::X, Vec3::Y],
                [Vec3::ZERO, Vec3::X * sq, Vec3::Z * sq],
            ]),
            Emitter::Torus(crate::shape::Torus::new(Vec3::ONE, Vec3::Y, 2.0, 0.5)),
            // a closed cylinder of radius 1 and height 2 (area 6 pi), halved and moved
            Emitter::Lathe(Box::new(PlacedLathe {
                lathe: crate::shape::Lathe::new(
                    (0..5).map(|i| [1.0, i as f32 - 1.0]).collect(),
                    false,
                )
                .unwrap(),
                to_world: crate::math::Transform::new(
                    glam::Affine3A::from_scale_rotation_translation(
                        glam::Vec3::splat(0.5),
                        glam::Quat::from_rotation_x(0.3),
                        glam::Vec3::ONE,
                    ),
                )
                .unwrap(),
                scale: 0.5,
            })),
        ];
        let pi = std::f32::consts::PI;
        let areas = [6.0, 3.0 * pi, 9.0 * pi, 1.5, 4.0 * pi * pi, 1.5 * pi];
        for (e, want) in emitters.iter().zip(areas) {
            assert!((e.area() - want).abs() < 1e-4 * want, "{e:?}");
            // the mean of the samples' first coordinate against the surface's centroid
            let n = 256;
            let mut mean = Vec3::ZERO;
            // (for the torus: the mean distance from its axis, R + r^2 / (2 R) when uniform in
            // area, R if the angle about the tube were uniform)
            let mut from_axis = 0.0;
            for i in 0..n {
                for j in 0..n {
                    let (p, nrm) =
                        e.sample((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    assert!((nrm.length() - 1.0).abs() < 1e-4);
                    mean += p / (n * n) as f32;
                    let q = p - Vec3::ONE;
                    from_axis += (q.x * q.x + q.z * q.z).sqrt() / (n * n) as f32;
                }
            }
            if let Emitter::Torus(_) = e {
                assert!((from_axis - 2.0625).abs() < 1e-3, "{from_axis}");
            }
            let want_mean = match e {
                Emitter::Quad { .. } => Vec3::new(1.0, 0.0, 1.5),
                Emitter::Disk { .. } | Emitter::Sphere { .. } => {
                    if matches!(e, Emitter::Disk { .. }) {
                        Vec3::ONE
                    } else {
                        Vec3::ZERO
                    }
                }
                // area-weighted centroids: (1/3, 1/3, 0) with weight 1/2 and (sq/3, 0, sq/3) with 1
                Emitter::Triangles(_) => {
                    (Vec3::new(1.0, 1.0, 0.0) / 3.0 * 0.5 + Vec3::new(sq, 0.0, sq) / 3.0) / 1.5
                }
                Emitter::Torus(t) => t.center,
                // the cylinder's middle, (0, 1, 0) in its own space
                Emitter::Lathe(l) => l.to_world.point(Vec3::Y),
            };
            assert!(
                (mean - want_mean).length() < 0.01,
                "{e:?}: {mean:?} vs {want_mean:?}"
            );
        }
    }

    #[test]
    fn the_alias_table_gives_each_entry_its_share() {
        // the chance of each outcome, summed over the slots that keep it and those that alias to
        // it, is its weight's share: for even, uneven, zero and one-dominant weights
        for w in [
            vec![1.0f32; 7],
            (1..=50).map(|k| k as f32).collect(),
            vec![0.0, 3.0, 0.0, 1.0, 0.5],
            (0..300).map(|k| if k == 17 { 1e5 } else { 0.01 }).collect(),
        ] {
            let table = alias_table(&w);
            let n = w.len() as f64;
            let mut p = vec![0.0f64; w.len()];
            for (i, &(keep, alias)) in table.iter().enumerate() {
                assert!((0.0..=1.0 + 1e-6).contains(&keep), "{keep}");
                p[i] += keep.min(1.0) as f64 / n;
                p[alias as usize] += (1.0 - keep.min(1.0) as f64) / n;
            }
            let total: f64 = w.iter().map(|&x| x as f64).sum();
            for (k, (pk, wk)) in p.iter().zip(&w).enumerate() {
                let want = *wk as f64 / total;
                assert!((pk - want).abs() < 1e-6, "{k}: {pk} vs {want} for {w:?}");
            }
        }
        // and the emitter's picks follow the areas: a triangle of area 3 beside one of area 1
        let e = Emitter::triangles(vec![
            [Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 3.0],
            [Vec3::ZERO, Vec3::X, Vec3::Z * 2.0],
        ]);
        let n = 10_000;
        let big = (0..n)
            .filter(|k| e.sample((*k as f32 + 0.5) / n as f32, 0.3).0.z == 0.0)
            .count();
        assert!((big as f32 / n as f32 - 0.75).abs() < 1e-3, "{big}");
    }

    #[test]
    fn spot_cone() {
        let l = Light::Spot {
            position: Vec3::new(0.0, 1.0, 0.0),
            axis: -Vec3::Y,
            intensity: Color::ONE,
            falloff: Falloff::None,
            cos_outer: 30f32.to_radians().cos(),
            cos_inner: 20f32.to_radians().cos(),
            edge: SpotEdge::Smooth,
            pattern: None,
        };
        let at = |p: Vec3| l.sample_li(p, (0.5, 0.5), 1.0);
        assert_eq!(at(Vec3::ZERO).unwrap().li, Color::ONE);
        let edge = at(Vec3::new(25f32.to_radians().tan(), 0.0, 0.0)).unwrap();
        assert!(edge.li.x > 0.0 && edge.li.x < 1.0);
        assert!(at(Vec3::new(1.0, 0.0, 0.0)).is_none());
    }
}
