//! The pbrt-v4 front end: a `.pbrt` (or `.pbrt.gz`) file, with the files it includes, read
//! directive by directive into a [`SceneBuilder`]. pbrt-v4's graphics state (the current
//! transform and its motion, the material, the area light, attributes, named coordinate
//! systems, object instances) lives here; what the scene is made of goes to the builder, each
//! thing with the file, line and column it was written at. `docs/pbrt.md` says what is read, how
//! pbrt-v4's models map onto raydiant's, and what is not read yet (a warning where ignoring it
//! changes the picture little, an error otherwise; `strict` makes every warning an error).

mod curves;
mod lexer;
mod named_spectra;
mod params;
pub(crate) mod partial;
pub(crate) mod spectrum;
mod subdiv;

use crate::camera::Camera;
use crate::error::{Error, Location};
use crate::film::Filter;
use crate::material::{Metal, TotalInternalReflection};
use crate::math::{Color, Transform, Vec2, Vec3};
use crate::sampler::SamplerKind;
use crate::scene::{
    Background, Input, IntegratorKind, LightSpec, MaterialId, MaterialRef, MaterialSpec, MeshId,
    ModelSpec, ObjectRef, ObjectSpec, Scene, SceneBuilder, TextureRef, TextureSpec,
};
use crate::shape::{Cylinder, Disk, MeshData, Shape, Sphere};
use glam::{DMat4, DVec3, DVec4};
use lexer::{Kind, Lexer, Token};
use params::{Param, Params, Spectral, Values};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest pbrt file read (after decompression): pbrt scenes hold their meshes inline, so they
/// run larger than raydiant's own.
const MAX_PBRT_BYTES: u64 = 1 << 30;

/// Most triangles a `loopsubdiv` shape may become (2^25: about 2 GiB of mesh).
const MAX_SUBDIVIDED: u64 = 1 << 25;

/// Deepest chain of `Include`s (a file that includes itself is found before this).
const MAX_INCLUDE_DEPTH: usize = 64;

/// How a pbrt file is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PbrtOptions {
    /// Every warning (something read approximately, or ignored) is an error.
    pub strict: bool,
    /// Keep each mesh's data in the builder, for [`SceneBuilder::write_toml`] (`convert`).
    pub keep_mesh_data: bool,
}

/// Reads the pbrt-v4 scene at `path` (`.pbrt`, or gzip-compressed `.pbrt.gz`).
pub fn load_pbrt(path: &Path, options: PbrtOptions) -> Result<Scene, Error> {
    import_pbrt(path, options)?.build()
}

/// Reads the pbrt-v4 scene at `path` into a builder, not yet built (to write it out, or to add
/// to it).
pub fn import_pbrt(path: &Path, options: PbrtOptions) -> Result<SceneBuilder, Error> {
    let mut im = Importer::new(path, options);
    im.file(path, None)?;
    im.finish()
}

/// Reads a pbrt-v4 scene from its text; `path` names it in messages, and relative paths in it
/// are taken from its folder.
pub fn parse_pbrt(src: &str, path: &Path, options: PbrtOptions) -> Result<Scene, Error> {
    let mut im = Importer::new(path, options);
    im.text(src, path)?;
    im.finish()?.build()
}

/// The text of a pbrt file: read up to the size limit, gunzipped when it ends in `.gz`, UTF-8.
fn read_text(path: &Path, at: Option<&Location>) -> Result<String, Error> {
    let place = |e: Error| match at {
        Some(a) => a.error(format!("Include: {e}")),
        None => e,
    };
    let bytes = crate::files::read_limited(path, MAX_PBRT_BYTES, "pbrt file").map_err(place)?;
    let bytes = if path.extension().is_some_and(|e| e == "gz") {
        use std::io::Read;
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .take(MAX_PBRT_BYTES + 1)
            .read_to_end(&mut out)
            .map_err(|e| {
                place(Error::Scene {
                    at: Location::file(path),
                    message: format!("not a valid gzip file: {e}"),
                })
            })?;
        if out.len() as u64 > MAX_PBRT_BYTES {
            return Err(place(Location::file(path).error(format!(
                "decompresses to more than {MAX_PBRT_BYTES} bytes"
            ))));
        }
        out
    } else {
        bytes
    };
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(&e.as_bytes()[..good]).unwrap_or_default();
        let l = Lexer::new(Arc::from(path), before);
        l.error(
            good,
            format!(
                "the file is not UTF-8 text: byte 0x{:02x} at offset {good}",
                e.as_bytes()[good]
            ),
        )
    })
}

/// Where an object's area light was said, and whether it is two-sided.
type Glow = (Location, bool);

/// A transform and, for motion blur, the one at the shutter's close.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ctm([DMat4; 2]);

impl Ctm {
    const IDENTITY: Ctm = Ctm([DMat4::IDENTITY; 2]);

    fn moves(&self) -> bool {
        self.0[0] != self.0[1]
    }
}

/// The material of the shapes that follow.
#[derive(Clone, Debug)]
enum Mat {
    /// `NamedMaterial`.
    Named(String, Location),
    /// `Material`: added to the builder when it was given.
    Anonymous(MaterialId, Box<MaterialSpec>),
    /// `interface` (or `""`): the shape only bounds a medium, it is not a surface.
    Interface,
}

/// What `AttributeBegin` saves and `AttributeEnd` restores.
#[derive(Clone, Debug)]
struct State {
    ctm: Ctm,
    /// The colour space `rgb` values are in (`ColorSpace`, an attribute).
    color_space: spectrum::ColorSpace,
    /// Which of the two transforms the transform directives change (`ActiveTransform`).
    active: [bool; 2],
    reverse_orientation: bool,
    material: Mat,
    /// `AreaLightSource "diffuse"`, for the shapes that follow.
    area_light: Option<AreaLight>,
    /// `Attribute` defaults, by target.
    attributes: HashMap<String, std::rc::Rc<Vec<Param>>>,
}

/// An `AreaLightSource "diffuse"`.
#[derive(Clone, Debug)]
struct AreaLight {
    /// `L` times `scale`.
    radiance: Color,
    two_sided: bool,
    /// `power`, lm: the radiance is scaled so that each shape emits it.
    power: Option<f32>,
    at: Location,
}

/// What `TransformBegin` saves.
struct Saved {
    state: State,
    /// True for `AttributeBegin` (restores everything), false for `TransformBegin`.
    all: bool,
    at: Location,
}

/// A shape inside `ObjectBegin`: placed when the instance is.
#[derive(Clone, Debug)]
struct Placed {
    geometry: Geometry,
    material: Option<MaterialRef>,
    ctm: Ctm,
    alpha: Option<Input>,
}

#[derive(Clone, Debug)]
enum Geometry {
    Shape(Shape),
    Mesh(MeshId),
}

/// A pbrt texture, as far as it has been made.
#[derive(Clone, Debug)]
enum Tex {
    /// The same value everywhere.
    Value(Color),
    /// A builder texture.
    Made(crate::scene::TextureId),
}

struct Importer {
    b: SceneBuilder,
    options: PbrtOptions,
    /// The folder relative paths are taken from: the main file's (pbrt-v4's search directory).
    base: PathBuf,
    /// The files being read, innermost last (an include of one of them is a cycle).
    open: Vec<PathBuf>,
    state: State,
    saved: Vec<Saved>,
    named_coords: HashMap<String, Ctm>,
    named_materials: HashMap<String, (MaterialSpec, Location)>,
    /// Named materials that are `interface`s (no surface).
    interfaces: std::collections::HashSet<String>,
    textures: HashMap<(String, bool), Tex>,
    /// `ObjectBegin` ... `ObjectEnd` being read.
    instance: Option<(String, Vec<Placed>, Location)>,
    instances: HashMap<String, Vec<Placed>>,
    in_world: bool,
    /// PLY files read, by path: placed again, the same mesh.
    plys: HashMap<PathBuf, MeshId>,
    /// The camera's parameters and the camera-from-world transform, until `WorldBegin`.
    /// The camera's parameters, transform, place, and whether it is orthographic.
    camera: Option<(Params, Ctm, Location, bool)>,
    film: Option<(Params, Location)>,
    /// `TransformTimes`.
    times: [f32; 2],
    /// `Integrator "sppm"`'s `iterations`: the passes, raydiant's `spp` for photon mapping
    /// (applied at the end, over the `Sampler`'s).
    passes: Option<u32>,
    saw_world: bool,
    /// The world-space area of the shape being read, where known (for an area light's power).
    area: Option<f32>,
    /// The objects, in the file's order, with the place of their area light if they are one;
    /// given to the builder at the end, in the order raydiant's own format lists them (by kind:
    /// spheres, planes, disks, cylinders, ..., meshes), so that the scene `convert` writes
    /// builds the same BVH and renders the same bytes.
    /// Objects, with the place and two-sidedness of the area light each is.
    objects: Vec<(ObjectSpec, Location, Option<Glow>)>,
    /// The lights that are not area lights, likewise.
    lights: Vec<(LightSpec, Location)>,
}

/// A number token.
fn number(l: &Lexer, t: Token) -> Result<f64, Error> {
    match t.kind {
        Kind::Word(w) => w
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| l.error(t.at, format!("expected a finite number, found {w:?}"))),
        _ => Err(l.error(t.at, "expected a number")),
    }
}

impl Importer {
    fn new(path: &Path, options: PbrtOptions) -> Importer {
        let mut b = SceneBuilder::new(Location::file(path));
        if options.keep_mesh_data {
            b.keep_mesh_data();
        }
        // pbrt-v4's defaults where the file is silent: Film "rgb" 1280x720, the zsobol sampler
        // with 16 samples, a Gaussian filter of radius 1.5, volpath with maxdepth 5
        b.settings.width = 1280;
        b.settings.height = 720;
        b.settings.spp = 16;
        b.settings.sampler = SamplerKind::Sobol;
        b.settings.filter = Filter::Gaussian {
            radius: 1.5,
            sigma: 0.5,
        };
        b.settings.integrator = IntegratorKind::Path;
        b.settings.max_depth = 5;
        b.output.file = Some(PathBuf::from("pbrt.exr"));
        let default_material = MaterialSpec {
            color: Some(Input::scalar(0.5)),
            ..MaterialSpec::new(ModelSpec::Diffuse)
        };
        let here = Location::file(path);
        let id = b
            .material(None, default_material.clone(), &here)
            .expect("the default material");
        Importer {
            b,
            options,
            base: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            open: Vec::new(),
            state: State {
                ctm: Ctm::IDENTITY,
                color_space: spectrum::SRGB,
                active: [true, true],
                reverse_orientation: false,
                material: Mat::Anonymous(id, Box::new(default_material)),
                area_light: None,
                attributes: HashMap::new(),
            },
            saved: Vec::new(),
            named_coords: HashMap::new(),
            named_materials: HashMap::new(),
            interfaces: Default::default(),
            textures: HashMap::new(),
            instance: None,
            instances: HashMap::new(),
            in_world: false,
            plys: HashMap::new(),
            camera: None,
            film: None,
            times: [0.0, 1.0],
            saw_world: false,
            passes: None,
            area: None,
            objects: Vec::new(),
            lights: Vec::new(),
        }
    }

    /// Something read approximately or ignored: a warning naming the place, or (strict) an error.
    fn warn(&mut self, at: &Location, message: impl std::fmt::Display) -> Result<(), Error> {
        if self.options.strict {
            return Err(at.error(format!("{message} (an error under --strict)")));
        }
        self.b.warn(format!("{at}: {message}"));
        Ok(())
    }

    /// A path in the file, relative to the main file's folder.
    fn path(&self, p: &str) -> PathBuf {
        self.base.join(p)
    }

    fn file(&mut self, path: &Path, at: Option<&Location>) -> Result<(), Error> {
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(at) = at {
            if self.open.contains(&canonical) {
                return Err(at.error(format!(
                    "Include: {} includes itself (through {})",
                    path.display(),
                    self.open
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(" -> ")
                )));
            }
            if self.open.len() >= MAX_INCLUDE_DEPTH {
                return Err(at.error(format!("Include: more than {MAX_INCLUDE_DEPTH} files deep")));
            }
        }
        let text = read_text(path, at)?;
        self.b.input(path);
        self.open.push(canonical);
        let r = self.text(&text, path);
        self.open.pop();
        r
    }

    fn text(&mut self, src: &str, path: &Path) -> Result<(), Error> {
        let mut l = Lexer::new(Arc::from(path), src);
        while let Some(t) = l.next()? {
            let Kind::Word(word) = t.kind else {
                return Err(l.error(
                    t.at,
                    "expected a directive (a word such as Shape or Camera)",
                ));
            };
            let at = l.location(t.at);
            self.directive(&mut l, word, t, &at)?;
        }
        Ok(())
    }

    /// A quoted string argument.
    fn string(l: &mut Lexer, what: &str) -> Result<(String, Location), Error> {
        match l.next()? {
            Some(Token {
                kind: Kind::Str(s),
                at,
            }) => Ok((lexer::unescape(s), l.location(at))),
            Some(t) => Err(l.error(t.at, format!("{what}: expected a quoted string"))),
            None => Err(l.error(
                l.end(),
                format!("{what}: the file ends before its argument"),
            )),
        }
    }

    /// `n` numbers, bracketed or not.
    fn numbers(l: &mut Lexer, n: usize, what: &str) -> Result<Vec<f64>, Error> {
        let bracket = matches!(
            l.peek()?,
            Some(Token {
                kind: Kind::Open,
                ..
            })
        );
        if bracket {
            l.next()?;
        }
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            match l.next()? {
                Some(t) => v.push(number(l, t).map_err(|e| match e {
                    Error::Scene { at, message } => {
                        at.error(format!("{what}: {message} (it takes {n} numbers)"))
                    }
                    e => e,
                })?),
                None => {
                    return Err(l.error(
                        l.end(),
                        format!("{what}: the file ends after {} of its {n} numbers", v.len()),
                    ))
                }
            }
        }
        if bracket {
            match l.next()? {
                Some(Token {
                    kind: Kind::Close, ..
                }) => {}
                Some(t) => {
                    return Err(l.error(t.at, format!("{what}: expected ] after {n} numbers")))
                }
                None => return Err(l.error(l.end(), format!("{what}: missing ]"))),
            }
        }
        Ok(v)
    }

    /// A parameter list: `"type name" value` pairs up to the next directive.
    fn params(l: &mut Lexer) -> Result<Params, Error> {
        let mut list = Vec::new();
        while let Some(Token {
            kind: Kind::Str(decl),
            at,
        }) = l.peek()?
        {
            l.next()?;
            let here = l.location(at);
            let mut words = decl.split_whitespace();
            let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
                return Err(here.error(format!(
                    "expected a parameter \"type name\", found {decl:?}"
                )));
            };
            const TYPES: &[&str] = &[
                "integer",
                "float",
                "point2",
                "vector2",
                "point3",
                "vector3",
                "normal",
                "normal3",
                "point",
                "vector",
                "rgb",
                "color",
                "spectrum",
                "blackbody",
                "bool",
                "string",
                "texture",
            ];
            if !TYPES.contains(&ty) {
                return Err(here.error(format!(
                    "parameter {name:?}: unknown type {ty:?} (known: {})",
                    TYPES.join(", ")
                )));
            }
            let mut items: Vec<Token> = Vec::new();
            match l.next()? {
                Some(Token {
                    kind: Kind::Open, ..
                }) => loop {
                    match l.next()? {
                        Some(Token {
                            kind: Kind::Close, ..
                        }) => break,
                        Some(Token {
                            kind: Kind::Open,
                            at,
                        }) => return Err(l.error(at, "a [ inside a parameter's values")),
                        Some(t) => items.push(t),
                        None => {
                            return Err(here
                                .error(format!("parameter {name:?}: the file ends before its ]")))
                        }
                    }
                },
                Some(
                    t @ Token {
                        kind: Kind::Word(_) | Kind::Str(_),
                        ..
                    },
                ) => items.push(t),
                Some(t) => {
                    return Err(l.error(t.at, format!("parameter {name:?}: expected a value")))
                }
                None => {
                    return Err(here.error(format!(
                        "parameter {name:?}: the file ends before its value"
                    )))
                }
            }
            let values = match ty {
                "string" | "texture" => Values::Strs(
                    items
                        .iter()
                        .map(|t| match t.kind {
                            Kind::Str(s) => Ok(lexer::unescape(s)),
                            _ => Err(l.error(t.at, format!("parameter {name:?}: expected a quoted string"))),
                        })
                        .collect::<Result<_, _>>()?,
                ),
                "bool" => Values::Bools(
                    items
                        .iter()
                        .map(|t| match t.kind {
                            Kind::Str("true") | Kind::Word("true") => Ok(true),
                            Kind::Str("false") | Kind::Word("false") => Ok(false),
                            _ => Err(l.error(t.at, format!("parameter {name:?}: expected true or false"))),
                        })
                        .collect::<Result<_, _>>()?,
                ),
                "spectrum" if matches!(items.first().map(|t| t.kind), Some(Kind::Str(_))) => {
                    Values::Strs(
                        items
                            .iter()
                            .map(|t| match t.kind {
                                Kind::Str(s) => Ok(lexer::unescape(s)),
                                _ => Err(l.error(t.at, format!("parameter {name:?}: a spectrum's name, or numbers, not both"))),
                            })
                            .collect::<Result<_, _>>()?,
                    )
                }
                _ => Values::Nums(
                    items
                        .iter()
                        .map(|t| {
                            number(l, *t).map_err(|e| match e {
                                Error::Scene { at, message } => {
                                    at.error(format!("parameter \"{ty} {name}\": {message}"))
                                }
                                e => e,
                            })
                        })
                        .collect::<Result<_, _>>()?,
                ),
            };
            list.push(Param::new(ty.to_string(), name.to_string(), values, here));
        }
        Ok(Params::new(list))
    }

    /// Applies `m` after the current transform (`CTM = CTM m`) for the active ones.
    fn concat(&mut self, m: DMat4) {
        for k in 0..2 {
            if self.state.active[k] {
                self.state.ctm.0[k] *= m;
            }
        }
    }

    fn set(&mut self, m: DMat4) {
        for k in 0..2 {
            if self.state.active[k] {
                self.state.ctm.0[k] = m;
            }
        }
    }

    /// A pbrt-v3 file is told so: its names differ from pbrt-v4's in too many places to read.
    fn v3(at: &Location, what: &str) -> Error {
        at.error(format!(
            "{what}: this is pbrt-v3's syntax; raydiant reads pbrt-v4 files (pbrt-v4's `pbrt --upgrade` converts a v3 scene)"
        ))
    }

    fn directive(
        &mut self,
        l: &mut Lexer,
        word: &str,
        t: Token,
        at: &Location,
    ) -> Result<(), Error> {
        let world_only = |s: &Self, name: &str| -> Result<(), Error> {
            if s.in_world {
                Ok(())
            } else {
                Err(at.error(format!("{name} is only allowed after WorldBegin")))
            }
        };
        let options_only = |s: &Self, name: &str| -> Result<(), Error> {
            if s.in_world {
                Err(at.error(format!("{name} is only allowed before WorldBegin")))
            } else {
                Ok(())
            }
        };
        match word {
            "Identity" => self.set(DMat4::IDENTITY),
            "Translate" => {
                let v = Self::numbers(l, 3, word)?;
                self.concat(DMat4::from_translation(DVec3::new(v[0], v[1], v[2])));
            }
            "Scale" => {
                let v = Self::numbers(l, 3, word)?;
                self.concat(DMat4::from_scale(DVec3::new(v[0], v[1], v[2])));
            }
            "Rotate" => {
                let v = Self::numbers(l, 4, word)?;
                let axis = DVec3::new(v[1], v[2], v[3]);
                if axis.length_squared() == 0.0 {
                    return Err(at.error("Rotate: the axis is zero"));
                }
                self.concat(DMat4::from_axis_angle(axis.normalize(), v[0].to_radians()));
            }
            "LookAt" => {
                let v = Self::numbers(l, 9, word)?;
                let pos = DVec3::new(v[0], v[1], v[2]);
                let look = DVec3::new(v[3], v[4], v[5]);
                let up = DVec3::new(v[6], v[7], v[8]);
                let dir = (look - pos).normalize_or_zero();
                // pbrt's left-handed camera frame: right = up x dir
                let right = up.normalize_or_zero().cross(dir).normalize_or_zero();
                if dir == DVec3::ZERO || right == DVec3::ZERO {
                    return Err(at.error(
                        "LookAt: the eye is the look-at point, or up is parallel to the view",
                    ));
                }
                let new_up = dir.cross(right);
                let world_from_camera = DMat4::from_cols(
                    right.extend(0.0),
                    new_up.extend(0.0),
                    dir.extend(0.0),
                    pos.extend(1.0),
                );
                self.concat(world_from_camera.inverse());
            }
            "Transform" | "ConcatTransform" => {
                let v = Self::numbers(l, 16, word)?;
                // the sixteen numbers are the matrix column by column
                let m = DMat4::from_cols_array(&v.try_into().expect("16 numbers"));
                if word == "Transform" {
                    self.set(m);
                } else {
                    self.concat(m);
                }
            }
            "CoordinateSystem" => {
                let (name, _) = Self::string(l, word)?;
                self.named_coords.insert(name, self.state.ctm);
            }
            "CoordSysTransform" => {
                let (name, nat) = Self::string(l, word)?;
                let Some(c) = self.named_coords.get(&name).copied() else {
                    return Err(nat.error(format!(
                        "CoordSysTransform: no coordinate system named {name:?}"
                    )));
                };
                self.state.ctm = c;
            }
            "ActiveTransform" => {
                let Some(t) = l.next()? else {
                    return Err(l.error(l.end(), "ActiveTransform: the file ends"));
                };
                self.state.active = match t.kind {
                    Kind::Word("StartTime") => [true, false],
                    Kind::Word("EndTime") => [false, true],
                    Kind::Word("All") => [true, true],
                    _ => {
                        return Err(
                            l.error(t.at, "ActiveTransform: expected StartTime, EndTime or All")
                        )
                    }
                };
            }
            "TransformTimes" => {
                options_only(self, word)?;
                let v = Self::numbers(l, 2, word)?;
                if !(v[0] <= v[1]) {
                    return Err(at.error("TransformTimes: the end is before the start"));
                }
                self.times = [v[0] as f32, v[1] as f32];
            }
            "ReverseOrientation" => {
                self.state.reverse_orientation = !self.state.reverse_orientation
            }
            "AttributeBegin" | "TransformBegin" => {
                if word == "TransformBegin" {
                    self.warn(at, "TransformBegin is deprecated: AttributeBegin")?;
                }
                self.saved.push(Saved {
                    state: self.state.clone(),
                    all: word == "AttributeBegin",
                    at: at.clone(),
                });
            }
            "AttributeEnd" | "TransformEnd" => {
                let Some(s) = self.saved.pop() else {
                    return Err(at.error(format!("{word} without a matching begin")));
                };
                if s.all != (word == "AttributeEnd") {
                    return Err(at.error(format!(
                        "{word} closes the {} at {}",
                        if s.all {
                            "AttributeBegin"
                        } else {
                            "TransformBegin"
                        },
                        s.at
                    )));
                }
                if s.all {
                    self.state = s.state;
                } else {
                    self.state.ctm = s.state.ctm;
                    self.state.active = s.state.active;
                }
            }
            "Attribute" => {
                let (target, tat) = Self::string(l, word)?;
                let p = Self::params(l)?;
                if !["shape", "light", "material", "medium", "texture"].contains(&target.as_str()) {
                    return Err(tat.error(format!(
                        "Attribute: unknown target {target:?} (shape, light, material, medium, texture)"
                    )));
                }
                let mut list: Vec<Param> = self
                    .state
                    .attributes
                    .get(&target)
                    .map(|a| {
                        a.iter()
                            .map(|q| {
                                Param::new(
                                    q.ty.clone(),
                                    q.name.clone(),
                                    q.values.clone(),
                                    q.at.clone(),
                                )
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                for q in p.into_list() {
                    list.retain(|o| o.name != q.name);
                    list.push(q);
                }
                self.state.attributes.insert(target, std::rc::Rc::new(list));
            }
            "Include" | "Import" => {
                let (name, nat) = Self::string(l, word)?;
                let path = self.path(&name);
                self.file(&path, Some(&nat))?;
            }
            "Option" => {
                let p = Self::params(l)?;
                for q in p.into_list() {
                    self.warn(&q.at, format!("Option \"{} {}\" is ignored", q.ty, q.name))?;
                }
            }
            "ColorSpace" => {
                let (name, nat) = Self::string(l, word)?;
                self.state.color_space = spectrum::ColorSpace::named(&name).ok_or_else(|| {
                    nat.error(format!(
                        "unknown ColorSpace {name:?} (srgb, rec2020, dci-p3 or aces2065-1)"
                    ))
                })?;
            }
            "Camera" => {
                options_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?;
                if kind != "perspective" && kind != "orthographic" {
                    return Err(kat.error(format!(
                        "Camera {kind:?}: raydiant has the perspective and orthographic cameras only"
                    )));
                }
                // the current transform is camera-from-world; "camera" names its inverse
                let c = self.state.ctm;
                let inv = Ctm([c.0[0].inverse(), c.0[1].inverse()]);
                self.named_coords.insert("camera".into(), inv);
                self.camera = Some((p, c, at.clone(), kind == "orthographic"));
            }
            "Film" => {
                options_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?;
                match kind.as_str() {
                    "rgb" => {}
                    "image" => return Err(Self::v3(&kat, "Film \"image\"")),
                    "gbuffer" | "spectral" => {
                        self.warn(&kat, format!("Film {kind:?} is read as \"rgb\""))?
                    }
                    _ => return Err(kat.error(format!("Film {kind:?}: unknown film"))),
                }
                self.film = Some((p, at.clone()));
            }
            "Sampler" | "PixelFilter" | "Integrator" => {
                options_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?;
                match word {
                    "Sampler" => self.sampler(&kind, &kat, &p)?,
                    "PixelFilter" => self.filter(&kind, &kat, &p)?,
                    _ => self.integrator(&kind, &kat, &p)?,
                }
                p.check_used(&format!("{word} {kind:?}"))?;
            }
            "Accelerator" => {
                options_only(self, word)?;
                Self::string(l, word)?;
                let p = Self::params(l)?;
                // raydiant builds its own BVH: the choice changes no pixel
                for q in p.into_list() {
                    q.mark_read();
                }
            }
            "WorldBegin" => {
                options_only(self, word)?;
                self.in_world = true;
                self.saw_world = true;
                self.named_coords.insert("world".into(), Ctm::IDENTITY);
                self.state.ctm = Ctm::IDENTITY;
                self.state.active = [true, true];
            }
            "WorldEnd" => return Err(Self::v3(at, "WorldEnd")),
            "MakeNamedMedium" | "MediumInterface" => {
                // `MediumInterface "" ""` (no medium on either side) is harmless
                let mut names = Vec::new();
                while let Some(Token {
                    kind: Kind::Str(_), ..
                }) = l.peek()?
                {
                    if word == "MakeNamedMedium" && names.len() == 1 {
                        break;
                    }
                    names.push(Self::string(l, word)?.0);
                }
                if word == "MakeNamedMedium" {
                    Self::params(l)?;
                }
                if word == "MakeNamedMedium" || names.iter().any(|n| !n.is_empty()) {
                    return Err(
                        at.error(format!("{word}: participating media are not supported yet"))
                    );
                }
            }
            "MakeNamedMaterial" => {
                world_only(self, word)?;
                let (name, nat) = Self::string(l, word)?;
                let p = Self::params(l)?;
                let Some(kind) = p.string("type")? else {
                    return Err(
                        nat.error(format!("MakeNamedMaterial {name:?}: needs \"string type\""))
                    );
                };
                let p = p.with_defaults(self.attr("material"));
                let spec = self.material(&kind, &p, &nat)?;
                p.check_used(&format!("material {name:?} ({kind:?})"))?;
                match spec {
                    None => {
                        // an interface: shapes that name it are not surfaces
                        self.named_materials.insert(
                            name.clone(),
                            (MaterialSpec::new(ModelSpec::Classic), nat.clone()),
                        );
                        self.interfaces.insert(name);
                    }
                    Some(spec) => {
                        if self.named_materials.contains_key(&name) {
                            return Err(
                                nat.error(format!("MakeNamedMaterial: {name:?} is defined twice"))
                            );
                        }
                        self.b.material(Some(&name), spec.clone(), &nat)?;
                        self.named_materials.insert(name, (spec, nat));
                    }
                }
            }
            "NamedMaterial" => {
                world_only(self, word)?;
                let (name, nat) = Self::string(l, word)?;
                self.state.material = if self.interfaces.contains(&name) {
                    Mat::Interface
                } else {
                    Mat::Named(name, nat)
                };
            }
            "Material" => {
                world_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?.with_defaults(self.attr("material"));
                let spec = self.material(&kind, &p, &kat)?;
                p.check_used(&format!("Material {kind:?}"))?;
                self.state.material = match spec {
                    None => Mat::Interface,
                    Some(spec) => {
                        let id = self.b.material(None, spec.clone(), &kat)?;
                        Mat::Anonymous(id, Box::new(spec))
                    }
                };
            }
            "Texture" => {
                world_only(self, word)?;
                let (name, nat) = Self::string(l, word)?;
                let (kind, _) = Self::string(l, word)?;
                let (class, cat) = Self::string(l, word)?;
                let p = Self::params(l)?.with_defaults(self.attr("texture"));
                let float = match kind.as_str() {
                    "float" => true,
                    "spectrum" | "color" => false,
                    _ => {
                        return Err(nat.error(format!(
                            "Texture {name:?}: type {kind:?} must be \"float\" or \"spectrum\""
                        )))
                    }
                };
                let tex = self.texture(&class, float, &p, &cat)?;
                p.check_used(&format!("texture {name:?} ({class:?})"))?;
                self.textures.insert((name, float), tex);
            }
            "LightSource" => {
                world_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?.with_defaults(self.attr("light"));
                self.light(&kind, &p, &kat)?;
                p.check_used(&format!("LightSource {kind:?}"))?;
            }
            "AreaLightSource" => {
                world_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?.with_defaults(self.attr("light"));
                match kind.as_str() {
                    "diffuse" => {}
                    "area" => return Err(Self::v3(&kat, "AreaLightSource \"area\"")),
                    _ => {
                        return Err(kat.error(format!(
                            "AreaLightSource {kind:?}: only \"diffuse\" area lights exist"
                        )))
                    }
                }
                if p.has("filename") {
                    return Err(p
                        .at("filename")
                        .unwrap_or(kat.clone())
                        .error("AreaLightSource: an image on an area light is not supported yet"));
                }
                let l_rgb = self.light_color(&p, "L", &kat)?.unwrap_or(Color::ONE);
                let scale = p.float("scale", 1.0)?;
                let two_sided = p.bool("twosided", false)?;
                let power = p.float("power", -1.0)?;
                p.check_used("AreaLightSource \"diffuse\"")?;
                self.state.area_light = Some(AreaLight {
                    radiance: l_rgb * scale,
                    two_sided,
                    power: (power > 0.0).then_some(power),
                    at: kat,
                });
            }
            "Shape" => {
                world_only(self, word)?;
                let (kind, kat) = Self::string(l, word)?;
                let p = Self::params(l)?.with_defaults(self.attr("shape"));
                self.shape(&kind, &p, &kat)?;
                p.check_used(&format!("Shape {kind:?}"))?;
            }
            "ObjectBegin" => {
                world_only(self, word)?;
                let (name, nat) = Self::string(l, word)?;
                if let Some((open, _, oat)) = &self.instance {
                    return Err(nat.error(format!(
                        "ObjectBegin {name:?} inside ObjectBegin {open:?} (at {oat})"
                    )));
                }
                self.saved.push(Saved {
                    state: self.state.clone(),
                    all: true,
                    at: at.clone(),
                });
                self.instance = Some((name, Vec::new(), nat));
            }
            "ObjectEnd" => {
                let Some((name, shapes, nat)) = self.instance.take() else {
                    return Err(at.error("ObjectEnd without ObjectBegin"));
                };
                if let Some(s) = self.saved.pop() {
                    self.state = s.state;
                }
                if self.instances.insert(name.clone(), shapes).is_some() {
                    return Err(nat.error(format!("ObjectBegin: {name:?} is defined twice")));
                }
            }
            "ObjectInstance" => {
                world_only(self, word)?;
                let (name, nat) = Self::string(l, word)?;
                let Some(shapes) = self.instances.get(&name).cloned() else {
                    return Err(nat.error(format!(
                        "ObjectInstance: no object named {name:?} (ObjectBegin defines one)"
                    )));
                };
                let ctm = self.state.ctm;
                for s in shapes {
                    let placed = Ctm([ctm.0[0] * s.ctm.0[0], ctm.0[1] * s.ctm.0[1]]);
                    self.place(s.geometry, s.material, placed, &nat, None, s.alpha)?;
                }
            }
            _ => return Err(l.error(t.at, format!("unknown directive {word:?}"))),
        }
        Ok(())
    }

    fn attr(&self, target: &str) -> &[Param] {
        self.state
            .attributes
            .get(target)
            .map_or(&[][..], |a| &a[..])
    }

    fn sampler(&mut self, kind: &str, at: &Location, p: &Params) -> Result<(), Error> {
        let s = &mut self.b.settings;
        s.sampler = match kind {
            "halton" | "sobol" | "zsobol" | "paddedsobol" | "pmj02bn" => SamplerKind::Sobol,
            "stratified" => SamplerKind::Stratified,
            "independent" => SamplerKind::Independent,
            _ => return Err(at.error(format!("Sampler {kind:?}: unknown sampler"))),
        };
        if kind == "stratified" {
            let (x, y) = (p.int("xsamples", 4)?, p.int("ysamples", 4)?);
            p.ignore("jitter");
            s.spp = count(x * y, at, "xsamples x ysamples")?;
        } else {
            s.spp = count(p.int("pixelsamples", 16)?, at, "pixelsamples")?;
        }
        s.seed = p.int("seed", 0)?.max(0) as u64;
        p.ignore("randomization");
        Ok(())
    }

    fn filter(&mut self, kind: &str, at: &Location, p: &Params) -> Result<(), Error> {
        let (default, name) = match kind {
            "box" => (0.5, "box"),
            "triangle" => (2.0, "triangle"),
            "gaussian" => (1.5, "gaussian"),
            "mitchell" => (2.0, "mitchell"),
            "sinc" => (4.0, "sinc"),
            _ => return Err(at.error(format!("PixelFilter {kind:?}: unknown filter"))),
        };
        let (x, y) = (p.float("xradius", default)?, p.float("yradius", default)?);
        if x != y {
            self.warn(
                at,
                format!("PixelFilter {name}: xradius {x} and yradius {y} differ; raydiant's filters are round: {}", x.max(y)),
            )?;
        }
        let radius = x.max(y);
        if !(radius > 0.0 && radius <= crate::render::MAX_FILTER_RADIUS) {
            return Err(at.error(format!(
                "PixelFilter: radius {radius} must be above 0 and at most {}",
                crate::render::MAX_FILTER_RADIUS
            )));
        }
        self.b.settings.filter = match kind {
            "box" => Filter::Box { radius },
            "triangle" => Filter::Tent { radius },
            "gaussian" => Filter::Gaussian {
                radius,
                sigma: p.float("sigma", 0.5)?,
            },
            "sinc" => {
                let tau = p.float("tau", 3.0)?;
                if !(tau > 0.0 && tau <= 16.0) {
                    return Err(at.error(format!(
                        "PixelFilter sinc: tau {tau} must be above 0 and at most 16"
                    )));
                }
                Filter::Lanczos { radius, tau }
            }
            _ => Filter::Mitchell {
                radius,
                b: p.float("B", 1.0 / 3.0)?,
                c: p.float("C", 1.0 / 3.0)?,
            },
        };
        Ok(())
    }

    fn integrator(&mut self, kind: &str, at: &Location, p: &Params) -> Result<(), Error> {
        match kind {
            "path" => {}
            "volpath" => self.warn(
                at,
                "Integrator \"volpath\": raydiant has no media, so it is the path tracer",
            )?,
            "lighttracer" => {}
            "sppm" => {
                let n = p.int("iterations", 64)?;
                self.passes = Some(count(n, &p.at("iterations").unwrap_or(at.clone()), "iterations")?);
                let photons = p.int("photonsperiteration", -1)?;
                self.b.settings.photons = if photons <= 0 {
                    0
                } else if photons > crate::integrator::sppm::MAX_PHOTONS as i64 {
                    return Err(p.at("photonsperiteration").unwrap_or(at.clone()).error(format!(
                        "photonsperiteration {photons}: at most {}",
                        crate::integrator::sppm::MAX_PHOTONS
                    )));
                } else {
                    photons as u32
                };
                let r = p.float("radius", 1.0)?;
                if !(r > 0.0 && r.is_finite()) {
                    return Err(p
                        .at("radius")
                        .unwrap_or(at.clone())
                        .error(format!("radius {r}: must be above 0")));
                }
                self.b.settings.photon_radius = r;
                if p.has("seed") {
                    self.b.settings.seed = p.int("seed", 0)?.max(0) as u64;
                }
            }
            "bdpt" => {
                // (pbrt writes both kinds when both are asked for; raydiant one: the weighted)
                let weighted = p.bool("visualizeweights", false)?;
                let unweighted = p.bool("visualizestrategies", false)?;
                self.b.settings.strategy_images = weighted || unweighted;
                self.b.settings.strategy_weights = !unweighted || weighted;
                if weighted && unweighted {
                    self.warn(at, "Integrator \"bdpt\": \"visualizestrategies\" and \"visualizeweights\" both: raydiant writes the weighted images only")?;
                }
            }
            "mlt" => self.warn(
                at,
                format!("Integrator {kind:?}: raydiant has no such integrator yet; the path tracer renders the same image, with its own noise"),
            )?,
            _ => {
                return Err(at.error(format!(
                    "Integrator {kind:?}: not supported (path, volpath, bdpt, sppm, lighttracer, mlt are read)"
                )))
            }
        }
        self.b.settings.integrator = match kind {
            "lighttracer" => IntegratorKind::Light,
            "sppm" => IntegratorKind::Sppm,
            "bdpt" => IntegratorKind::Bdpt,
            _ => IntegratorKind::Path,
        };
        // pbrt-v4's maxdepth counts bounces as raydiant's max_depth counts segments past the
        // camera ray's: 1 is direct lighting in both
        let d = p.int("maxdepth", 5)?;
        if d < 1 || d > crate::render::MAX_DEPTH as i64 {
            return Err(p.at("maxdepth").unwrap_or(at.clone()).error(format!(
                "maxdepth {d}: raydiant renders depths 1 to {}",
                crate::render::MAX_DEPTH
            )));
        }
        self.b.settings.max_depth = d as u32;
        if p.bool("regularize", false)? {
            self.warn(at, "\"regularize\" is not supported: ignored")?;
        }
        for k in [
            "lightsampler",
            "visualizeweights",
            "visualizestrategies",
            "photonsperiteration",
            "radius",
            "seed",
            "iterations",
            "bootstrapsamples",
            "chains",
            "mutationsperpixel",
            "largestepprobability",
            "sigma",
        ] {
            let read = (kind == "sppm"
                && matches!(k, "photonsperiteration" | "radius" | "seed" | "iterations"))
                || (kind == "bdpt" && matches!(k, "visualizestrategies" | "visualizeweights"));
            if p.has(k) && !matches!(k, "lightsampler") && !read {
                self.warn(
                    &p.at(k).unwrap_or(at.clone()),
                    format!("\"{k}\" is for pbrt's {kind}: ignored"),
                )?;
            }
            p.ignore(k);
        }
        Ok(())
    }

    /// The camera and film, at the end of the file (the film's resolution decides the screen
    /// window).
    fn setup_camera(&mut self) -> Result<(), Error> {
        // the full film, and the pixels of it rendered: [x0, x1) x [y0, y1), y from the top
        let (w, h, bounds) = match self.film.take() {
            None => (1280, 720, None),
            Some((p, at)) => {
                let w = p.int("xresolution", 1280)?;
                let h = p.int("yresolution", 720)?;
                if w < 1 || h < 1 || (w as u64 * h as u64) > crate::render::MAX_PIXELS {
                    return Err(at.error(format!(
                        "Film: resolution {w}x{h} is out of range (at most {} pixels)",
                        crate::render::MAX_PIXELS
                    )));
                }
                if let Some(f) = p.string("filename")? {
                    self.b.output.file = Some(PathBuf::from(f));
                }
                let bounds = match (p.floats("cropwindow")?, p.ints("pixelbounds")?) {
                    (Some(_), Some(_)) => {
                        return Err(p
                            .at("pixelbounds")
                            .unwrap_or(at.clone())
                            .error("Film: give cropwindow or pixelbounds, not both"))
                    }
                    (Some(c), None) => {
                        let cat = p.at("cropwindow").unwrap_or(at.clone());
                        let [x0, x1, y0, y1] = <[f32; 4]>::try_from(c)
                            .map_err(|_| cat.error("cropwindow takes four numbers"))?;
                        if !(0.0 <= x0 && x0 < x1 && x1 <= 1.0 && 0.0 <= y0 && y0 < y1 && y1 <= 1.0)
                        {
                            return Err(cat.error(format!(
                                "cropwindow [{x0} {x1} {y0} {y1}] must lie within [0, 1] and not be empty"
                            )));
                        }
                        // pbrt-v4's pixels of a crop window: from ceil(res * min) to ceil(res * max)
                        let px = |v: f32, n: i64| (n as f64 * v as f64).ceil() as i64;
                        Some(([px(x0, w), px(x1, w), px(y0, h), px(y1, h)], cat))
                    }
                    (None, Some(b)) => {
                        let bat = p.at("pixelbounds").unwrap_or(at.clone());
                        let [x0, x1, y0, y1] = <[i64; 4]>::try_from(b)
                            .map_err(|_| bat.error("pixelbounds takes four integers"))?;
                        Some(([x0, x1, y0, y1], bat))
                    }
                    (None, None) => None,
                };
                if let Some(([x0, x1, y0, y1], bat)) = &bounds {
                    if !(0 <= *x0 && x0 < x1 && *x1 <= w && 0 <= *y0 && y0 < y1 && *y1 <= h) {
                        return Err(bat.error(format!(
                            "the pixels [{x0}, {x1}) x [{y0}, {y1}) must lie within the {w}x{h} film and not be empty"
                        )));
                    }
                }
                for k in ["iso", "exposuretime", "whitebalance", "sensor"] {
                    if p.has(k) {
                        return Err(p.at(k).unwrap_or(at.clone()).error(format!(
                            "Film: \"{k}\" (a camera sensor) is not supported yet"
                        )));
                    }
                }
                if let Some(cs) = p.string("colorspace")? {
                    if cs != "srgb" {
                        return Err(p.at("colorspace").unwrap_or(at.clone()).error(format!(
                            "Film: colorspace {cs:?}: raydiant writes linear sRGB images only"
                        )));
                    }
                }
                for k in ["diagonal", "savefp16", "maxcomponentvalue", "writefp16"] {
                    p.ignore(k);
                }
                p.check_used("Film \"rgb\"")?;
                (w as u32, h as u32, bounds.map(|b| b.0))
            }
        };
        // a crop renders only its pixels: the image is their size, the screen window their part
        self.b.settings.width = bounds.map_or(w, |b| (b[1] - b[0]) as u32);
        self.b.settings.height = bounds.map_or(h, |b| (b[3] - b[2]) as u32);
        let (p, ctm, at, ortho) = match self.camera.take() {
            Some(c) => c,
            None => (
                Params::default(),
                Ctm::IDENTITY,
                Location::file(&self.base),
                false,
            ),
        };
        let frame = |m: DMat4| -> Result<(Vec3, Vec3, Vec3, Vec3), Error> {
            let inv = m.inverse();
            if !inv.is_finite() {
                return Err(at.error("Camera: the camera transform cannot be inverted"));
            }
            let point = |v: DVec4| {
                let q = inv * v;
                Vec3::new(q.x as f32, q.y as f32, q.z as f32)
            };
            let pos = point(DVec4::new(0.0, 0.0, 0.0, 1.0));
            let dir = |v: DVec4| point(v).normalize_or_zero();
            Ok((pos, dir(DVec4::X), dir(DVec4::Y), dir(DVec4::Z)))
        };
        let (pos, right, up, forward) = frame(ctm.0[0])?;
        if right == Vec3::ZERO || up == Vec3::ZERO || forward == Vec3::ZERO {
            return Err(at.error("Camera: the camera transform flattens space"));
        }
        let fov = if ortho { 90.0 } else { p.float("fov", 90.0)? };
        let mut cam = Camera::look_at(pos, pos + forward, up, fov)
            .map_err(|e| at.error(format!("Camera: {e}")))?;
        if ortho {
            // pbrt's orthographic screen window is in camera-space units
            cam.projection = crate::camera::Projection::Orthographic { half_width: 1.0 };
        }
        // pbrt's camera frame may be left-handed (its x is `up x forward`, raydiant's is
        // `forward x up`): such a frame shows the image mirrored, which a screen window running
        // from right to left says exactly
        let mirrored = cam.right.dot(right) < 0.0;
        let aspect = p.float("frameaspectratio", w as f32 / h as f32)?;
        let mut window = match p.floats("screenwindow")? {
            Some(v) if v.len() == 4 => [v[0], v[1], v[2], v[3]],
            Some(_) => {
                return Err(p
                    .at("screenwindow")
                    .unwrap_or(at.clone())
                    .error("screenwindow takes four numbers"))
            }
            // fov spans the shorter side
            None if aspect > 1.0 => [-aspect, aspect, -1.0, 1.0],
            None => [-1.0, 1.0, -1.0 / aspect, 1.0 / aspect],
        };
        if let Some([x0, x1, y0, y1]) = bounds {
            let [wx0, wx1, wy0, wy1] = window;
            let x = |px: i64| wx0 + (wx1 - wx0) * px as f32 / w as f32;
            let y = |py: i64| wy1 - (wy1 - wy0) * py as f32 / h as f32;
            window = [x(x0), x(x1), y(y1), y(y0)];
        }
        if mirrored {
            window = [-window[0], -window[1], window[2], window[3]];
        }
        cam.screen_window = Some(window);
        cam.lens_radius = p.float("lensradius", 0.0)?;
        cam.focus_distance = p.float("focaldistance", 1e6)?;
        let (open, close) = (p.float("shutteropen", 0.0)?, p.float("shutterclose", 1.0)?);
        if close < open {
            return Err(at.error("Camera: the shutter closes before it opens"));
        }
        cam.shutter = [open, close];
        if ctm.moves() {
            let (p1, _, u1, f1) = frame(ctm.0[1])?;
            cam = cam
                .moving_to(p1, p1 + f1, u1)
                .map_err(|e| at.error(format!("Camera at the shutter's close: {e}")))?;
        }
        p.ignore("lensradius");
        p.check_used(if ortho {
            "Camera \"orthographic\""
        } else {
            "Camera \"perspective\""
        })?;
        self.b.camera = Some(cam);
        Ok(())
    }

    fn finish(mut self) -> Result<SceneBuilder, Error> {
        if let Some(s) = self.saved.last() {
            return Err(s.at.error("AttributeBegin without AttributeEnd"));
        }
        if let Some((name, _, at)) = &self.instance {
            return Err(at.error(format!("ObjectBegin {name:?} without ObjectEnd")));
        }
        if !self.saw_world {
            return Err(Location::file(&self.base).error("the file has no WorldBegin"));
        }
        self.setup_camera()?;
        if let Some(n) = self.passes {
            self.b.settings.spp = n;
        }
        self.flush()?;
        Ok(self.b)
    }

    /// The objects and lights to the builder, in the order of raydiant's own format.
    fn flush(&mut self) -> Result<(), Error> {
        let kind = |o: &ObjectSpec| match &o.geometry {
            crate::scene::Geometry::Mesh(_) | crate::scene::Geometry::Csg(..) => Shape::ORDER.len(),
            crate::scene::Geometry::Shape(s) => Shape::ORDER
                .iter()
                .position(|k| *k == s.kind())
                .unwrap_or(Shape::ORDER.len()),
        };
        let mut objects = std::mem::take(&mut self.objects);
        objects.sort_by_key(|(o, _, _)| kind(o));
        let mut areas = Vec::new();
        for (spec, at, area) in objects {
            let id = self.b.object(spec, &at)?;
            if let Some(lat) = area {
                areas.push((id, lat));
            }
        }
        let mut lights = std::mem::take(&mut self.lights);
        lights.sort_by_key(|(l, _)| l.format_order());
        for (l, at) in lights {
            self.b.light(l, &at)?;
        }
        for (id, (lat, two_sided)) in areas {
            let light = LightSpec::Area {
                object: ObjectRef::Id(id),
                samples: 4,
                two_sided,
            };
            self.b.light(light, &lat)?;
        }
        Ok(())
    }

    /// A spectrum given by name as what it stands for: one of pbrt-v4's named spectra
    /// (`named_spectra.rs`), or else a file of wavelength and value pairs (`.spd`, `#`
    /// comments), relative to the main file's folder as every path is.
    fn resolve(&mut self, s: Spectral, at: &Location) -> Result<Spectral, Error> {
        let Spectral::Named(n) = s else {
            return Ok(s);
        };
        match named_spectra::named(&n) {
            Some(named_spectra::Named::Table(t)) => return Ok(Spectral::Samples(t.to_vec())),
            Some(named_spectra::Named::Blackbody(t)) => return Ok(Spectral::Blackbody(t)),
            Some(named_spectra::Named::Chromaticity(x, y)) => return Ok(Spectral::Xy(x, y)),
            None if named_spectra::known_elsewhere(&n) => {
                return Err(at.error(format!(
                    "spectrum {n:?}: raydiant does not have this named spectrum (it has \
                     pbrt-v4's metal-Ag/Al/Au/Cu/MgO/TiO2-eta and -k, glass-BK7, -BAF10, \
                     -FK51A, -LASF9, -F5, -F10, -F11, stdillum-A, -D50, -D65, -F1..-F12 and \
                     illum-acesD60)"
                )))
            }
            None => {}
        }
        let path = self.path(&n);
        let text = crate::files::read_limited(&path, 1 << 24, "spectrum file")
            .map_err(|e| at.error(format!("spectrum {n:?} is not a named spectrum, and {e}")))?;
        let text = String::from_utf8_lossy(&text);
        let file = Location::file(&path);
        let mut values = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("");
            for word in line.split(|c: char| c.is_whitespace() || c == ',') {
                if word.is_empty() {
                    continue;
                }
                let v: f32 = word
                    .parse()
                    .ok()
                    .filter(|v: &f32| v.is_finite())
                    .ok_or_else(|| {
                        Location {
                            line: i as u32 + 1,
                            ..file.clone()
                        }
                        .error(format!("spectrum file: {word:?} is not a number"))
                    })?;
                values.push(v);
            }
        }
        if values.len() < 2 || values.len() % 2 != 0 {
            return Err(file.error(format!(
                "spectrum file: needs wavelength and value pairs, found {} numbers",
                values.len()
            )));
        }
        let pairs: Vec<(f32, f32)> = values.chunks(2).map(|c| (c[0], c[1])).collect();
        check_pairs(&pairs, &file)?;
        Ok(Spectral::Samples(pairs))
    }

    /// An RGB from another colour space as sRGB: a colour outside sRGB's gamut (a negative
    /// channel) is clamped into it, a warning.
    fn gamut(&mut self, c: [f32; 3], name: &str, at: &Location) -> Result<[f32; 3], Error> {
        if c.iter().any(|v| *v < 0.0) && self.state.color_space != spectrum::SRGB {
            self.warn(
                at,
                format!("\"{name}\" {c:?} lies outside sRGB's gamut, which raydiant renders in: clamped"),
            )?;
            return Ok(c.map(|v| v.max(0.0)));
        }
        Ok(c)
    }

    /// A light's colour parameter: an RGB as it is; a spectrum or black body at luminance 1
    /// (pbrt-v4's normalisation of light spectra).
    fn light_color(
        &mut self,
        p: &Params,
        name: &str,
        at: &Location,
    ) -> Result<Option<Color>, Error> {
        let Some(s) = p.spectral(name, false)? else {
            return Ok(None);
        };
        let here = p.at(name).unwrap_or(at.clone());
        let rgb = match self.resolve(s, &here)? {
            Spectral::Rgb(c) => {
                let c = self.state.color_space.illuminant_to_srgb(c);
                self.gamut(c, name, &here)?
            }
            Spectral::Xy(x, y) => {
                // the chromaticity at luminance Y = 1: X = x / y, Z = (1 - x - y) / y
                spectrum::xyz_to_srgb([x / y, 1.0, (1.0 - x - y) / y]).map(|c| c.max(0.0))
            }
            Spectral::Blackbody(t) => {
                if !(t > 0.0) {
                    return Err(here.error(format!("blackbody: temperature {t} must be above 0 K")));
                }
                spectrum::emission_rgb(|l| spectrum::blackbody(l, t))
                    .ok_or_else(|| here.error("blackbody: no visible light"))?
            }
            Spectral::Samples(v) => {
                check_pairs(&v, &here)?;
                spectrum::emission_rgb(spectrum::piecewise(&v))
                    .ok_or_else(|| here.error("spectrum: no visible light"))?
            }
            Spectral::Named(n) => return Err(here.error(format!("spectrum {n:?}: not resolved"))),
            Spectral::Constant(c) => [c; 3],
            Spectral::Texture(_) => return Err(here.error("a light's colour cannot be a texture")),
        };
        let c = Color::from(rgb);
        if !c.is_finite() || c.min_element() < 0.0 {
            return Err(here.error(format!("{name}: {rgb:?} must be finite and not negative")));
        }
        Ok(Some(c))
    }

    /// A material parameter that is a colour (reflectance), value or texture.
    fn color_input(
        &mut self,
        p: &Params,
        name: &str,
        at: &Location,
    ) -> Result<Option<Input>, Error> {
        let Some(s) = p.spectral(name, true)? else {
            return Ok(None);
        };
        let here = p.at(name).unwrap_or(at.clone());
        Ok(Some(match self.resolve(s, &here)? {
            Spectral::Rgb(c) => {
                let c = self.state.color_space.reflectance_to_srgb(c);
                Input::Value(Color::from(self.gamut(c, name, &here)?))
            }
            Spectral::Constant(c) => Input::scalar(c),
            Spectral::Samples(v) => {
                check_pairs(&v, &here)?;
                Input::Value(Color::from(spectrum::mean_rgb(spectrum::piecewise(&v))))
            }
            Spectral::Named(n) => return Err(here.error(format!("spectrum {n:?}: not resolved"))),
            Spectral::Blackbody(_) | Spectral::Xy(..) => {
                return Err(here.error("an illuminant is a light's colour, not a surface's"))
            }
            Spectral::Texture(t) => self.texture_input(&t, false, &here)?,
        }))
    }

    /// A scalar material parameter, value or texture.
    fn float_input(&mut self, p: &Params, name: &str) -> Result<Option<Input>, Error> {
        let Some(q) = p.get(name, &["float", "texture"])? else {
            return Ok(None);
        };
        let at = q.at.clone();
        match (&q.values, q.ty.as_str()) {
            (Values::Strs(s), "texture") if s.len() == 1 => {
                let t = s[0].clone();
                Ok(Some(self.texture_input(&t, true, &at)?))
            }
            (Values::Nums(v), "float") if v.len() == 1 => Ok(Some(Input::scalar(v[0] as f32))),
            _ => Err(q.error("expects one value")),
        }
    }

    fn texture_input(&mut self, name: &str, float: bool, at: &Location) -> Result<Input, Error> {
        // pbrt keeps float and spectrum textures apart; a spectrum texture may stand for a float
        let t = self
            .textures
            .get(&(name.to_string(), float))
            .or_else(|| self.textures.get(&(name.to_string(), !float)))
            .cloned();
        match t {
            Some(Tex::Value(c)) => Ok(Input::Value(c)),
            Some(Tex::Made(id)) => Ok(Input::Texture(TextureRef::Id(id))),
            None => Err(at.error(format!("no texture named {name:?}"))),
        }
    }

    fn texture(
        &mut self,
        class: &str,
        float: bool,
        p: &Params,
        at: &Location,
    ) -> Result<Tex, Error> {
        let value = |s: &mut Self, name: &str, default: f32| -> Result<Color, Error> {
            let i = if float {
                s.float_input(p, name)?
            } else {
                s.color_input(p, name, at)?
            };
            match i {
                None => Ok(Color::splat(default)),
                Some(Input::Value(c)) => Ok(c),
                Some(Input::Texture(_)) => Err(p
                    .at(name)
                    .unwrap_or(at.clone())
                    .error("a texture of textures is not supported yet: give a value")),
            }
        };
        if let Some(m) = p.string("mapping")? {
            if m != "uv" {
                return Err(p.at("mapping").unwrap_or(at.clone()).error(format!(
                    "texture mapping {m:?}: only \"uv\" is supported yet"
                )));
            }
        }
        let (su, sv) = (p.float("uscale", 1.0)?, p.float("vscale", 1.0)?);
        if p.float("udelta", 0.0)? != 0.0 || p.float("vdelta", 0.0)? != 0.0 {
            return Err(at.error("texture: udelta and vdelta are not supported yet"));
        }
        match class {
            "constant" => Ok(Tex::Value(value(self, "value", 1.0)?)),
            // of values, one value; of textures, raydiant's scale and mix textures
            "scale" | "mix" => {
                let input = |s: &mut Self, name: &str, float: bool, default: f32| {
                    let i = if float {
                        s.float_input(p, name)?
                    } else {
                        s.color_input(p, name, at)?
                    };
                    Ok::<_, Error>(i.unwrap_or(Input::scalar(default)))
                };
                let spec = if class == "scale" {
                    TextureSpec::Scale {
                        a: input(self, "tex", float, 1.0)?,
                        b: input(self, "scale", true, 1.0)?,
                    }
                } else {
                    TextureSpec::Mix {
                        a: input(self, "tex1", float, 0.0)?,
                        b: input(self, "tex2", float, 1.0)?,
                        amount: input(self, "amount", true, 0.5)?,
                    }
                };
                match &spec {
                    TextureSpec::Scale {
                        a: Input::Value(a),
                        b: Input::Value(b),
                    } => Ok(Tex::Value(*a * *b)),
                    TextureSpec::Mix {
                        a: Input::Value(a),
                        b: Input::Value(b),
                        amount: Input::Value(t),
                    } => Ok(Tex::Value(*a * (1.0 - t.x) + *b * t.x)),
                    _ => Ok(Tex::Made(self.b.texture(None, spec, at)?)),
                }
            }
            "checkerboard" => {
                if p.int("dimension", 2)? != 2 {
                    return Err(at.error("checkerboard: only 2D checkerboards are supported yet"));
                }
                if su != sv {
                    return Err(at.error(format!(
                        "checkerboard: uscale {su} and vscale {sv} differ; raydiant's checker has one scale"
                    )));
                }
                let even = value(self, "tex1", 1.0)?;
                let odd = value(self, "tex2", 0.0)?;
                let id = self.b.texture(
                    None,
                    TextureSpec::Checker {
                        even,
                        odd,
                        scale: su,
                    },
                    at,
                )?;
                Ok(Tex::Made(id))
            }
            "imagemap" => {
                let Some(f) = p.string("filename")? else {
                    return Err(at.error("imagemap: needs \"string filename\""));
                };
                let file = self.path(&f);
                let ext = crate::image_io::extension(&file);
                if !matches!(
                    ext.as_deref(),
                    Some("png" | "jpg" | "jpeg" | "tga" | "exr" | "hdr" | "pfm")
                ) {
                    return Err(p.at("filename").unwrap_or(at.clone()).error(format!(
                        "imagemap {f:?}: raydiant reads PNG, JPEG, TGA, EXR, HDR and PFM images"
                    )));
                }
                if p.float("scale", 1.0)? != 1.0 || p.bool("invert", false)? {
                    return Err(at.error("imagemap: scale and invert are not supported yet"));
                }
                if let Some(e) = p.string("encoding")? {
                    let expected = if float { "linear" } else { "sRGB" };
                    let eight_bit = matches!(ext.as_deref(), Some("png" | "jpg" | "jpeg" | "tga"));
                    if eight_bit && e != expected {
                        return Err(p.at("encoding").unwrap_or(at.clone()).error(format!(
                            "imagemap: encoding {e:?}: raydiant reads an 8-bit {} texture as {expected}",
                            if float { "float" } else { "colour" }
                        )));
                    }
                }
                for k in ["filter", "maxanisotropy", "wrap"] {
                    p.ignore(k);
                }
                let id = self.b.texture(
                    None,
                    TextureSpec::image_scaled(file, Vec2::new(su, sv)),
                    &p.at("filename").unwrap_or(at.clone()),
                )?;
                Ok(Tex::Made(id))
            }
            _ => Err(at.error(format!("texture {class:?} is not supported yet"))),
        }
    }

    /// The builder's roughness for pbrt's `roughness` (or `uroughness`/`vroughness`): pbrt's
    /// GGX alpha is `sqrt(r)` with `remaproughness` (the default), `r` without; raydiant's is
    /// the square of its roughness.
    fn roughness(&mut self, p: &Params, at: &Location) -> Result<Input, Error> {
        self.roughness_of(p, "", at)
    }

    /// The roughness of one layer (`prefix` "interface." or "conductor." for a coated
    /// conductor's), as raydiant's isotropic roughness (anisotropic roughness is a warning).
    fn roughness_of(&mut self, p: &Params, prefix: &str, at: &Location) -> Result<Input, Error> {
        let (u, v) = self.roughness_uv(p, prefix, at)?;
        if v != u {
            let (au, av) = (u * u, v * v);
            self.warn(
                at,
                format!("anisotropic roughness (alpha {au} and {av}): raydiant's microfacets here are isotropic, alpha {}", (au * av).sqrt()),
            )?;
        }
        Ok(Input::scalar(if u == v { u } else { (u * v).sqrt() }))
    }

    /// pbrt's roughness along u and along v (`uroughness`, `vroughness`, either given by
    /// `roughness`) as raydiant's roughnesses: pbrt's GGX alpha is `sqrt(r)` with
    /// `remaproughness` (the default), `r` without; raydiant's roughness is `sqrt(alpha)`.
    fn roughness_uv(
        &mut self,
        p: &Params,
        prefix: &str,
        at: &Location,
    ) -> Result<(f32, f32), Error> {
        let remap = p.bool("remaproughness", true)?;
        let u = self.float_input(p, &format!("{prefix}uroughness"))?;
        let v = self.float_input(p, &format!("{prefix}vroughness"))?;
        let r = self.float_input(p, &format!("{prefix}roughness"))?;
        let value = |i: &Option<Input>| match i {
            Some(Input::Value(c)) => Ok(Some(c.x)),
            Some(Input::Texture(_)) => Err(at.error("a textured roughness is not supported yet")),
            None => Ok(None),
        };
        let (u, v, r) = (value(&u)?, value(&v)?, value(&r)?);
        let (au, av) = match (u, v, r) {
            (Some(u), Some(v), _) => (u, v),
            (Some(u), None, _) => (u, r.unwrap_or(0.0)),
            (None, Some(v), _) => (r.unwrap_or(0.0), v),
            (None, None, r) => (r.unwrap_or(0.0), r.unwrap_or(0.0)),
        };
        let alpha = |x: f32| if remap { x.max(0.0).sqrt() } else { x.max(0.0) };
        Ok((alpha(au).sqrt().min(1.0), alpha(av).sqrt().min(1.0)))
    }

    /// A spectrum or RGB per channel (eta, k): the mean under each channel's matching function.
    fn channels(&mut self, p: &Params, name: &str, at: &Location) -> Result<Option<Color>, Error> {
        let Some(s) = p.spectral(name, true)? else {
            return Ok(None);
        };
        let here = p.at(name).unwrap_or(at.clone());
        Ok(Some(match self.resolve(s, &here)? {
            Spectral::Rgb(c) => {
                let c = self.state.color_space.reflectance_to_srgb(c);
                Color::from(self.gamut(c, name, &here)?)
            }
            Spectral::Constant(c) => Color::splat(c),
            Spectral::Samples(v) => {
                check_pairs(&v, &here)?;
                Color::from(spectrum::mean_rgb(spectrum::piecewise(&v)))
            }
            Spectral::Named(n) => return Err(here.error(format!("spectrum {n:?}: not resolved"))),
            _ => return Err(here.error(format!("\"{name}\" must be a value or a spectrum"))),
        }))
    }

    /// A pbrt material as the builder's (`None`: an interface, no surface).
    fn material(
        &mut self,
        kind: &str,
        p: &Params,
        at: &Location,
    ) -> Result<Option<MaterialSpec>, Error> {
        p.ignore("type");
        if let Some(d) = p.at("displacement") {
            p.ignore("displacement");
            self.warn(&d, "displacement is not supported: ignored")?;
        }
        let normal_map = match p.string("normalmap")? {
            None => None,
            Some(f) => {
                let here = p.at("normalmap").unwrap_or(at.clone());
                let id = self
                    .b
                    .texture(None, TextureSpec::image(self.path(&f)), &here)?;
                Some(TextureRef::Id(id))
            }
        };
        let mut spec = match kind {
            "interface" | "" | "none" => return Ok(None),
            "diffuse" => MaterialSpec {
                color: Some(
                    self.color_input(p, "reflectance", at)?
                        .unwrap_or(Input::scalar(0.5)),
                ),
                ..MaterialSpec::new(ModelSpec::Diffuse)
            },
            "coateddiffuse" => {
                let mut s = MaterialSpec {
                    color: Some(
                        self.color_input(p, "reflectance", at)?
                            .unwrap_or(Input::scalar(0.5)),
                    ),
                    roughness: self.roughness(p, at)?,
                    ..MaterialSpec::new(ModelSpec::Plastic)
                };
                s.classic.ior = self.eta(p, at)?;
                self.clear_coat(p, at)?;
                s
            }
            // (anisotropic: raydiant's conductor has both roughnesses)
            "conductor" => {
                let (u, v) = self.roughness_uv(p, "", at)?;
                MaterialSpec {
                    roughness: Input::scalar(u),
                    roughness_v: (u != v).then_some(Input::scalar(v)),
                    ..MaterialSpec::new(ModelSpec::Conductor(self.metal(p, "", at)?))
                }
            }
            "coatedconductor" => {
                let metal = self.metal(p, "conductor.", at)?;
                let base_roughness = self.roughness_of(p, "conductor.", at)?;
                let mut s = MaterialSpec {
                    roughness: self.roughness_of(p, "interface.", at)?,
                    ..MaterialSpec::new(ModelSpec::CoatedConductor {
                        metal,
                        base_roughness,
                    })
                };
                s.classic.ior = self.eta_of(p, "interface.eta", at)?;
                self.clear_coat(p, at)?;
                s
            }
            "thindielectric" => {
                let mut s = MaterialSpec::new(ModelSpec::ThinDielectric);
                s.classic.ior = self.eta(p, at)?;
                s
            }
            "diffusetransmission" => {
                let scale = p.float("scale", 1.0)?;
                let scaled = |i: Input| {
                    match i {
                    Input::Value(c) => Ok(Input::Value(c * scale)),
                    t if scale == 1.0 => Ok(t),
                    _ => Err(at.error(
                        "diffusetransmission: a scale of a textured reflectance or transmittance is not supported yet",
                    )),
                }
                };
                let r = self
                    .color_input(p, "reflectance", at)?
                    .unwrap_or(Input::scalar(0.25));
                let t = self
                    .color_input(p, "transmittance", at)?
                    .unwrap_or(Input::scalar(0.25));
                MaterialSpec {
                    color: Some(scaled(r)?),
                    ..MaterialSpec::new(ModelSpec::DiffuseTransmission {
                        transmittance: scaled(t)?,
                    })
                }
            }
            "dielectric" => {
                let mut s = MaterialSpec {
                    roughness: self.roughness(p, at)?,
                    ..MaterialSpec::new(ModelSpec::Dielectric)
                };
                s.classic.ior = self.eta(p, at)?;
                s.classic.tir = TotalInternalReflection::Reflect;
                s
            }
            "mix" => {
                let Some(names) = p.strings_of("materials", &["string"])? else {
                    return Err(at.error("mix: needs \"string materials\" [ a b ]"));
                };
                let here = p.at("materials").unwrap_or(at.clone());
                if names.len() != 2 {
                    return Err(
                        here.error(format!("mix: needs two materials, found {}", names.len()))
                    );
                }
                let r = |n: &str| MaterialRef::Name(n.to_string(), here.clone());
                let weight = self.float_input(p, "amount")?.unwrap_or(Input::scalar(0.5));
                MaterialSpec::new(ModelSpec::Blend {
                    a: r(&names[0]),
                    b: r(&names[1]),
                    weight,
                })
            }
            "matte" | "plastic" | "uber" | "substrate" | "translucent" | "metal" | "mirror"
            | "glass" | "fourier" | "kdsubsurface" | "disney" => {
                return Err(Self::v3(at, &format!("Material {kind:?}")))
            }
            "hair" | "measured" | "subsurface" => {
                return Err(at.error(format!("material {kind:?} is not supported yet")))
            }
            _ => return Err(at.error(format!("unknown material {kind:?}"))),
        };
        spec.normal_map = normal_map;
        Ok(Some(spec))
    }

    /// A layered material's coat is clear: an absorbing one (`albedo`) is an error; its
    /// thickness and the random walk's settings do not apply to raydiant's closed form.
    fn clear_coat(&mut self, p: &Params, at: &Location) -> Result<(), Error> {
        if let Some(Input::Value(a)) = self.color_input(p, "albedo", at)? {
            if a != Color::ZERO {
                return Err(p
                    .at("albedo")
                    .unwrap_or(at.clone())
                    .error("an absorbing coat (albedo) is not supported yet"));
            }
        }
        for k in ["thickness", "g", "maxdepth", "nsamples"] {
            p.ignore(k);
        }
        Ok(())
    }

    /// A conductor's complex index: `{prefix}eta` and `{prefix}k` (spectra or RGB), or the
    /// artist's `reflectance`; pbrt-v4's copper where neither is given.
    fn metal(&mut self, p: &Params, prefix: &str, at: &Location) -> Result<Metal, Error> {
        Ok(match self.color_input(p, "reflectance", at)? {
            // pbrt's artist's conductor: eta 1 and k from the reflectance, so that normal
            // incidence reflects it
            Some(Input::Value(r)) => {
                let r = r.clamp(Color::ZERO, Color::splat(0.9999));
                Metal {
                    eta: Color::ONE,
                    k: (r * 4.0 / (Color::ONE - r)).powf(0.5),
                }
            }
            Some(Input::Texture(_)) => {
                return Err(at.error("conductor: a textured reflectance is not supported yet"))
            }
            None => {
                let eta = self.channels(p, &format!("{prefix}eta"), at)?;
                let k = self.channels(p, &format!("{prefix}k"), at)?;
                match (eta, k) {
                    (Some(eta), Some(k)) => Metal { eta, k },
                    (None, None) => {
                        // pbrt-v4's default: copper, "metal-Cu-eta" and "metal-Cu-k"
                        let mean = |n: &str| match named_spectra::named(n) {
                            Some(named_spectra::Named::Table(t)) => {
                                Color::from(spectrum::mean_rgb(spectrum::piecewise(t)))
                            }
                            _ => Color::ONE,
                        };
                        Metal {
                            eta: mean("metal-Cu-eta"),
                            k: mean("metal-Cu-k"),
                        }
                    }
                    _ => return Err(at.error(format!("give both {prefix}eta and {prefix}k"))),
                }
            }
        })
    }

    /// A dielectric's `eta` (a number, or a spectrum reduced to its mean under green).
    fn eta(&mut self, p: &Params, at: &Location) -> Result<f32, Error> {
        self.eta_of(p, "eta", at)
    }

    /// The index `name` (a number, or a spectrum reduced to its mean under green).
    fn eta_of(&mut self, p: &Params, name: &str, at: &Location) -> Result<f32, Error> {
        let eta = match self.channels(p, name, at)? {
            None => 1.5,
            Some(c) => {
                if (c.x - c.z).abs() > 1e-4 {
                    self.warn(
                        at,
                        format!("eta varies with wavelength ({c:?}): raydiant has no dispersion, eta {}", c.y),
                    )?;
                }
                c.y
            }
        };
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(p
                .at(name)
                .unwrap_or(at.clone())
                .error(format!("eta {eta} must be positive")));
        }
        Ok(eta)
    }

    fn light(&mut self, kind: &str, p: &Params, at: &Location) -> Result<(), Error> {
        let scale = p.float("scale", 1.0)?;
        // pbrt-v4's photometric normalisation: a light's colour has luminance 1 (an RGB keeps
        // its own), so "power" (lm) or "illuminance" (lx) divided by the light's extent `k_e`
        // scales it to that power or illuminance
        let power = |name: &str| -> Result<Option<f32>, Error> {
            let v = p.float(name, -1.0)?;
            Ok((v > 0.0).then_some(v))
        };
        let (phi, e_v) = (power("power")?, power("illuminance")?);
        let misplaced = match kind {
            "point" | "spot" => p.at("illuminance"),
            "distant" | "infinite" => p.at("power"),
            _ => None,
        };
        if let Some(m) = misplaced {
            return Err(m.error(format!("LightSource {kind:?} takes no such parameter")));
        }
        let ctm = self.state.ctm;
        if ctm.moves() {
            self.warn(
                at,
                "a moving light is placed where it is at the shutter's open",
            )?;
        }
        let m = ctm.0[0];
        let point = |v: [f32; 3]| {
            let q = m * DVec4::new(v[0] as f64, v[1] as f64, v[2] as f64, 1.0);
            Vec3::new((q.x / q.w) as f32, (q.y / q.w) as f32, (q.z / q.w) as f32)
        };
        let vector = |v: Vec3| {
            let q = m * DVec4::new(v.x as f64, v.y as f64, v.z as f64, 0.0);
            Vec3::new(q.x as f32, q.y as f32, q.z as f32)
        };
        let spec = match kind {
            "point" => {
                let i = self.light_color(p, "I", at)?.unwrap_or(Color::ONE);
                // a point light radiates over the sphere: k_e = 4 pi
                let k = phi.map_or(1.0, |phi| phi / (4.0 * std::f32::consts::PI));
                LightSpec::Point {
                    position: point(p.point("from", [0.0; 3])?),
                    intensity: i * scale * k,
                    falloff: crate::light::Falloff::InverseSquare,
                    body: None,
                }
            }
            "spot" => {
                let i = self.light_color(p, "I", at)?.unwrap_or(Color::ONE);
                let from = p.point("from", [0.0; 3])?;
                let to = p.point("to", [0.0, 0.0, 1.0])?;
                let angle = p.float("coneangle", 30.0)?;
                let delta = p.float("conedelta", 5.0)?;
                // the cone, with half its smooth edge: k_e = 2 pi ((1 - cos_start) + (cos_start - cos_end) / 2)
                let (cos_end, cos_start) = (
                    angle.to_radians().cos(),
                    (angle - delta.min(angle)).to_radians().cos(),
                );
                let k_e =
                    2.0 * std::f32::consts::PI * ((1.0 - cos_start) + (cos_start - cos_end) * 0.5);
                let k = phi.map_or(1.0, |phi| phi / k_e);
                LightSpec::Spot {
                    position: point(from),
                    look_at: point(to),
                    intensity: i * scale * k,
                    falloff: crate::light::Falloff::InverseSquare,
                    angle,
                    soft_edge: delta.min(angle),
                    edge: crate::light::SpotEdge::Smooth,
                    pattern: None,
                }
            }
            "distant" => {
                let l = self.light_color(p, "L", at)?.unwrap_or(Color::ONE);
                let from = Vec3::from(p.point("from", [0.0; 3])?);
                let to = Vec3::from(p.point("to", [0.0, 0.0, 1.0])?);
                LightSpec::Directional {
                    direction: vector(to - from),
                    radiance: l * scale * e_v.unwrap_or(1.0),
                }
            }
            "infinite" => {
                if let Some(f) = p.string("filename")? {
                    let fat = p.at("filename").unwrap_or(at.clone());
                    if p.has("L") {
                        return Err(
                            fat.error("LightSource \"infinite\": give L or filename, not both")
                        );
                    }
                    if e_v.is_some() {
                        return Err(fat.error(
                            "LightSource \"infinite\": illuminance with an image is not supported yet",
                        ));
                    }
                    if p.has("portal") {
                        return Err(
                            at.error("LightSource \"infinite\": portals are not supported yet")
                        );
                    }
                    let img = self.environment_map(&self.path(&f), m, &fat)?;
                    self.b.background = Background::Environment(Arc::new(
                        crate::light::Environment::new(img, scale, 0.0),
                    ));
                    return Ok(());
                }
                if p.has("portal") {
                    return Err(at.error("LightSource \"infinite\": portals are not supported yet"));
                }
                // a uniform sky gives an upward surface pi L
                let k = e_v.map_or(1.0, |e| e / std::f32::consts::PI);
                let l = self.light_color(p, "L", at)?.unwrap_or(Color::ONE) * scale * k;
                // a constant sky, sampled as a light: an environment of one colour
                let img = crate::image_io::Image {
                    width: 2,
                    height: 1,
                    pixels: vec![l.to_array(); 2],
                };
                self.b.background = Background::Environment(Arc::new(
                    crate::light::Environment::new(img, 1.0, 0.0),
                ));
                return Ok(());
            }
            "goniometric" | "projection" => {
                return Err(at.error(format!("LightSource {kind:?} is not supported yet")))
            }
            _ => return Err(at.error(format!("unknown light {kind:?}"))),
        };
        self.lights.push((spec, at.clone()));
        Ok(())
    }

    /// pbrt-v4's environment map (a square image in Clarberg's equal-area octahedral layout, seen
    /// through the light's transform `m`) resampled into raydiant's latitude-longitude layout,
    /// the transform baked in: each of raydiant's pixels looks up pbrt's image (bilinearly) in
    /// the direction it covers. An image of N x N pixels becomes 2N x N.
    fn environment_map(
        &mut self,
        path: &Path,
        m: DMat4,
        at: &Location,
    ) -> Result<crate::image_io::Image, Error> {
        self.b.input(path);
        let read = || -> Result<crate::image_io::Image, Error> {
            match crate::image_io::extension(path).as_deref() {
                Some("exr" | "hdr" | "pfm") => crate::image_io::read_linear_image(path),
                _ => crate::files::read_limited(path, crate::files::MAX_IMAGE_BYTES, "image")
                    .and_then(|b| crate::image_io::decode_8bit(&b, path, true)),
            }
        };
        let mut src = read().map_err(|e| at.error(format!("LightSource \"infinite\": {e}")))?;
        if let Some(w) = crate::image_io::clamp_radiance(&mut src, path)
            .map_err(|e| at.error(format!("LightSource \"infinite\": {e}")))?
        {
            self.b.warn(w);
        }
        // pbrt-v4's square equal-area octahedral map, or a latitude-longitude one of twice the
        // height's width (pbrt-v3's layout: u = phi / 2 pi around +z from +x, v = theta / pi
        // from +z)
        let equirect = src.width == 2 * src.height;
        if src.width != src.height && !equirect {
            return Err(at.error(format!(
                "LightSource \"infinite\": {} is {}x{}: an environment map is square (pbrt-v4's equal-area octahedral layout) or twice as wide as high (latitude-longitude)",
                path.display(),
                src.width,
                src.height
            )));
        }
        let n = src.height as usize;
        let inv = m.inverse();
        let (w, h) = (2 * n, n);
        let mut pixels = Vec::with_capacity(w * h);
        for y in 0..h {
            let theta = (y as f64 + 0.5) / h as f64 * std::f64::consts::PI;
            for x in 0..w {
                let phi = (x as f64 + 0.5) / w as f64 * 2.0 * std::f64::consts::PI;
                // raydiant's direction for this pixel (u around +y from -z toward +x, v from +y)
                let d = DVec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    -theta.sin() * phi.cos(),
                );
                let l = (inv * d.extend(0.0)).truncate().normalize_or_zero();
                let (u, v) = if equirect {
                    let phi = l.y.atan2(l.x).rem_euclid(2.0 * std::f64::consts::PI);
                    let theta = l.z.clamp(-1.0, 1.0).acos();
                    (
                        phi / (2.0 * std::f64::consts::PI),
                        theta / std::f64::consts::PI,
                    )
                } else {
                    equal_area_sphere_to_square(l)
                };
                let (sw, sh) = (src.width as f64, src.height as f64);
                pixels.push(bilinear(&src, u * sw - 0.5, v * sh - 0.5, equirect));
            }
        }
        Ok(crate::image_io::Image {
            width: w as u32,
            height: h as u32,
            pixels,
        })
    }

    /// A shape, placed now (or kept for its instance).
    fn shape(&mut self, kind: &str, p: &Params, at: &Location) -> Result<(), Error> {
        let alpha = match self.float_input(p, "alpha")? {
            None => None,
            Some(Input::Value(a)) if a.x >= 1.0 => None,
            // fully cut out: the shape is not there, for camera and shadow rays alike
            Some(Input::Value(a)) if a.x <= 0.0 => {
                p.mark_all_read();
                return Ok(());
            }
            Some(a) => Some(a),
        };
        let reverse = self.state.reverse_orientation;
        let emitting = self.state.area_light.is_some() && self.instance.is_none();
        // a textured sphere, disk or cylinder becomes a mesh with pbrt's (u, v): raydiant's
        // own shapes lay their surfaces out their own way
        let textured = matches!(alpha, Some(Input::Texture(_))) || {
            let spec = match &self.state.material {
                Mat::Named(n, _) => self.named_materials.get(n).map(|m| &m.0),
                Mat::Anonymous(_, s) => Some(&**s),
                Mat::Interface => None,
            };
            spec.is_some_and(|s| self.reads_uv(s, 0))
        };
        self.area = None;
        // the world-space scale of an analytic shape's transform, when it scales all axes alike
        let uniform = {
            let m = self.state.ctm.0[0];
            let c = [m.x_axis, m.y_axis, m.z_axis].map(|a| a.truncate().length());
            ((c[0] - c[1]).abs() < 1e-6 * c[0] && (c[0] - c[2]).abs() < 1e-6 * c[0])
                .then_some(c[0] as f32)
        };
        let geometry = match kind {
            "sphere" => {
                let r = positive(p, "radius", 1.0, at)?;
                let (zmin, zmax, phimax) = (
                    p.float("zmin", -r)?,
                    p.float("zmax", r)?,
                    p.float("phimax", 360.0)?,
                );
                if zmin > -r || zmax < r || phimax < 360.0 || textured {
                    let data = partial::sphere(
                        r as f64,
                        zmin as f64,
                        zmax as f64,
                        phi_max(phimax.min(360.0), p, at)?,
                    );
                    let data = self.outward(data, reverse);
                    Geometry::Mesh(self.mesh(data, false, at)?)
                } else {
                    self.analytic_orientation(reverse, emitting, at)?;
                    self.area = uniform.map(|s| 4.0 * std::f32::consts::PI * (r * s).powi(2));
                    Geometry::Shape(Shape::Sphere(Sphere::new(Vec3::ZERO, r)))
                }
            }
            "disk" => {
                let r = positive(p, "radius", 1.0, at)?;
                let h = p.float("height", 0.0)?;
                let ri = p.float("innerradius", 0.0)?;
                let phimax = p.float("phimax", 360.0)?;
                if phimax < 360.0 || textured {
                    let a = phi_max(phimax.min(360.0), p, at)?;
                    let data = partial::disk(r as f64, ri.max(0.0) as f64, h as f64, a);
                    let data = self.outward(data, reverse);
                    Geometry::Mesh(self.mesh(data, false, at)?)
                } else {
                    self.analytic_orientation(reverse, emitting, at)?;
                    self.area =
                        uniform.map(|s| std::f32::consts::PI * (r * r - ri * ri).max(0.0) * s * s);
                    Geometry::Shape(Shape::Disk(Disk::new(
                        Vec3::new(0.0, 0.0, h),
                        Vec3::Z,
                        r,
                        ri.max(0.0),
                    )))
                }
            }
            "cylinder" => {
                let r = positive(p, "radius", 1.0, at)?;
                let (z0, z1) = (p.float("zmin", -1.0)?, p.float("zmax", 1.0)?);
                let phimax = p.float("phimax", 360.0)?;
                if phimax < 360.0 || textured {
                    let a = phi_max(phimax.min(360.0), p, at)?;
                    let data = partial::cylinder(r as f64, z0.min(z1) as f64, z0.max(z1) as f64, a);
                    let data = self.outward(data, reverse);
                    Geometry::Mesh(self.mesh(data, false, at)?)
                } else {
                    self.analytic_orientation(reverse, emitting, at)?;
                    self.area =
                        uniform.map(|s| 2.0 * std::f32::consts::PI * r * (z1 - z0).abs() * s * s);
                    Geometry::Shape(Shape::Cylinder(Cylinder::new(
                        Vec3::new(0.0, 0.0, z0.min(z1)),
                        Vec3::new(0.0, 0.0, z0.max(z1)),
                        r,
                        false,
                    )))
                }
            }
            "trianglemesh" => {
                let data = self.triangle_mesh(p, at)?;
                Geometry::Mesh(self.mesh(data, reverse, at)?)
            }
            "bilinearmesh" => {
                let data = self.bilinear_mesh(p, at)?;
                Geometry::Mesh(self.mesh(data, reverse, at)?)
            }
            "loopsubdiv" => {
                let levels = p.int("levels", 3)?;
                if !(0..=8).contains(&levels) {
                    return Err(p
                        .at("levels")
                        .unwrap_or(at.clone())
                        .error(format!("loopsubdiv: levels {levels} must be 0 to 8")));
                }
                let (positions, indices) = self.positions_and_indices(p, at)?;
                let faces = indices.len() as u64 * 4u64.pow(levels as u32);
                if faces > MAX_SUBDIVIDED {
                    return Err(at.error(format!(
                        "loopsubdiv: {} triangles at {levels} levels make {faces}: at most {MAX_SUBDIVIDED}",
                        indices.len()
                    )));
                }
                let data = subdiv::loop_subdivide(&positions, &indices, levels as u32);
                Geometry::Mesh(self.mesh(data, reverse, at)?)
            }
            "plymesh" => {
                let Some(f) = p.string("filename")? else {
                    return Err(at.error("plymesh: needs \"string filename\""));
                };
                if p.has("displacement") {
                    p.ignore("displacement");
                    self.warn(at, "plymesh: displacement is not supported: ignored")?;
                }
                p.ignore("edgelength");
                let path = self.path(&f);
                let key = std::fs::canonicalize(&path).unwrap_or(path.clone());
                match self.plys.get(&(key.clone())).copied().filter(|_| !reverse) {
                    Some(id) => Geometry::Mesh(id),
                    None => {
                        let fat = p.at("filename").unwrap_or(at.clone());
                        self.b.input(&path);
                        let data = crate::scene::import::load_ply(&path)
                            .map_err(|e| fat.error(format!("plymesh: {e}")))?;
                        let id = self.mesh(data, reverse, &fat)?;
                        if !reverse {
                            self.plys.insert(key, id);
                        }
                        Geometry::Mesh(id)
                    }
                }
            }
            "curve" => {
                let data = self.curve(p, at)?;
                Geometry::Mesh(self.mesh(data, false, at)?)
            }
            "cone" | "paraboloid" | "hyperboloid" => {
                return Err(at.error(format!("shape {kind:?} is not supported yet")))
            }
            _ => return Err(at.error(format!("unknown shape {kind:?}"))),
        };
        let material = match &self.state.material {
            Mat::Interface => {
                if self.state.area_light.is_some() {
                    return Err(at.error("an area light on an interface (no surface)"));
                }
                return Ok(()); // only bounds a medium: not part of what raydiant draws
            }
            Mat::Named(n, nat) => {
                if !self.named_materials.contains_key(n) {
                    return Err(nat.error(format!("NamedMaterial: no material named {n:?}")));
                }
                MaterialRef::Name(n.clone(), nat.clone())
            }
            Mat::Anonymous(id, _) => MaterialRef::Id(*id),
        };
        let ctm = self.state.ctm;
        if let Some(name) = self.instance.as_ref().map(|i| i.0.clone()) {
            if self.state.area_light.is_some() {
                self.warn(at, format!("an area light in an object instance ({name:?}) is not supported: the shape does not glow"))?;
            }
            if let Some((_, shapes, _)) = &mut self.instance {
                shapes.push(Placed {
                    geometry,
                    material: Some(material),
                    ctm,
                    alpha,
                });
            }
            return Ok(());
        }
        match self.state.area_light.clone() {
            None => self.place(geometry, Some(material), ctm, at, None, alpha),
            Some(AreaLight {
                mut radiance,
                two_sided,
                power,
                at: lat,
            }) => {
                if let Some(phi) = power {
                    // radiance L over area A: power pi A L, from each side a two-sided light has
                    let Some(area) = self.area.filter(|a| *a > 0.0) else {
                        return Err(lat.error(
                            "\"power\" needs the shape's area: a mesh placed again, or a scaled sphere, disk or cylinder, has none known yet",
                        ));
                    };
                    let sides = if two_sided { 2.0 } else { 1.0 };
                    radiance *= phi / (std::f32::consts::PI * area * sides);
                }
                // the shape's own material, glowing
                let mut spec = match &self.state.material {
                    Mat::Named(n, _) => self.named_materials[n].0.clone(),
                    Mat::Anonymous(_, s) => (**s).clone(),
                    Mat::Interface => unreachable!("returned above"),
                };
                spec.emission = radiance;
                let glow = self.b.material(None, spec, &lat)?;
                self.place(
                    geometry,
                    Some(MaterialRef::Id(glow)),
                    ctm,
                    at,
                    Some((lat, two_sided)),
                    alpha,
                )
            }
        }
    }

    /// pbrt's sphere, disk and cylinder face out, or in under ReverseOrientation; raydiant's
    /// face out, which matters only for the side an area light emits from.
    fn analytic_orientation(
        &mut self,
        reverse: bool,
        emitting: bool,
        at: &Location,
    ) -> Result<(), Error> {
        if reverse && emitting {
            return Err(at.error(
                "ReverseOrientation on a sphere, disk or cylinder area light is not supported yet",
            ));
        }
        Ok(())
    }

    /// A `curve` as a tube mesh (`curves.rs`): its control points, basis, degree, widths and
    /// split depth; a flat or ribbon curve (which pbrt turns to face the ray, or orients by
    /// `N`) is rendered round, a warning.
    fn curve(&mut self, p: &Params, at: &Location) -> Result<MeshData, Error> {
        let Some(points) = p.triples("P", &["point3", "point"])? else {
            return Err(at.error("curve: needs \"point3 P\""));
        };
        let basis = p.string("basis")?.unwrap_or_else(|| "bezier".into());
        let bspline = match basis.as_str() {
            "bezier" => false,
            "bspline" => true,
            b => {
                return Err(p
                    .at("basis")
                    .unwrap_or(at.clone())
                    .error(format!("curve: unknown basis {b:?} (bezier or bspline)")))
            }
        };
        let degree = p.int("degree", 3)?;
        if degree != 2 && degree != 3 {
            return Err(p
                .at("degree")
                .unwrap_or(at.clone())
                .error(format!("curve: degree {degree} must be 2 or 3")));
        }
        let kind = p.string("type")?.unwrap_or_else(|| "flat".into());
        match kind.as_str() {
            "cylinder" => {}
            "flat" | "ribbon" => {
                p.ignore("N");
                self.warn(
                    at,
                    format!("curve type {kind:?} is rendered as a round tube of the curve's width"),
                )?;
            }
            k => {
                return Err(p.at("type").unwrap_or(at.clone()).error(format!(
                    "curve: unknown type {k:?} (flat, ribbon or cylinder)"
                )))
            }
        }
        let width = p.float("width", 1.0)?;
        let (w0, w1) = (p.float("width0", width)?, p.float("width1", width)?);
        if !(w0 >= 0.0 && w1 >= 0.0 && (w0 > 0.0 || w1 > 0.0)) {
            return Err(at.error(format!(
                "curve: widths {w0} and {w1} must not be negative, nor both 0"
            )));
        }
        let split = p.int("splitdepth", 3)?;
        if !(0..=10).contains(&split) {
            return Err(p
                .at("splitdepth")
                .unwrap_or(at.clone())
                .error(format!("curve: splitdepth {split} must be 0 to 10")));
        }
        let pts: Vec<DVec3> = points
            .iter()
            .map(|v| DVec3::from(v.map(f64::from)))
            .collect();
        let segs = curves::segments(&pts, degree as usize, bspline)
            .map_err(|e| p.at("P").unwrap_or(at.clone()).error(format!("curve: {e}")))?;
        let steps = 1usize << split;
        let triangles = segs.len() as u64 * steps as u64 * 2 * curves::SIDES as u64;
        if triangles > MAX_SUBDIVIDED {
            return Err(at.error(format!(
                "curve: {triangles} triangles for its tube: at most {MAX_SUBDIVIDED}"
            )));
        }
        Ok(curves::tube(&segs, steps, w0 as f64, w1 as f64))
    }

    /// Whether a material reads a texture (so that where on the surface a point is matters),
    /// itself or through the materials it is made of.
    fn reads_uv(&self, spec: &MaterialSpec, depth: u32) -> bool {
        let tex = |i: &Input| matches!(i, Input::Texture(_));
        if spec.color.as_ref().is_some_and(tex) || tex(&spec.roughness) || spec.normal_map.is_some()
        {
            return true;
        }
        let named = |r: &MaterialRef| match r {
            MaterialRef::Name(n, _) if depth < crate::material::MAX_NESTING => self
                .named_materials
                .get(n)
                .is_some_and(|m| self.reads_uv(&m.0, depth + 1)),
            _ => false,
        };
        match &spec.model {
            ModelSpec::DiffuseTransmission { transmittance } => tex(transmittance),
            ModelSpec::CoatedConductor { base_roughness, .. } => tex(base_roughness),
            ModelSpec::Blend { a, b, weight } => tex(weight) || named(a) || named(b),
            ModelSpec::TwoSided { front, back } => named(front) || named(back),
            _ => false,
        }
    }

    /// A partial quadric's mesh with its normals as pbrt's analytic shape has them: outward,
    /// turned by `ReverseOrientation` and by a transform that swaps handedness.
    fn outward(&self, mut data: MeshData, reverse: bool) -> MeshData {
        let m = self.state.ctm.0[0];
        let swaps = glam::DMat3::from_mat4(m).determinant() < 0.0;
        if reverse ^ swaps {
            for n in &mut data.normals {
                *n = n.map(|c| -c);
            }
        }
        data
    }

    /// An object, kept until the end of the file (`area`: it is an area light, given there).
    fn place(
        &mut self,
        geometry: Geometry,
        material: Option<MaterialRef>,
        ctm: Ctm,
        at: &Location,
        area: Option<Glow>,
        alpha: Option<Input>,
    ) -> Result<(), Error> {
        let mut spec = match geometry {
            Geometry::Shape(s) => ObjectSpec::new(s),
            Geometry::Mesh(m) => ObjectSpec::mesh(m),
        };
        spec.material = material;
        spec.alpha = alpha;
        let t0 = affine(ctm.0[0], at)?;
        spec.transform = (t0.m != glam::Affine3A::IDENTITY).then_some(t0);
        if ctm.moves() {
            spec.transform_end = Some(affine(ctm.0[1], at)?);
            if spec.transform.is_none() {
                spec.transform = Some(t0);
            }
        }
        self.objects.push((spec, at.clone(), area));
        Ok(())
    }

    fn positions_and_indices(&self, p: &Params, at: &Location) -> Result<Triangles, Error> {
        let Some(positions) = p.triples("P", &["point3", "point"])? else {
            return Err(at.error("needs \"point3 P\""));
        };
        let n = positions.len();
        let indices = match index_groups::<3>(p, at, n)? {
            Some(v) => v.iter().map(|c| c.map(|i| i as u32)).collect(),
            None if n == 3 => vec![[0, 1, 2]],
            None => return Err(at.error("needs \"integer indices\" (more than 3 vertices)")),
        };
        Ok((positions, indices))
    }

    fn triangle_mesh(&self, p: &Params, at: &Location) -> Result<MeshData, Error> {
        let (positions, indices) = self.positions_and_indices(p, at)?;
        let n = positions.len();
        let per_vertex = |name: &str, len: usize| -> Result<(), Error> {
            if len != n {
                return Err(p
                    .at(name)
                    .unwrap_or(at.clone())
                    .error(format!("{name}: {len} values for {n} vertices")));
            }
            Ok(())
        };
        let normals = match p.triples("N", &["normal", "normal3"])? {
            Some(v) => {
                per_vertex("N", v.len())?;
                v
            }
            None => Vec::new(),
        };
        let uvs = match p.pairs("uv")? {
            Some(v) => {
                per_vertex("uv", v.len())?;
                v
            }
            None => Vec::new(),
        };
        for k in ["S", "faceIndices"] {
            p.ignore(k);
        }
        Ok(MeshData {
            positions,
            indices,
            normals,
            uvs,
            ..MeshData::default()
        })
    }

    /// Bilinear patches, each cut into a grid of triangles fine enough that the flat pieces
    /// stay within a small fraction of the patch's size of the curved surface (a flat patch is
    /// two triangles).
    fn bilinear_mesh(&mut self, p: &Params, at: &Location) -> Result<MeshData, Error> {
        let Some(positions) = p.triples("P", &["point3", "point"])? else {
            return Err(at.error("bilinearmesh: needs \"point3 P\""));
        };
        let n = positions.len();
        let quads: Vec<[usize; 4]> = match index_groups::<4>(p, at, n)? {
            Some(v) => v,
            None if n == 4 => vec![[0, 1, 2, 3]],
            None => return Err(at.error("bilinearmesh: needs \"integer indices\"")),
        };
        let uv_in = p.pairs("uv")?;
        if let Some(u) = &uv_in {
            if u.len() != n {
                return Err(p
                    .at("uv")
                    .unwrap_or(at.clone())
                    .error(format!("uv: {} values for {n} vertices", u.len())));
            }
        }
        if p.has("N") {
            p.ignore("N");
            self.warn(at, "bilinearmesh: vertex normals are not supported: the patches are shaded by their own")?;
        }
        p.ignore("faceIndices");
        let mut out = MeshData::default();
        for q in quads {
            let [p00, p10, p01, p11] = q.map(|i| Vec3::from(positions[i]));
            // flat when the fourth corner is where the parallelogram puts it
            let off = (p11 - (p10 + p01 - p00)).length();
            let size = (p10 - p00).length().max((p01 - p00).length());
            let k = if off <= 1e-6 * size { 1 } else { 16 };
            let base = out.positions.len() as u32;
            for j in 0..=k {
                for i in 0..=k {
                    let (u, v) = (i as f32 / k as f32, j as f32 / k as f32);
                    let pt = p00.lerp(p10, u).lerp(p01.lerp(p11, u), v);
                    out.positions.push(pt.to_array());
                    if let Some(uv) = &uv_in {
                        let c = q.map(|i| Vec2::from(uv[i]));
                        out.uvs
                            .push(c[0].lerp(c[1], u).lerp(c[2].lerp(c[3], u), v).to_array());
                    } else {
                        out.uvs.push([u, v]);
                    }
                }
            }
            let idx = |i: u32, j: u32| base + j * (k + 1) + i;
            for j in 0..k {
                for i in 0..k {
                    out.indices
                        .push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                    out.indices
                        .push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
                }
            }
        }
        Ok(out)
    }

    /// A mesh to the builder, its triangles wound so that raydiant's geometric normal is
    /// pbrt-v4's: toward the vertex normals where the mesh has them, else by the winding,
    /// turned over by ReverseOrientation (a mirroring transform does not turn it: pbrt
    /// corrects for that).
    fn mesh(&mut self, mut data: MeshData, reverse: bool, at: &Location) -> Result<MeshId, Error> {
        if self
            .state
            .area_light
            .as_ref()
            .is_some_and(|a| a.power.is_some())
        {
            // the area in world space, for an area light's power
            let m = self.state.ctm.0[0];
            let w = |v: [f32; 3]| {
                (m * DVec4::new(v[0] as f64, v[1] as f64, v[2] as f64, 1.0)).truncate()
            };
            let area: f64 = data
                .indices
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| w(data.positions[i as usize]));
                    (b - a).cross(c - a).length() * 0.5
                })
                .sum();
            self.area = Some(area as f32);
        }
        let p = &data.positions;
        let n = &data.normals;
        for t in data.indices.iter_mut() {
            let [a, b, c] = t.map(|i| Vec3::from(p[i as usize]));
            let ng = (b - a).cross(c - a);
            let flip = if !n.is_empty() {
                let ns = t
                    .iter()
                    .fold(Vec3::ZERO, |s, &i| s + Vec3::from(n[i as usize]));
                ng.dot(ns) < 0.0
            } else {
                reverse
            };
            if flip {
                t.swap(1, 2);
            }
        }
        self.b.mesh(data, Vec::new(), at)
    }
}

/// Vertex positions and the triangles' indices.
type Triangles = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// Clarberg's equal-area mapping of the unit sphere onto the square `[0, 1]^2` (pbrt-v4's
/// `EqualAreaSphereToSquare`): the octahedron's faces unfolded, `+z` at the centre, `-z` at the
/// corners, areas kept.
fn equal_area_sphere_to_square(d: DVec3) -> (f64, f64) {
    let (x, y, z) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let (a, b) = (x.max(y), x.min(y));
    let b = if a == 0.0 { 0.0 } else { b / a };
    let mut phi = b.atan() * 2.0 / std::f64::consts::PI;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        (u, v) = (v, u);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    u = u.copysign(d.x);
    v = v.copysign(d.y);
    (0.5 * (u + 1.0), 0.5 * (v + 1.0))
}

/// The image at the continuous pixel position `(x, y)` (pixel centres at integers, row 0 at the
/// top), bilinearly, clamped at the edges.
/// The image at pixel coordinates `(x, y)` (pixel centres at `i + 0.5`), linear between the
/// four nearest; past the edges the nearest pixel, or around in `x` with `wrap_x` (a
/// latitude-longitude map's seam).
fn bilinear(img: &crate::image_io::Image, x: f64, y: f64, wrap_x: bool) -> [f32; 3] {
    let (w, h) = (img.width as i64, img.height as i64);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
    let col = |i: i64| {
        if wrap_x {
            i.rem_euclid(w)
        } else {
            i.clamp(0, w - 1)
        }
    };
    let at = |i: i64, j: i64| img.pixels[(j.clamp(0, h - 1) * w + col(i)) as usize];
    let (i, j) = (x0 as i64, y0 as i64);
    let (p00, p10, p01, p11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
    [0, 1, 2].map(|k| {
        let top = p00[k] * (1.0 - fx) + p10[k] * fx;
        let bottom = p01[k] * (1.0 - fx) + p11[k] * fx;
        top * (1.0 - fy) + bottom * fy
    })
}

/// `"integer indices"` in groups of `K` (triangles, bilinear patches), each below `n`, the
/// vertex count; `None` when the shape gives none.
fn index_groups<const K: usize>(
    p: &Params,
    at: &Location,
    n: usize,
) -> Result<Option<Vec<[usize; K]>>, Error> {
    let Some(v) = p.ints("indices")? else {
        return Ok(None);
    };
    let pat = p.at("indices").unwrap_or(at.clone());
    if v.len() % K != 0 {
        return Err(pat.error(format!("indices: {} is not a multiple of {K}", v.len())));
    }
    if let Some(bad) = v.iter().find(|&&i| i < 0 || i as usize >= n) {
        return Err(pat.error(format!("indices: {bad} is out of range for {n} vertices")));
    }
    Ok(Some(
        v.chunks(K)
            .map(|c| std::array::from_fn(|k| c[k] as usize))
            .collect(),
    ))
}

/// pbrt's `phimax` in degrees as radians: above 0 (pbrt clamps larger ones to a turn, and its
/// callers read a turn as the whole shape).
fn phi_max(degrees: f32, p: &Params, at: &Location) -> Result<f64, Error> {
    if !(degrees > 0.0) {
        return Err(p.at("phimax").unwrap_or(at.clone()).error(format!(
            "phimax {degrees} must be above 0 (and is at most 360)"
        )));
    }
    Ok((degrees as f64).to_radians())
}

/// A positive `float`, or `default`.
fn positive(p: &Params, name: &str, default: f32, at: &Location) -> Result<f32, Error> {
    let v = p.float(name, default)?;
    if !(v > 0.0) {
        return Err(p
            .at(name)
            .unwrap_or(at.clone())
            .error(format!("{name} {v} must be positive")));
    }
    Ok(v)
}

/// A sample count from the file, in raydiant's range.
fn count(n: i64, at: &Location, what: &str) -> Result<u32, Error> {
    if n < 1 || n > crate::render::MAX_SPP as i64 {
        return Err(at.error(format!(
            "{what} {n}: raydiant renders 1 to {} samples per pixel",
            crate::render::MAX_SPP
        )));
    }
    Ok(n as u32)
}

/// A spectrum's pairs must go up in wavelength.
fn check_pairs(v: &[(f32, f32)], at: &Location) -> Result<(), Error> {
    if v.windows(2).any(|w| !(w[0].0 < w[1].0)) {
        return Err(at.error("spectrum: the wavelengths must increase"));
    }
    Ok(())
}

/// pbrt's 4x4 as raydiant's affine transform (a projective one is refused).
fn affine(m: DMat4, at: &Location) -> Result<Transform, Error> {
    let r = m.row(3);
    if (r - DVec4::new(0.0, 0.0, 0.0, 1.0)).abs().max_element() > 1e-9 {
        return Err(at.error(format!(
            "the transform is projective (its last row is {:?}): not supported for shapes",
            r.to_array()
        )));
    }
    // composed onto the identity, as the scene file composes its steps (so that a converted
    // scene's transforms are these, to the sign of every zero)
    let a = glam::Affine3A::from_mat4(m.as_mat4()) * glam::Affine3A::IDENTITY;
    Transform::new(a)
        .ok_or_else(|| at.error("the transform cannot be inverted (it flattens the shape)"))
}
