//! glTF 2.0 models: Khronos sample models (in `tests/data/gltf`) and small models written here
//! (JSON with data-URI buffers) whose pictures have known answers: a texture the right way up, a
//! texture transform's and a sampler's effect, a mirror's colour, a dielectric's reflectance from
//! its index, cut-outs, lights in glTF's photometric units; bad input at its JSON pointer.

use base64::Engine;
use raydiant::math::{Color, Ray, Vec3};
use raydiant::scene::gltf::{parse_gltf, GltfOptions};
use raydiant::scene::Scene;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/gltf")
        .join(name)
}

/// A glTF document being written: its JSON and one binary buffer (a data URI when written).
struct Model {
    json: Value,
    bin: Vec<u8>,
}

impl Model {
    /// An empty scene with an orthographic camera at z = 5 looking down -z at the square
    /// [-1, 1]^2 (so a 32 x 32 image shows the unit quad edge to edge).
    fn new() -> Model {
        let mut m = Model {
            json: json!({
                "asset": {"version": "2.0"},
                "scene": 0,
                "scenes": [{"nodes": []}],
                "nodes": [],
                "meshes": [],
                "materials": [],
                "accessors": [],
                "bufferViews": [],
                "buffers": [],
                "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 100.0}}],
            }),
            bin: Vec::new(),
        };
        m.node(json!({"camera": 0, "translation": [0.0, 0.0, 5.0]}));
        m
    }

    fn push(&mut self, key: &str, v: Value) -> usize {
        let a = self.json[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    /// A node in the scene.
    fn node(&mut self, n: Value) -> usize {
        let i = self.push("nodes", n);
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(i));
        i
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push(
            "bufferViews",
            json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}),
        )
    }

    /// An accessor of floats, `kind` "VEC2", "VEC3" or "VEC4".
    fn floats(&mut self, v: &[f32], kind: &str) -> usize {
        let n = match kind {
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => 1,
        };
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let mut a =
            json!({"bufferView": view, "componentType": 5126, "count": v.len() / n, "type": kind});
        if kind == "VEC3" {
            let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
            for p in v.chunks(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.push("accessors", a)
    }

    fn indices(&mut self, idx: &[u16]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5123, "count": idx.len(), "type": "SCALAR"}),
        )
    }

    /// The square [-1, 1]^2 at z = 0 facing +z, glTF's uv (0, 0) at its top left; more
    /// attributes by name.
    fn quad(&mut self, material: Option<usize>, extra: &[(&str, Vec<f32>, &str)]) -> usize {
        let p = self.floats(
            &[-1., 1., 0., 1., 1., 0., 1., -1., 0., -1., -1., 0.],
            "VEC3",
        );
        let n = self.floats(&[0., 0., 1., 0., 0., 1., 0., 0., 1., 0., 0., 1.], "VEC3");
        let uv = self.floats(&[0., 0., 1., 0., 1., 1., 0., 1.], "VEC2");
        let i = self.indices(&[0, 3, 2, 0, 2, 1]);
        let mut attrs = json!({"POSITION": p, "NORMAL": n, "TEXCOORD_0": uv});
        for (name, v, kind) in extra {
            attrs[*name] = json!(self.floats(v, kind));
        }
        let mut prim = json!({"attributes": attrs, "indices": i});
        if let Some(m) = material {
            prim["material"] = json!(m);
        }
        self.push("meshes", json!({"primitives": [prim]}))
    }

    /// A PNG image (RGBA, 8 bits) as a data URI, and a texture of it with `sampler`.
    fn texture(&mut self, w: u32, h: u32, rgba: &[u8], sampler: Value) -> usize {
        let mut png = Vec::new();
        image::write_buffer_with_format(
            &mut std::io::Cursor::new(&mut png),
            rgba,
            w,
            h,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .unwrap();
        let uri = format!(
            "data:image/png;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&png)
        );
        let img = self.push("images", json!({"uri": uri}));
        let s = self.push("samplers", sampler);
        self.push("textures", json!({"source": img, "sampler": s}))
    }

    fn text(&self) -> String {
        let mut j = self.json.clone();
        if !self.bin.is_empty() {
            let uri = format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&self.bin)
            );
            j["buffers"] = json!([{"uri": uri, "byteLength": self.bin.len()}]);
        }
        serde_json::to_string_pretty(&j).unwrap()
    }

    fn scene(&self, options: &GltfOptions) -> Result<Scene, raydiant::Error> {
        parse_gltf(self.text().as_bytes(), Path::new("m.gltf"), options)?.build()
    }
}

impl Model {
    fn ensure(&mut self, key: &str) {
        if self.json.get(key).is_none() {
            self.json[key] = json!([]);
        }
    }
}

/// A 2 x 2 texture: red top left, green top right, blue bottom left, white bottom right.
const QUADRANTS: [u8; 16] = [
    255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255,
];

/// Renders at 32 x 32, `spp` samples, with the path tracer.
fn render(s: &mut Scene, spp: u32) -> raydiant::Image {
    let set = s.settings_mut();
    (set.width, set.height, set.spp) = (32, 32, spp);
    raydiant::render(s, &raydiant::RenderOptions::default(), None)
        .unwrap()
        .image
}

fn px(img: &raydiant::Image, x: u32, y: u32) -> Color {
    Color::from(img.get(x, y))
}

fn close(a: Color, b: Color, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// An emissive quad of texture 0 (black, a mirror metal that reflects nothing head-on), in
/// the dark: each pixel is the texture's colour where the pixel looks.
fn emissive_quad(sampler: Value, texture_info: Value) -> Model {
    let mut m = Model::new();
    for k in ["images", "samplers", "textures"] {
        m.ensure(k);
    }
    m.texture(2, 2, &QUADRANTS, sampler);
    let mat = m.push(
        "materials",
        json!({
            "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 1, "roughnessFactor": 0},
            "emissiveFactor": [1, 1, 1],
            "emissiveTexture": texture_info,
        }),
    );
    let mesh = m.quad(Some(mat), &[]);
    m.node(json!({"mesh": mesh}));
    m
}

fn dark() -> GltfOptions {
    GltfOptions {
        sky: Some(Color::ZERO),
        ..GltfOptions::default()
    }
}

const NEAREST: fn() -> Value = || json!({"magFilter": 9728, "minFilter": 9728});

#[test]
fn a_texture_is_the_right_way_up() {
    let m = emissive_quad(NEAREST(), json!({"index": 0}));
    let img = render(&mut m.scene(&dark()).unwrap(), 1);
    let (r, g, b, w) = (
        Color::new(1.0, 0.0, 0.0),
        Color::new(0.0, 1.0, 0.0),
        Color::new(0.0, 0.0, 1.0),
        Color::ONE,
    );
    assert!(
        close(px(&img, 8, 8), r, 1e-4),
        "top left {}",
        px(&img, 8, 8)
    );
    assert!(
        close(px(&img, 24, 8), g, 1e-4),
        "top right {}",
        px(&img, 24, 8)
    );
    assert!(
        close(px(&img, 8, 24), b, 1e-4),
        "bottom left {}",
        px(&img, 8, 24)
    );
    assert!(
        close(px(&img, 24, 24), w, 1e-4),
        "bottom right {}",
        px(&img, 24, 24)
    );
}

#[test]
fn texture_transforms_move_rotate_and_scale_the_lookup() {
    // offset half a texture along u: the top left shows the top right
    let m = emissive_quad(
        NEAREST(),
        json!({"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0]}}}),
    );
    let img = render(&mut m.scene(&dark()).unwrap(), 1);
    assert!(close(px(&img, 8, 8), Color::new(0.0, 1.0, 0.0), 1e-4));
    assert!(close(px(&img, 24, 8), Color::new(1.0, 0.0, 0.0), 1e-4));
    // a quarter turn and an offset of (0, 1): (u, v) looks up (v, 1 - u)
    let m = emissive_quad(
        NEAREST(),
        json!({"index": 0, "extensions": {"KHR_texture_transform": {"rotation": std::f32::consts::FRAC_PI_2, "offset": [0.0, 1.0]}}}),
    );
    let img = render(&mut m.scene(&dark()).unwrap(), 1);
    // top left (0.25, 0.25) -> (0.25, 0.75): blue; top right (0.75, 0.25) -> (0.25, 0.25): red
    assert!(
        close(px(&img, 8, 8), Color::new(0.0, 0.0, 1.0), 1e-4),
        "{}",
        px(&img, 8, 8)
    );
    assert!(
        close(px(&img, 24, 8), Color::new(1.0, 0.0, 0.0), 1e-4),
        "{}",
        px(&img, 24, 8)
    );
}

#[test]
fn sampler_wrap_modes_repeat_clamp_and_mirror() {
    // uv scaled by 2: column 20 (u = 0.64 -> 1.28) and column 28 (u = 0.89 -> 1.78), top row
    let scaled =
        json!({"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2.0, 2.0]}}});
    let top = |wrap: u32| {
        let m = emissive_quad(
            json!({"magFilter": 9728, "wrapS": wrap, "wrapT": 33071}),
            scaled.clone(),
        );
        let img = render(&mut m.scene(&dark()).unwrap(), 1);
        (px(&img, 20, 2), px(&img, 28, 2))
    };
    let (red, green) = (Color::new(1.0, 0.0, 0.0), Color::new(0.0, 1.0, 0.0));
    let (a, b) = top(10497); // repeat: 1.28 -> 0.28 (red), 1.78 -> 0.78 (green)
    assert!(
        close(a, red, 1e-4) && close(b, green, 1e-4),
        "repeat {a} {b}"
    );
    let (a, b) = top(33071); // clamp: the right column goes on
    assert!(
        close(a, green, 1e-4) && close(b, green, 1e-4),
        "clamp {a} {b}"
    );
    let (a, b) = top(33648); // mirror: 1.28 -> 0.72 (green), 1.78 -> 0.22 (red)
    assert!(
        close(a, green, 1e-4) && close(b, red, 1e-4),
        "mirror {a} {b}"
    );
}

#[test]
fn a_smooth_metal_mirrors_the_sky_in_its_base_colour() {
    // head on, Schlick's Fresnel of a metal is its base colour; the white sky is 1: the pixel is
    // the base colour. Metalness from the texture's blue, roughness from its green (a texture
    // read from the wrong channels gives a rough metal, or a dielectric)
    let mut m = Model::new();
    for k in ["images", "samplers", "textures"] {
        m.ensure(k);
    }
    let t = m.texture(1, 1, &[255, 0, 255, 255], json!({}));
    let base = [0.9, 0.5, 0.2];
    let mat = m.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [base[0], base[1], base[2], 1.0], "metallicFactor": 1.0, "roughnessFactor": 1.0, "metallicRoughnessTexture": {"index": t}}}),
    );
    let mesh = m.quad(Some(mat), &[]);
    m.node(json!({"mesh": mesh}));
    let white = GltfOptions {
        sky: Some(Color::ONE),
        ..GltfOptions::default()
    };
    let img = render(&mut m.scene(&white).unwrap(), 4);
    let want = Color::from(base);
    for (x, y) in [(3, 3), (16, 16), (28, 20)] {
        assert!(close(px(&img, x, y), want, 1e-4), "{}", px(&img, x, y));
    }
    // and multiplied by the vertex colours
    let mut m2 = Model::new();
    let mat = m2.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [base[0], base[1], base[2], 1.0], "roughnessFactor": 0.0}}),
    );
    let vc = [1.0, 0.5, 0.25, 1.0].repeat(4);
    let mesh = m2.quad(Some(mat), &[("COLOR_0", vc, "VEC4")]);
    m2.node(json!({"mesh": mesh}));
    let img = render(&mut m2.scene(&white).unwrap(), 4);
    let want = Color::new(0.9, 0.25, 0.05);
    assert!(close(px(&img, 16, 16), want, 1e-4), "{}", px(&img, 16, 16));
}

#[test]
fn a_dielectric_reflects_its_index_and_specular_extension() {
    // a smooth black dielectric head on reflects F0 = ((n - 1) / (n + 1))^2 of the white sky,
    // times KHR_materials_specular's weight and colour
    let case = |ext: Value| {
        let mut m = Model::new();
        let mat = m.push(
            "materials",
            json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": 0.0}, "extensions": ext}),
        );
        let mesh = m.quad(Some(mat), &[]);
        m.node(json!({"mesh": mesh}));
        let white = GltfOptions {
            sky: Some(Color::ONE),
            ..GltfOptions::default()
        };
        px(&render(&mut m.scene(&white).unwrap(), 16), 16, 16)
    };
    let f0 = |n: f32| ((n - 1.0) / (n + 1.0)).powi(2);
    let c = case(json!({}));
    assert!(
        close(c, Color::splat(f0(1.5)), 1e-4),
        "default ior 1.5: {c}"
    );
    let c = case(json!({"KHR_materials_ior": {"ior": 1.8}}));
    assert!(close(c, Color::splat(f0(1.8)), 1e-4), "ior 1.8: {c}");
    let c = case(
        json!({"KHR_materials_ior": {"ior": 1.8}, "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.5, 0.0]}}),
    );
    assert!(
        close(c, Color::new(1.0, 0.5, 0.0) * f0(1.8) * 0.5, 1e-4),
        "specular: {c}"
    );
}

#[test]
fn alpha_modes_cut_out_and_blend() {
    // a black mirror metal (nothing reflected head on) over a white sky: what shows is the sky
    // through the holes
    let case = |mode: &str, alpha: f32, cutoff: Option<f32>| {
        let mut m = Model::new();
        let mut mat = json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, alpha], "roughnessFactor": 0.0}, "alphaMode": mode});
        if let Some(c) = cutoff {
            mat["alphaCutoff"] = json!(c);
        }
        let mat = m.push("materials", mat);
        let mesh = m.quad(Some(mat), &[]);
        m.node(json!({"mesh": mesh}));
        let white = GltfOptions {
            sky: Some(Color::ONE),
            ..GltfOptions::default()
        };
        render(&mut m.scene(&white).unwrap(), 64).mean()[0]
    };
    assert!(case("OPAQUE", 0.3, None) < 1e-4);
    assert!(
        (case("MASK", 0.3, None) - 1.0).abs() < 1e-4,
        "below the cutoff 0.5: a hole"
    );
    assert!(
        case("MASK", 0.3, Some(0.25)) < 1e-4,
        "above the cutoff 0.25: solid"
    );
    let blend = case("BLEND", 0.3, None);
    assert!((blend - 0.7).abs() < 0.02, "70% of rays pass: {blend}");
}

#[test]
fn punctual_lights_are_in_candela_and_lux() {
    let mut m = Model::new();
    m.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    m.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "point", "color": [1.0, 0.5, 0.25], "intensity": 683.0},
        {"type": "spot", "intensity": 1366.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
        {"type": "directional", "intensity": 341.5},
    ]}});
    m.node(json!({"translation": [1.0, 2.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    // the spot and the sun turned to look along -y: a quarter turn about x
    let q = [-(0.5f32.sqrt()), 0.0, 0.0, 0.5f32.sqrt()];
    m.node(json!({"translation": [0.0, 4.0, 0.0], "rotation": q, "extensions": {"KHR_lights_punctual": {"light": 1}}}));
    m.node(json!({"rotation": q, "extensions": {"KHR_lights_punctual": {"light": 2}}}));
    let s = m.scene(&GltfOptions::default()).unwrap();
    let lights = s.lights();
    assert_eq!(lights.len(), 3);
    match &lights[0] {
        raydiant::light::Light::Point {
            position,
            intensity,
            ..
        } => {
            assert!((*position - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5);
            assert!(
                close(*intensity, Color::new(1.0, 0.5, 0.25), 1e-5),
                "{intensity}"
            );
        }
        l => panic!("{l:?}"),
    }
    match &lights[1] {
        raydiant::light::Light::Spot {
            axis,
            intensity,
            cos_outer,
            cos_inner,
            ..
        } => {
            assert!((*axis - Vec3::NEG_Y).length() < 1e-4, "{axis}");
            assert!(close(*intensity, Color::splat(2.0), 1e-5));
            assert!((cos_outer - 0.5f32.cos()).abs() < 1e-4, "{cos_outer}");
            assert!((cos_inner - 0.2f32.cos()).abs() < 1e-4, "{cos_inner}");
        }
        l => panic!("{l:?}"),
    }
    match &lights[2] {
        raydiant::light::Light::Directional { to_light, radiance } => {
            assert!((*to_light - Vec3::Y).length() < 1e-4, "{to_light}");
            assert!(close(*radiance, Color::splat(0.5), 1e-5));
        }
        l => panic!("{l:?}"),
    }
    // with lights, no sky is added
    assert!(matches!(
        s.background(),
        raydiant::scene::Background::Color(c) if *c == Color::ZERO
    ));
}

#[test]
fn sample_models_load_with_their_features() {
    let load = |name: &str, o: &GltfOptions| {
        raydiant::scene::gltf::load_gltf(&data(name), o).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let d = GltfOptions::default();
    // the binary and the .gltf with an external .bin are the same box
    let (a, b) = (load("Box.glb", &d), load("Box/Box.gltf", &d));
    assert_eq!(a.objects().len(), 1);
    assert_eq!(a.objects()[0].bounds(), b.objects()[0].bounds());
    assert!(b.inputs().iter().any(|p| p.ends_with("Box0.bin")));
    // the sparse accessor lifts three vertices to y = 4
    let s = load("SimpleSparseAccessor/SimpleSparseAccessor.gltf", &d);
    let bb = s.objects()[0].bounds();
    assert!((bb.max.y - 4.0).abs() < 1e-4, "{bb:?}");
    // instancing: one object per instance
    let s = load("SimpleInstancing.glb", &d);
    assert!(s.objects().len() > 100, "{}", s.objects().len());
    // points and lines are skipped with a warning; triangles 6, a strip of 6 indices 4, a fan
    // of 8 indices 6
    let s = load("MeshPrimitiveModes/MeshPrimitiveModes.gltf", &d);
    assert_eq!(s.warnings().len(), 4, "{:?}", s.warnings());
    let tris: usize = s
        .objects()
        .iter()
        .map(|o| match &o.shape {
            raydiant::shape::Shape::Mesh(m) => m.triangle_count(),
            _ => 0,
        })
        .collect::<Vec<_>>()
        .iter()
        .sum();
    assert_eq!(tris, 16);
    // the strip's and the fan's triangles all face the way the first does
    for o in s.objects() {
        if let raydiant::shape::Shape::Mesh(m) = &o.shape {
            let normals: Vec<Vec3> = m
                .triangles()
                .map(|[a, b, c]| (b - a).cross(c - a).normalize())
                .collect();
            assert!(
                normals.iter().all(|n| n.dot(normals[0]) > 0.99),
                "{normals:?}"
            );
        }
    }
    // the perspective camera: yfov 0.7 at aspect 1; the orthographic by index
    let s = load("Cameras/Cameras.gltf", &d);
    let c = s.camera();
    assert!(
        (c.fov_degrees - 0.7f32.to_degrees()).abs() < 1e-3,
        "{}",
        c.fov_degrees
    );
    assert!((c.position - Vec3::new(0.5, 0.5, 3.0)).length() < 1e-5);
    assert_eq!((s.settings().width, s.settings().height), (640, 640));
    let o = GltfOptions {
        camera: Some("1".into()),
        ..GltfOptions::default()
    };
    let c = load("Cameras/Cameras.gltf", &o).camera().clone();
    assert_eq!(
        c.projection,
        raydiant::camera::Projection::Orthographic { half_width: 1.0 }
    );
}

#[test]
fn morph_targets_and_skins_pose_the_mesh() {
    // a target that lifts every vertex 2 along z, at weight 0.25
    let mut m = Model::new();
    let mesh = m.quad(None, &[]);
    let dz = m.floats(&[0., 0., 2.].repeat(4), "VEC3");
    m.json["meshes"][mesh]["primitives"][0]["targets"] = json!([{"POSITION": dz}]);
    m.json["meshes"][mesh]["weights"] = json!([0.25]);
    m.node(json!({"mesh": mesh}));
    let s = m.scene(&GltfOptions::default()).unwrap();
    let bb = s.objects()[0].bounds();
    assert!(
        (bb.min.z - 0.5).abs() < 1e-4 && (bb.max.z - 0.5).abs() < 1e-4,
        "{bb:?}"
    );
    // a node's weights win over the mesh's
    let n = m.json["nodes"].as_array().unwrap().len() - 1;
    m.json["nodes"][n]["weights"] = json!([1.0]);
    let bb = m.scene(&GltfOptions::default()).unwrap().objects()[0].bounds();
    assert!((bb.max.z - 2.0).abs() < 1e-4, "{bb:?}");

    // a skin of one joint moved 3 along y: every vertex follows it, the mesh node's own
    // transform (a move along x) left out
    let mut m = Model::new();
    let joints: Vec<f32> = vec![0.0; 16];
    let weights = [1.0, 0.0, 0.0, 0.0].repeat(4);
    let mesh = m.quad(None, &[("WEIGHTS_0", weights, "VEC4")]);
    // JOINTS_0 as unsigned bytes
    let jbytes: Vec<u8> = joints.iter().map(|_| 0u8).collect();
    let view = m.view(&jbytes);
    let ja = m.push(
        "accessors",
        json!({"bufferView": view, "componentType": 5121, "count": 4, "type": "VEC4"}),
    );
    m.json["meshes"][mesh]["primitives"][0]["attributes"]["JOINTS_0"] = json!(ja);
    let joint = m.node(json!({"translation": [0.0, 3.0, 0.0]}));
    m.ensure("skins");
    m.push("skins", json!({"joints": [joint]}));
    m.node(json!({"mesh": mesh, "skin": 0, "translation": [10.0, 0.0, 0.0]}));
    let bb = m.scene(&GltfOptions::default()).unwrap().objects()[0].bounds();
    assert!(
        (bb.min.y - 2.0).abs() < 1e-4 && (bb.max.y - 4.0).abs() < 1e-4,
        "{bb:?}"
    );
    assert!((bb.min.x + 1.0).abs() < 1e-4, "{bb:?}");
}

#[test]
fn mirrored_uv_turn_the_bitangent_over() {
    // the quad with u running right to left: dp/dv keeps its way, dp/du turns
    let mut m = Model::new();
    let mesh = m.quad(None, &[]);
    m.node(json!({"mesh": mesh}));
    let sign = |m: &Model| {
        let s = m.scene(&GltfOptions::default()).unwrap();
        let h = s
            .intersect(
                &Ray::new(Vec3::new(0.1, 0.2, 5.0), Vec3::NEG_Z),
                f32::INFINITY,
            )
            .unwrap();
        h.bitangent_sign
    };
    assert_eq!(sign(&m), 1.0);
    let mut mirrored = Model::new();
    let mesh = mirrored.quad(None, &[]);
    let uv = mirrored.floats(&[1., 0., 0., 0., 0., 1., 1., 1.], "VEC2");
    mirrored.json["meshes"][mesh]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(uv);
    mirrored.node(json!({"mesh": mesh}));
    assert_eq!(sign(&mirrored), -1.0);
    // a tangent's w says it outright; a mirroring node turns it over again
    let mut t = Model::new();
    let mesh = t.quad(None, &[("TANGENT", [1., 0., 0., -1.].repeat(4), "VEC4")]);
    t.node(json!({"mesh": mesh}));
    assert_eq!(sign(&t), -1.0);
    let n = t.json["nodes"].as_array().unwrap().len() - 1;
    t.json["nodes"][n]["scale"] = json!([-1.0, 1.0, 1.0]);
    assert_eq!(sign(&t), 1.0);
}

#[test]
fn a_model_without_camera_or_light_is_framed_and_lit() {
    let mut m = Model::new();
    // no camera node: drop the first node
    m.json["nodes"][0] = json!({});
    let mesh = m.quad(None, &[]);
    m.node(json!({"mesh": mesh, "translation": [10.0, 0.0, 0.0]}));
    let mut s = m.scene(&GltfOptions::default()).unwrap();
    // the default camera looks at the model's centre
    let c = s.camera().clone();
    let to = (Vec3::new(10.0, 0.0, 0.0) - c.position).normalize();
    assert!(to.dot(c.forward) > 0.9999, "{:?}", c.forward);
    assert!(matches!(
        s.background(),
        raydiant::scene::Background::Environment(_)
    ));
    // and the quad fills the middle of the picture, lit
    let img = render(&mut s, 4);
    assert!(
        px(&img, 16, 16).min_element() > 0.05,
        "{}",
        px(&img, 16, 16)
    );
}

/// `s` rendered at 48 x 48, 4 spp, on `threads` threads.
fn render_on(s: &mut Scene, threads: usize) -> raydiant::Image {
    let set = s.settings_mut();
    (set.width, set.height, set.spp) = (48, 48, 4);
    let options = raydiant::RenderOptions {
        threads: Some(threads),
        ..Default::default()
    };
    raydiant::render(s, &options, None).unwrap().image
}

#[test]
fn renders_the_same_bytes_on_one_and_two_threads_and_after_convert() {
    let model = data("TextureCoordinateTest.glb");
    let mut s = raydiant::scene::gltf::load_gltf(&model, &GltfOptions::default()).unwrap();
    let one = render_on(&mut s, 1);
    assert_eq!(one, render_on(&mut s, 2));
    // the TOML that convert writes (the embedded images beside it) renders the same picture
    let dir = std::env::temp_dir().join(format!("raydiant-gltf-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let keep = GltfOptions {
        keep_mesh_data: true,
        ..GltfOptions::default()
    };
    let b = raydiant::scene::gltf::gltf_builder(&model, &keep).unwrap();
    let toml = dir.join("tct.toml");
    let written = b.write_toml(&toml).unwrap();
    assert!(
        written
            .iter()
            .any(|f| f.extension().is_some_and(|e| e == "png")),
        "the embedded image is written beside the scene: {written:?}"
    );
    let conv = render_on(&mut raydiant::scene::load_scene(&toml).unwrap(), 2);
    assert_eq!(conv, one);
    // and every feature: the second uv set, vertex colours and tangents go into the PLY files,
    // the mask and channel textures into the TOML
    let model = data("features.gltf");
    let b = raydiant::scene::gltf::gltf_builder(&model, &keep).unwrap();
    let toml = dir.join("features.toml");
    b.write_toml(&toml).unwrap();
    let mut s = raydiant::scene::gltf::load_gltf(&model, &GltfOptions::default()).unwrap();
    let conv = render_on(&mut raydiant::scene::load_scene(&toml).unwrap(), 2);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(conv, render_on(&mut s, 2));
}

#[test]
fn a_volume_absorbs_by_beers_law() {
    // a closed cube of side 2, clear glass of index 1 (nothing reflected, nothing bent) with
    // attenuationColor 0.5 at attenuationDistance 1: a ray straight through keeps 0.5^2 of the
    // white sky behind it
    let mut m = Model::new();
    let p: Vec<f32> = (0..8)
        .flat_map(|k| {
            [
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            ]
        })
        .collect();
    let pos = m.floats(&p, "VEC3");
    let faces: [[u16; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let idx: Vec<u16> = faces
        .iter()
        .flat_map(|f| [f[0], f[1], f[2], f[0], f[2], f[3]])
        .collect();
    let i = m.indices(&idx);
    let mat = m.push(
        "materials",
        json!({"pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
               "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0},
                              "KHR_materials_ior": {"ior": 1.0},
                              "KHR_materials_volume": {"thicknessFactor": 2.0, "attenuationColor": [0.5, 0.5, 0.5], "attenuationDistance": 1.0}}}),
    );
    let mesh = m.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": pos}, "indices": i, "material": mat}]}),
    );
    m.node(json!({"mesh": mesh}));
    let white = GltfOptions {
        sky: Some(Color::ONE),
        ..GltfOptions::default()
    };
    let img = render(&mut m.scene(&white).unwrap(), 8);
    let c = px(&img, 16, 16);
    assert!(close(c, Color::splat(0.25), 1e-3), "{c}");
    // without the volume's absorption the sky comes through whole
    m.json["materials"][0]["extensions"]["KHR_materials_volume"]["attenuationDistance"] =
        json!(1e30);
    let c = px(&render(&mut m.scene(&white).unwrap(), 8), 16, 16);
    assert!(close(c, Color::ONE, 1e-3), "{c}");
}

#[test]
fn every_feature_at_once_renders_finite_with_every_integrator() {
    // features.gltf: lights of the three kinds, a texture transform, a sampler's modes, a mask
    // and a blend, clear coat, specular, transmission in a volume, a skin, a morph target,
    // instances, strips, fans and lines, a mirroring node (bidirectional path tracing takes no
    // directional light yet, so it is not among them)
    let mut s =
        raydiant::scene::gltf::load_gltf(&data("features.gltf"), &GltfOptions::default()).unwrap();
    assert_eq!((s.objects().len(), s.lights().len()), (8, 3));
    assert_eq!(s.settings().height, 427, "the camera's aspect ratio 1.5");
    for k in [
        raydiant::scene::IntegratorKind::Whitted,
        raydiant::scene::IntegratorKind::Path,
        raydiant::scene::IntegratorKind::Light,
        raydiant::scene::IntegratorKind::Sppm,
    ] {
        s.settings_mut().integrator = k;
        s.settings_mut().photons = 2000;
        let img = render(&mut s, 2);
        assert!(
            img.pixels
                .iter()
                .flatten()
                .all(|v| v.is_finite() && *v >= 0.0),
            "{k:?}"
        );
        assert!(img.mean().iter().sum::<f64>() > 0.0, "{k:?}: something lit");
    }
}

/// The error a model gives, as text.
fn error(m: &str) -> String {
    parse_gltf(m.as_bytes(), Path::new("m.gltf"), &GltfOptions::default())
        .and_then(|b| b.build())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_else(|| "no error".into())
}

#[test]
fn bad_models_are_errors_at_their_json_pointer() {
    let good = {
        let mut m = Model::new();
        let mesh = m.quad(None, &[]);
        m.node(json!({"mesh": mesh}));
        m
    };
    let with = |f: &dyn Fn(&mut Value)| {
        let mut j: Value = serde_json::from_str(&good.text()).unwrap();
        f(&mut j);
        error(&j.to_string())
    };
    let cases: Vec<(String, &str)> = vec![
        (error("{\"asset\": {\"version\": \"2.0\"},"), "m.gltf:1:"),
        (
            with(&|j| j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])),
            "m.gltf#/extensionsRequired/0: the model requires KHR_draco_mesh_compression",
        ),
        (
            with(&|j| j["asset"]["version"] = json!("1.0")),
            "m.gltf#/asset/version: glTF version \"1.0\"",
        ),
        (
            with(&|j| j["nodes"][1]["mesh"] = json!(7)),
            "m.gltf#/nodes/1/mesh: an index out of range",
        ),
        (
            with(&|j| j["accessors"][0]["count"] = json!(400)),
            "m.gltf#/accessors/0: 400 elements of 12 bytes",
        ),
        (
            with(&|j| j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2)),
            "m.gltf#/meshes/0/primitives/0/attributes/NORMAL: accessor 2 holds Vec2 F32",
        ),
        (
            with(&|j| j["buffers"][0]["uri"] = json!("missing.bin")),
            "m.gltf#/buffers/0: buffer: ",
        ),
        (
            with(&|j| j["buffers"][0]["byteLength"] = json!(100000)),
            "m.gltf#/buffers/0: the buffer holds",
        ),
        (
            with(&|j| j["nodes"][1]["children"] = json!([1])),
            "m.gltf#/nodes/1: the node is its own ancestor",
        ),
        (
            with(&|j| {
                j["cameras"][0] =
                    json!({"type": "perspective", "perspective": {"yfov": 0.0, "znear": 0.1}})
            }),
            "m.gltf#/cameras/0/perspective/yfov: yfov 0",
        ),
        (
            with(&|j| j["cameras"][0]["type"] = json!("perspective")),
            "m.gltf#/cameras/0: the camera's type names a projection it does not give",
        ),
        (
            with(&|j| j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)),
            "m.gltf#/meshes/0/primitives/0/attributes/POSITION: accessor 99 is past the",
        ),
        (
            with(&|j| {
                j["materials"] = json!([{"pbrMetallicRoughness": {"metallicFactor": 2.0}}]);
                j["meshes"][0]["primitives"][0]["material"] = json!(0);
            }),
            "m.gltf#/materials/0: metallicFactor 2",
        ),
    ];
    for (got, want) in &cases {
        assert!(got.contains(want), "{got:?} should contain {want:?}");
    }
    // an index past the vertices (a mesh of indices 0..3 given 9)
    let mut m = Model::new();
    let mesh = m.quad(None, &[]);
    let bad = m.indices(&[0, 1, 9]);
    m.json["meshes"][mesh]["primitives"][0]["indices"] = json!(bad);
    m.node(json!({"mesh": mesh}));
    let e = error(&m.text());
    assert!(
        e.contains("m.gltf#/meshes/0/primitives/0/indices: index 9 is past the 4 vertices"),
        "{e}"
    );
    // a truncated .glb
    let glb = std::fs::read(data("Box.glb")).unwrap();
    let e = parse_gltf(
        &glb[..glb.len() / 2],
        Path::new("b.glb"),
        &GltfOptions::default(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.starts_with("b.glb: not a readable binary glTF"), "{e}");
}

#[test]
fn inputs_the_fuzzer_found_are_errors_or_scenes_never_panics() {
    // tests/data/gltf/fuzz: each file once made the reader panic (kept as found)
    let dir = data("fuzz");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        if let Ok(b) = parse_gltf(&bytes, &path, &GltfOptions::default()) {
            if let Ok(mut s) = b.build() {
                let img = render(&mut s, 1);
                assert!(img
                    .pixels
                    .iter()
                    .flatten()
                    .all(|v| v.is_finite() && *v >= 0.0));
            }
        }
        n += 1;
    }
    assert!(n >= 1);
}
