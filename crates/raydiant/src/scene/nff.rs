//! Eric Haines' Neutral File Format (NFF, the Standard Procedural Databases' scenes since 1987),
//! as `NFF.TXT` defines it, read onto the scene builder: the view (`v` with `from`, `at`, `up`,
//! `angle`, `hither`, `resolution`), the background (`b`), point lights (`l`), fill colour and
//! Phong coefficients (`f`), spheres (`s`), cones and cylinders (`c`), polygons (`p`) and
//! polygonal patches with vertex normals (`pp`); `#` starts a comment.
//!
//! What NFF leaves to the renderer is chosen as Haines' own SPD renderer did: the lights share
//! a unit of intensity (each `1 / sqrt(lights)`) and do not dim with distance, `Ks` weighs both
//! the highlight and the mirror reflection, there is no ambient light, the Whitted integrator
//! traces 5 levels deep, and the image is written with no display curve (gamma 1, as the
//! renderers of 1987 wrote it, and POV-Ray 3.1's references beside the scenes). Cylinders (equal radii) are raydiant's open cylinders; cones
//! (different radii) are meshes of 64 facets a turn with the cone's own normals at the
//! vertices. Polygons and patches become triangles (ear clipping, so the gears' 144-gons too),
//! gathered into one mesh per material.

use super::builder::{
    Classic, Input, LightSpec, MaterialSpec, ModelSpec, ObjectSpec, SceneBuilder,
};
use super::{Background, Scene};
use crate::error::{Error, Location};
use crate::math::{Color, Vec3};
use crate::shape::{Cylinder, MeshData, Shape, Sphere};
use std::path::Path;
use std::sync::Arc;

/// Facets a turn of a tessellated cone.
const CONE_FACETS: usize = 64;

/// A token and its place.
struct Token<'a> {
    text: &'a str,
    line: u32,
    column: u32,
}

/// The tokens of a file, read one by one.
struct Reader<'a> {
    tokens: Vec<Token<'a>>,
    next: usize,
    file: Arc<Path>,
}

impl<'a> Reader<'a> {
    fn new(src: &'a str, file: Arc<Path>) -> Reader<'a> {
        let mut tokens = Vec::new();
        for (l, line) in src.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("");
            let mut col = 0usize;
            for word in line.split_whitespace() {
                let at = line[col..].find(word).map_or(col, |k| col + k);
                tokens.push(Token {
                    text: word,
                    line: l as u32 + 1,
                    column: at as u32 + 1,
                });
                col = at + word.len();
            }
        }
        Reader {
            tokens,
            next: 0,
            file,
        }
    }

    fn at(&self, k: usize) -> Location {
        match self.tokens.get(k).or(self.tokens.last()) {
            Some(t) => Location::new(&self.file, t.line, t.column),
            None => Location::new(&self.file, 1, 1),
        }
    }

    fn here(&self) -> Location {
        self.at(self.next)
    }

    fn peek(&self) -> Option<&'a str> {
        self.tokens.get(self.next).map(|t| t.text)
    }

    fn word(&mut self, what: &str) -> Result<&'a str, Error> {
        match self.tokens.get(self.next) {
            Some(t) => {
                self.next += 1;
                Ok(t.text)
            }
            None => Err(self
                .at(self.next)
                .error(format!("the file ends where {what} should be"))),
        }
    }

    /// A finite number.
    fn number(&mut self, what: &str) -> Result<f32, Error> {
        let k = self.next;
        let w = self.word(what)?;
        match w.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self
                .at(k)
                .error(format!("{what}: expected a finite number, found {w:?}"))),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<Vec3, Error> {
        Ok(Vec3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }

    /// A count of vertices, 3 to 1,000,000.
    fn count(&mut self, what: &str) -> Result<usize, Error> {
        let k = self.next;
        let w = self.word(what)?;
        match w.parse::<usize>() {
            Ok(n) if (3..=1_000_000).contains(&n) => Ok(n),
            _ => Err(self.at(k).error(format!(
                "{what}: expected a count of vertices from 3 to 1000000, found {w:?}"
            ))),
        }
    }

    fn starts_number(&self) -> bool {
        self.peek().is_some_and(|w| w.parse::<f32>().is_ok())
    }
}

/// Triangles gathered for one material: flat ones (polygons) and ones with vertex normals
/// (patches, cones).
#[derive(Default)]
struct Triangles {
    flat: MeshData,
    smooth: MeshData,
}

impl Triangles {
    fn add(
        &mut self,
        points: &[Vec3],
        normals: Option<&[Vec3]>,
        at: &Location,
    ) -> Result<(), Error> {
        let tris = triangulate(points).ok_or_else(|| {
            at.error(format!(
                "a polygon of {} vertices with no area (or crossing itself)",
                points.len()
            ))
        })?;
        let m = if normals.is_some() {
            &mut self.smooth
        } else {
            &mut self.flat
        };
        let base = m.positions.len() as u32;
        m.positions.extend(points.iter().map(|p| p.to_array()));
        if let Some(n) = normals {
            m.normals
                .extend(n.iter().map(|v| v.normalize_or(Vec3::Y).to_array()));
        }
        m.indices
            .extend(tris.iter().map(|t| t.map(|k| base + k as u32)));
        Ok(())
    }
}

/// A polygon's triangles by ear clipping in the plane it lies in (its Newell normal's), the
/// vertex order kept (counter-clockwise seen from the front): each step cuts off a convex corner
/// whose triangle holds no other vertex. `None` for a polygon with no area.
fn triangulate(p: &[Vec3]) -> Option<Vec<[usize; 3]>> {
    let n = p.len();
    let mut normal = Vec3::ZERO;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        normal += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    if !(normal.length_squared() > 0.0) {
        return None;
    }
    if n == 3 {
        return Some(vec![[0, 1, 2]]);
    }
    // the plane's coordinates, the axis of the normal's largest component dropped (mirrored where
    // that component is negative, so that counter-clockwise stays counter-clockwise)
    let a = normal.abs();
    let k = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let flip = normal[k] < 0.0;
    let q: Vec<[f64; 2]> = p
        .iter()
        .map(|v| {
            let (x, y) = (v[i] as f64, v[j] as f64);
            if flip {
                [y, x]
            } else {
                [x, y]
            }
        })
        .collect();
    let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let mut left: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    let mut guard = 0;
    while left.len() > 3 {
        let m = left.len();
        let mut cut = None;
        for e in 0..m {
            let (a, b, c) = (left[(e + m - 1) % m], left[e], left[(e + 1) % m]);
            if cross(q[a], q[b], q[c]) <= 0.0 {
                continue;
            }
            let inside = left.iter().any(|&v| {
                v != a
                    && v != b
                    && v != c
                    && cross(q[a], q[b], q[v]) >= 0.0
                    && cross(q[b], q[c], q[v]) >= 0.0
                    && cross(q[c], q[a], q[v]) >= 0.0
            });
            if !inside {
                cut = Some(e);
                break;
            }
        }
        // (no ear: collinear runs or a polygon that crosses itself; cut the flattest corner)
        let e = cut.unwrap_or(0);
        let (a, b, c) = (left[(e + m - 1) % m], left[e], left[(e + 1) % m]);
        if cross(q[a], q[b], q[c]) != 0.0 || cut.is_some() {
            out.push([a, b, c]);
        }
        left.remove(e);
        guard += 1;
        if guard > n {
            return None;
        }
    }
    out.push([left[0], left[1], left[2]]);
    Some(out)
}

/// A cone's side from `base` (radius `rb`) to `apex` (radius `ra`): the grid of pbrt's partial
/// quadrics, `CONE_FACETS` around and one along, with the cone's normals at the vertices.
fn cone(base: Vec3, rb: f32, apex: Vec3, ra: f32, tris: &mut Triangles) {
    let axis = apex - base;
    let h = axis.length();
    let w = axis / h;
    let (u, v) = crate::math::orthonormal_basis(w);
    // the side's normal leans toward the narrow end by the slope (rb - ra) / h
    let slope = (rb - ra) / h;
    let d = super::pbrt::partial::grid(CONE_FACETS, 1, |s, t| {
        let phi = 2.0 * std::f32::consts::PI * s as f32;
        let radial = u * phi.cos() + v * phi.sin();
        let p = base + axis * t as f32 + radial * (rb + (ra - rb) * t as f32);
        let n = (radial + w * slope).normalize();
        (p.to_array().map(f64::from), n.to_array().map(f64::from))
    });
    let m = &mut tris.smooth;
    let start = m.positions.len() as u32;
    m.positions.extend(d.positions);
    m.normals.extend(d.normals);
    m.indices
        .extend(d.indices.iter().map(|t| t.map(|k| start + k)));
}

/// Reads an NFF file into a scene.
pub fn load_nff(path: &Path) -> Result<Scene, Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_SCENE_BYTES, "scene file")?;
    let file: Arc<Path> = Arc::from(path);
    let src = String::from_utf8(bytes).map_err(|e| {
        Location::new(&file, 1, 1).error(format!(
            "the file is not UTF-8 text: a bad byte at offset {}",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse_nff(&src, path)
}

/// Builds a scene from the text of an NFF file (`path` for messages).
pub fn parse_nff(src: &str, path: &Path) -> Result<Scene, Error> {
    let file: Arc<Path> = Arc::from(path);
    let mut r = Reader::new(src, file.clone());
    let mut b = SceneBuilder::new(Location::new(&file, 1, 1));
    b.settings.max_depth = 5;
    // the SPD's colours are written as they are, with no display curve, as its renderers did
    b.output.encoding = crate::image_io::Encoding::Gamma(1.0);
    let mut lights: Vec<(Vec3, Color, Location)> = Vec::new();
    let mut material = None;
    let mut by_material: Vec<(super::builder::MaterialId, Triangles)> = Vec::new();
    let mut view = None;
    while let Some(w) = r.peek() {
        let at = r.here();
        r.next += 1;
        match w {
            "v" => {
                let (mut from, mut to, mut up, mut angle) = (None, None, None, None);
                while let Some(k) = r.peek() {
                    let key_at = r.here();
                    match k {
                        "from" => {
                            r.next += 1;
                            from = Some(r.vec3("from")?)
                        }
                        "at" => {
                            r.next += 1;
                            to = Some(r.vec3("at")?)
                        }
                        "up" => {
                            r.next += 1;
                            up = Some(r.vec3("up")?)
                        }
                        "angle" => {
                            r.next += 1;
                            let a = r.number("angle")?;
                            if !(a > 0.0 && a < 180.0) {
                                return Err(key_at
                                    .error(format!("angle {a}: degrees, above 0 and below 180")));
                            }
                            angle = Some(a);
                        }
                        "hither" => {
                            r.next += 1;
                            r.number("hither")?;
                        }
                        "resolution" => {
                            r.next += 1;
                            let (w, h) = (r.number("resolution")?, r.number("resolution")?);
                            if !(w >= 1.0 && h >= 1.0 && w * h <= crate::render::MAX_PIXELS as f32)
                                || w.fract() != 0.0
                                || h.fract() != 0.0
                            {
                                return Err(key_at.error(format!(
                                    "resolution {w} {h}: whole numbers of pixels, at least 1, at most {} in all",
                                    crate::render::MAX_PIXELS
                                )));
                            }
                            (b.settings.width, b.settings.height) = (w as u32, h as u32);
                        }
                        _ => break,
                    }
                }
                let missing = |k: &str| at.error(format!("v: the view has no {k}"));
                view = Some((
                    from.ok_or_else(|| missing("from"))?,
                    to.ok_or_else(|| missing("at"))?,
                    up.ok_or_else(|| missing("up"))?,
                    angle.ok_or_else(|| missing("angle"))?,
                    at,
                ));
            }
            "b" => {
                b.background =
                    Background::Color(r.vec3("b: the background colour")?.max(Vec3::ZERO))
            }
            "l" => {
                let p = r.vec3("l: the light's position")?;
                let c = if r.starts_number() {
                    r.vec3("l: the light's colour")?
                } else {
                    Vec3::ONE
                };
                lights.push((p, c.max(Vec3::ZERO), at));
            }
            "f" => {
                let what = "f: colour, Kd, Ks, shine, T, index of refraction";
                let c = r.vec3(what)?;
                let (kd, ks, shine, t, ior) = (
                    r.number(what)?,
                    r.number(what)?,
                    r.number(what)?,
                    r.number(what)?,
                    r.number(what)?,
                );
                // (the SPD writes index 0 where nothing transmits: it is not read)
                if (t > 0.0 && !(ior > 0.0)) || shine < 0.0 {
                    return Err(at.error(format!(
                        "f: index of refraction {ior} must be above 0 where T {t} transmits, and shine {shine} not below 0"
                    )));
                }
                let ior = if ior > 0.0 { ior } else { 1.0 };
                let spec = MaterialSpec {
                    color: Some(Input::Value(c.max(Vec3::ZERO))),
                    ambient: 0.0,
                    transmit_shadows: t > 0.0,
                    classic: Classic {
                        diffuse: kd.max(0.0),
                        specular: Color::splat(ks.max(0.0)),
                        shininess: shine,
                        reflect: Color::splat(ks.max(0.0)),
                        transmit: Color::splat(t.max(0.0)),
                        ior,
                        ..Classic::default()
                    },
                    ..MaterialSpec::new(ModelSpec::Classic)
                };
                let id = b.material(None, spec, &at)?;
                material = Some(id);
            }
            "s" => {
                let c = r.vec3("s: the sphere's centre")?;
                let rad = r.number("s: the sphere's radius")?;
                if rad == 0.0 {
                    return Err(at.error("s: a sphere of radius 0"));
                }
                // (a negative radius: the inside is what is seen; the same sphere)
                let mut o = ObjectSpec::new(Shape::Sphere(Sphere::new(c, rad.abs())));
                o.material = material.map(Into::into);
                b.object(o, &at)?;
            }
            "c" => {
                let what = "c: base, base radius, apex, apex radius";
                let (base, rb) = (r.vec3(what)?, r.number(what)?);
                let (apex, ra) = (r.vec3(what)?, r.number(what)?);
                let (rb, ra) = (rb.abs(), ra.abs());
                if base == apex || (rb == 0.0 && ra == 0.0) {
                    return Err(at.error(format!(
                        "c: base {:?} and apex {:?} the same point, or both radii 0",
                        base.to_array(),
                        apex.to_array()
                    )));
                }
                if (rb - ra).abs() <= 1e-6 * rb.max(ra) {
                    let mut o =
                        ObjectSpec::new(Shape::Cylinder(Cylinder::new(base, apex, rb, false)));
                    o.material = material.map(Into::into);
                    b.object(o, &at)?;
                } else {
                    let m = material.unwrap_or(super::builder::MaterialId::DEFAULT);
                    cone(base, rb, apex, ra, triangles_of(&mut by_material, m));
                }
            }
            "p" | "pp" => {
                let n = r.count(w)?;
                let mut points = Vec::with_capacity(n);
                let mut normals = Vec::new();
                for _ in 0..n {
                    points.push(r.vec3(&format!("{w}: a vertex"))?);
                    if w == "pp" {
                        normals.push(r.vec3("pp: a vertex's normal")?);
                    }
                }
                let m = material.unwrap_or(super::builder::MaterialId::DEFAULT);
                let normals = (w == "pp").then_some(&normals[..]);
                triangles_of(&mut by_material, m).add(&points, normals, &at)?;
            }
            other => {
                return Err(at.error(format!(
                    "unknown entity {other:?}: NFF has v, b, l, f, c, s, p, pp (and # comments)"
                )))
            }
        }
    }
    let Some((from, to, up, angle, at)) = view else {
        return Err(Location::new(&file, 1, 1).error("the file has no view (`v`)"));
    };
    b.camera = Some(
        crate::camera::Camera::look_at(from, to, up, angle)
            .map_err(|e| at.error(format!("v: {e}")))?,
    );
    let share = 1.0 / (lights.len().max(1) as f32).sqrt();
    for (p, c, at) in lights {
        b.light(
            LightSpec::Point {
                position: p,
                intensity: c * share,
                falloff: crate::light::Falloff::None,
                body: None,
            },
            &at,
        )?;
    }
    let here = Location::new(&file, 1, 1);
    for (m, t) in by_material {
        for data in [t.flat, t.smooth] {
            if data.indices.is_empty() {
                continue;
            }
            let mesh = b.mesh(data, Vec::new(), &here)?;
            b.object(ObjectSpec::mesh(mesh).with_material(m), &here)?;
        }
    }
    b.build()
}

fn triangles_of(
    list: &mut Vec<(super::builder::MaterialId, Triangles)>,
    m: super::builder::MaterialId,
) -> &mut Triangles {
    let k = match list.iter().position(|(id, _)| *id == m) {
        Some(k) => k,
        None => {
            list.push((m, Triangles::default()));
            list.len() - 1
        }
    };
    &mut list[k].1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ear_clipping_keeps_the_area_and_the_winding_of_a_concave_polygon() {
        // an L of area 3, counter-clockwise about +z
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]
        .map(|[x, y]| Vec3::new(x, y, 0.5));
        let t = triangulate(&l).unwrap();
        assert_eq!(t.len(), 4);
        let mut area = 0.0;
        for [a, b, c] in &t {
            let n = (l[*b] - l[*a]).cross(l[*c] - l[*a]);
            assert!(n.z > 0.0, "{t:?}");
            area += n.length() / 2.0;
        }
        assert!((area - 3.0).abs() < 1e-6, "{area}");
        // the same L turned to face -x and wound the other way: every triangle wound as the
        // polygon is (its normal -x), the area kept
        let m: Vec<Vec3> = l.iter().rev().map(|p| Vec3::new(0.0, p.y, p.x)).collect();
        let mut area = 0.0;
        for [a, b, c] in triangulate(&m).unwrap() {
            let n = (m[b] - m[a]).cross(m[c] - m[a]);
            assert!(n.x > 0.0, "{n:?}");
            area += n.length() / 2.0;
        }
        assert!((area - 3.0).abs() < 1e-6, "{area}");
        assert!(triangulate(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0]).is_none());
    }
}
