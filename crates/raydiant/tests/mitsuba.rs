//! Mitsuba 3's XML scenes: Bitterli's Cornell box against its reference, the parameters, the
//! transforms and BSDFs as Mitsuba defines them, and what is not read yet at its line.

mod common;

use raydiant::math::{Color, Vec3};
use raydiant::scene::mitsuba::parse_mitsuba;
use std::path::Path;

fn scene(xml: &str, params: &[(&str, &str)]) -> Result<raydiant::Scene, raydiant::Error> {
    let p: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    parse_mitsuba(xml, Path::new("s.xml"), &p)?.build()
}

/// A scene around `body`: a camera at z = 5 looking down -z.
fn wrap(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
<sensor type="perspective"><float name="fov" value="40"/>
<transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
<film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="16"/></film>
</sensor>
{body}
</scene>"#
    )
}

#[test]
fn bitterlis_cornell_box_renders_as_its_reference() {
    let path = common::root().join("crates/raydiant/tests/data/mitsuba/cornell-box.xml");
    let xml = std::fs::read_to_string(&path).unwrap();
    let s = scene(&xml, &[("resx", "32"), ("resy", "32"), ("spp", "256")]).unwrap();
    let set = s.settings();
    assert_eq!((set.width, set.height, set.spp), (32, 32, 256));
    // Mitsuba's max_depth 65 counts vertices: 64 of raydiant's bounces
    assert_eq!(set.max_depth, 64);
    assert_eq!(s.lights().len(), 1);
    assert!((s.camera().fov_degrees - 19.5).abs() < 1e-4);
    let img = common::render_image(&s);
    common::assert_means_within(&img, &common::cornell_reference(), 0.03);
    // the red wall on the left, the green one on the right
    let side = |x0: u32, x1: u32| {
        let mut c = Color::ZERO;
        for y in 8..24 {
            for x in x0..x1 {
                c += Color::from(img.get(x, y));
            }
        }
        c
    };
    let (left, right) = (side(0, 3), side(29, 32));
    assert!(
        left.x > 2.0 * left.y && right.y > 2.0 * right.x,
        "{left} {right}"
    );
}

#[test]
fn parameters_default_and_are_overridden() {
    let xml = wrap(
        r#"<default name="r" value="0.5"/><shape type="sphere"><float name="radius" value="$r"/></shape>"#,
    );
    let r = |s: &raydiant::Scene| s.objects()[0].bounds().max.x;
    assert!((r(&scene(&xml, &[]).unwrap()) - 0.5).abs() < 1e-5);
    assert!((r(&scene(&xml, &[("r", "2")]).unwrap()) - 2.0).abs() < 1e-5);
    let e = scene(
        &wrap(r#"<shape type="sphere"><float name="radius" value="$nope"/></shape>"#),
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("s.xml:6:") && e.contains("$nope"), "{e}");
}

#[test]
fn transforms_apply_in_the_order_written() {
    // scale by 2, then move by 3 along x: the unit sphere spans x 1..5 (the other way: 4..8)
    let xml = wrap(
        r#"<shape type="sphere"><transform name="to_world"><scale value="2"/><translate x="3"/></transform></shape>"#,
    );
    let b = scene(&xml, &[]).unwrap().objects()[0].bounds();
    assert!(
        (b.min.x - 1.0).abs() < 1e-4 && (b.max.x - 5.0).abs() < 1e-4,
        "{b:?}"
    );
    // a rectangle turned 90 degrees about y faces +x; a matrix by rows moves it along y
    let xml = wrap(
        r#"<shape type="rectangle"><transform name="to_world"><rotate y="1" angle="90"/><matrix value="1 0 0 0 0 1 0 7 0 0 1 0 0 0 0 1"/></transform></shape>"#,
    );
    let b = scene(&xml, &[]).unwrap().objects()[0].bounds();
    assert!(
        b.max.x - b.min.x < 1e-3 && (b.min.y - 6.0).abs() < 1e-4,
        "{b:?}"
    );
}

#[test]
fn bsdfs_and_emitters_are_mitsubas() {
    let xml = wrap(
        r#"<bsdf type="conductor" id="gold"><string name="material" value="Au"/></bsdf>
<bsdf type="dielectric" id="water"><string name="int_ior" value="water"/></bsdf>
<bsdf type="roughconductor" id="rough"><string name="distribution" value="ggx"/><float name="alpha" value="0.09"/></bsdf>
<shape type="sphere"><ref id="gold"/></shape>
<shape type="sphere"><ref id="water"/></shape>
<shape type="sphere"><ref id="rough"/></shape>
<shape type="sphere"/>
<shape type="rectangle"><emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
<emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="4"/></emitter>"#,
    );
    let s = scene(&xml, &[]).unwrap();
    let ms = s.materials();
    let top = |i: usize| &ms[s.objects()[i].material as usize];
    // a one-sided BSDF is its front over a black back (raydiant's opaque models shade both
    // sides)
    let m = |i: usize| match top(i).model {
        raydiant::material::Model::TwoSided { front, back } => {
            assert_eq!(ms[back as usize].model, raydiant::material::Model::Diffuse);
            assert_eq!(
                ms[back as usize].color.eval(raydiant::math::Vec2::ZERO),
                Color::ZERO
            );
            &ms[front as usize]
        }
        _ => top(i),
    };
    assert!(matches!(
        top(0).model,
        raydiant::material::Model::TwoSided { .. }
    ));
    assert!(matches!(
        m(0).model,
        raydiant::material::Model::Conductor(_)
    ));
    // water over air
    assert!((m(1).ior - 1.333 / 1.000277).abs() < 1e-4, "{}", m(1).ior);
    // alpha 0.09 is roughness 0.3
    assert!((m(2).roughness.eval(raydiant::math::Vec2::ZERO).x - 0.3).abs() < 1e-5);
    // no BSDF: Mitsuba's diffuse of 0.5
    assert_eq!(m(3).model, raydiant::material::Model::Diffuse);
    assert_eq!(
        m(3).color.eval(raydiant::math::Vec2::ZERO),
        Color::splat(0.5)
    );
    // the area emitter glows (one-sided) and is a light, its own BSDF black; the point light
    // too
    assert_eq!(m(4).emission, Color::new(1.0, 2.0, 3.0));
    assert_eq!(m(4).color.eval(raydiant::math::Vec2::ZERO), Color::ZERO);
    assert_eq!(s.lights().len(), 2);
    match &s.lights()[1] {
        raydiant::light::Light::Point {
            position,
            intensity,
            ..
        } => {
            assert_eq!(*position, Vec3::new(1.0, 2.0, 3.0));
            assert_eq!(*intensity, Color::splat(4.0));
        }
        l => panic!("{l:?}"),
    }
}

#[test]
fn fov_axis_turns_into_the_horizontal_field() {
    // 32 x 16 pixels: 40 degrees along y are 2 atan(2 tan 20) along x
    let xml = wrap("").replace(
        r#"<float name="fov" value="40"/>"#,
        r#"<float name="fov" value="40"/><string name="fov_axis" value="y"/>"#,
    );
    let s = scene(&xml, &[]).unwrap();
    let want = 2.0 * (2.0 * 20f32.to_radians().tan()).atan().to_degrees();
    assert!((s.camera().fov_degrees - want).abs() < 1e-3);
}

#[test]
fn what_is_not_read_is_an_error_at_its_line() {
    let cases = [
        (
            wrap(r#"<shape type="hair"/>"#),
            "s.xml:6:1: the shape \"hair\" is not read yet",
        ),
        (
            wrap(r#"<bsdf type="principledthin"/>"#),
            "s.xml:6:1: the BSDF \"principledthin\" is not read yet",
        ),
        (
            wrap(
                r#"<bsdf type="principled"><float name="eta" value="1.3"/><float name="specular" value="0.5"/></bsdf>"#,
            ),
            "s.xml:6:25: principled: give eta or specular, not both",
        ),
        (
            wrap(
                r#"<bsdf type="roughconductor"><string name="distribution" value="phong"/></bsdf>"#,
            ),
            "s.xml:6:29: distribution \"phong\": beckmann or ggx",
        ),
        (
            wrap(r#"<bsdf type="roughconductor"><float name="alpha_u" value="0.1"/></bsdf>"#),
            "alpha_u and alpha_v come together",
        ),
        (
            wrap(r#"<bsdf type="conductor"><string name="material" value="Unobtainium"/></bsdf>"#),
            "no conductor named \"Unobtainium\" (Mitsuba's are a-C, Ag, Al",
        ),
        (
            wrap(
                r#"<bsdf type="diffuse"><texture type="bitmap" name="reflectance"/></bsdf>"#,
            ),
            "bitmap: no filename",
        ),
        (
            wrap(r#"<shape type="sphere"><ref id="nothing"/></shape>"#),
            "no BSDF with id \"nothing\"",
        ),
        (
            wrap(r#"<medium type="homogeneous"/>"#),
            "s.xml:6:1: <medium> is not read yet",
        ),
        (
            wrap(r#"<bsdf type="diffuse"><float name="roughness" value="0.5"/></bsdf>"#),
            "s.xml:6:22: <bsdf type=\"diffuse\">: the parameter \"roughness\" is not read yet (it reads reflectance)",
        ),
        (
            wrap(
                r#"<emitter type="envmap"><string name="filename" value="sky.exr"/><transform name="to_world"><scale value="2"/></transform></emitter>"#,
            ),
            "s.xml:6:65: envmap: to_world must be a rotation",
        ),
        (
            wrap(r#"<emitter type="envmap"><string name="filename" value="missing.exr"/></emitter>"#),
            "s.xml:6:24: environment: ",
        ),
        (
            wrap(r#"<emitter type="envmap"/>"#),
            "s.xml:6:1: envmap: no filename",
        ),
        ("<scene version=\"3.0.0\"><shape".to_string(), "s.xml:1:"),
        (
            "<scene><shape/></scene>".to_string(),
            "the <scene> has no version",
        ),
        (
            wrap(r#"<integrator type="path"><integer name="max_depth" value="1"/></integrator>"#),
            "max_depth 1: raydiant renders 2 (direct light)",
        ),
        (
            r#"<scene version="3.0.0"><sensor type="perspective">
<float name="near_clip" value="5"/><float name="far_clip" value="2"/></sensor></scene>"#
                .to_string(),
            "s.xml:2:36: sensor: near_clip 5 and far_clip 2: need 0 <= near_clip < far_clip",
        ),
    ];
    for (xml, want) in &cases {
        let e = scene(xml, &[])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains(want), "{e:?} should contain {want:?}");
    }
}

#[test]
fn every_suite_scene_converts_to_toml_that_renders_the_same_bytes() {
    let suite = common::root().join("crates/raydiant/tests/data/mitsuba/suite");
    let dir = std::env::temp_dir().join(format!("raydiant-mitsuba-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let params = [
        ("res".to_string(), "8".to_string()),
        ("spp".to_string(), "2".to_string()),
    ];
    let mut names: Vec<_> = std::fs::read_dir(&suite)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    names.sort();
    assert!(names.len() >= 20, "{names:?}");
    let rgb8 = |s: &raydiant::Scene| common::render_rgb8(s, 2, 8);
    for xml in &names {
        let stem = xml.file_stem().unwrap().to_string_lossy().into_owned();
        let direct = raydiant::scene::mitsuba::mitsuba_builder(xml, &params)
            .and_then(|b| b.build())
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        let b = raydiant::scene::mitsuba::mitsuba_builder_keeping_meshes(xml, &params).unwrap();
        let toml = dir.join(&stem).join(format!("{stem}.toml"));
        std::fs::create_dir_all(toml.parent().unwrap()).unwrap();
        b.write_toml(&toml).unwrap();
        let conv = raydiant::scene::load_scene(&toml).unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert_eq!(
            rgb8(&conv),
            rgb8(&direct),
            "{stem}: the converted scene renders otherwise"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_cornell_box_from_its_xml_matches_the_toml_in_mean_and_noise() {
    // the same box written both ways, the same sampler: the means within 0.5% and the noise
    // (RMSE between two seeds) within 15%
    let xml = common::root().join("crates/raydiant/tests/data/mitsuba/cornell-box.xml");
    let params: Vec<(String, String)> = [("resx", "32"), ("resy", "32"), ("spp", "64")]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let from_xml = |seed: u64| {
        let mut s = raydiant::scene::mitsuba::load_mitsuba(&xml, &params).unwrap();
        s.settings_mut().sampler = raydiant::sampler::SamplerKind::Sobol;
        s.settings_mut().seed = seed;
        common::render_image(&s)
    };
    let from_toml = |seed: u64| {
        let mut s = common::scene_at("cornell-box.toml", 32, 32, 64);
        assert_eq!(s.settings().sampler, raydiant::sampler::SamplerKind::Sobol);
        s.settings_mut().seed = seed;
        common::render_image(&s)
    };
    let mean = |a: &raydiant::Image, b: &raydiant::Image| {
        let mut m = [0.0f64; 3];
        for p in a.pixels.iter().chain(&b.pixels) {
            for k in 0..3 {
                m[k] += f64::from(p[k]);
            }
        }
        m
    };
    let noise = |a: &raydiant::Image, b: &raydiant::Image| {
        let s: f64 = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .flat_map(|(p, q)| (0..3).map(move |k| f64::from((p[k] - q[k]).abs().min(5.0)).powi(2)))
            .sum();
        (s / (3 * a.pixels.len()) as f64).sqrt()
    };
    let (x1, x2, t1, t2) = (from_xml(1), from_xml(2), from_toml(1), from_toml(2));
    let (mx, mt) = (mean(&x1, &x2), mean(&t1, &t2));
    for k in 0..3 {
        assert!(
            (mx[k] / mt[k] - 1.0).abs() < 0.005,
            "channel {k}: {} {}",
            mx[k],
            mt[k]
        );
    }
    let (nx, nt) = (noise(&x1, &x2), noise(&t1, &t2));
    assert!((nx / nt - 1.0).abs() < 0.15, "noise {nx} against {nt}");
}

#[test]
fn includes_spectra_and_hidden_emitters() {
    let dir = std::env::temp_dir().join(format!("raydiant-mitsuba-include-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    // the included file's default is the including file's to override, and its relative paths
    // are its own folder's
    std::fs::write(
        dir.join("parts/ball.xml"),
        r#"<scene version="3.0.0"><default name="r" value="0.25"/>
<shape type="sphere"><float name="radius" value="$r"/></shape>
<include filename="more.xml"/></scene>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("parts/more.xml"),
        r#"<scene version="3.0.0"><shape type="cube"/></scene>"#,
    )
    .unwrap();
    let main = dir.join("main.xml");
    std::fs::write(
        &main,
        wrap(r#"<default name="r" value="0.5"/><include filename="parts/ball.xml"/>"#),
    )
    .unwrap();
    let s = raydiant::scene::mitsuba::load_mitsuba(&main, &[]).unwrap();
    assert_eq!(s.objects().len(), 2);
    assert!((s.objects()[0].bounds().max.x - 0.5).abs() < 1e-4);
    // a file that includes itself stops, with the chain's place
    std::fs::write(
        dir.join("loop.xml"),
        r#"<scene version="3.0.0"><include filename="loop.xml"/></scene>"#,
    )
    .unwrap();
    let e = raydiant::scene::mitsuba::load_mitsuba(&dir.join("loop.xml"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("loop.xml:1:") && e.contains("includes deep"),
        "{e}"
    );
    std::fs::write(&main, wrap(r#"<include filename="nowhere.xml"/>"#)).unwrap();
    let e = raydiant::scene::mitsuba::load_mitsuba(&main, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("main.xml:6:1") && e.contains("nowhere.xml"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();

    // a flat spectrum of pairs is that grey; a black body is a light of luminance 1, times its
    // scale; hide_emitters reaches the settings
    let s = scene(
        &wrap(
            r#"<integrator type="path"><boolean name="hide_emitters" value="true"/></integrator>
<shape type="sphere"><bsdf type="twosided"><bsdf type="diffuse"><spectrum name="reflectance" value="400:0.3, 700:0.3"/></bsdf></bsdf></shape>
<shape type="rectangle"><emitter type="area"><spectrum type="blackbody" name="radiance"><float name="temperature" value="6500"/><float name="scale" value="2"/></spectrum></emitter></shape>"#,
        ),
        &[],
    )
    .unwrap();
    assert!(s.settings().hide_emitters);
    let grey = s.materials()[s.objects()[0].material as usize]
        .color
        .eval(raydiant::math::Vec2::ZERO);
    // (within what the matching functions hold outside 400..700 nm, where the pairs end)
    assert!(
        (grey - Color::splat(0.3)).abs().max_element() < 3e-3,
        "{grey}"
    );
    let e = s.materials()[s.objects()[1].material as usize].emission;
    let luminance = 0.2126 * e.x + 0.7152 * e.y + 0.0722 * e.z;
    assert!((luminance - 2.0).abs() < 0.02, "{e} {luminance}");
    // 6500 K is nearly white
    assert!(e.max_element() / e.min_element() < 1.2, "{e}");
    let bad = scene(
        &wrap(r#"<shape type="sphere"><bsdf type="diffuse"><spectrum name="reflectance" value="500:0.3, 400:0.2"/></bsdf></shape>"#),
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(bad.contains("increasing wavelength"), "{bad}");
}

#[test]
fn path_adds_a_folder_files_are_looked_for_in() {
    let dir = std::env::temp_dir().join(format!("raydiant-mitsuba-path-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(
        common::root().join("crates/raydiant/tests/data/mitsuba/suite/ball.obj"),
        dir.join("meshes/ball.obj"),
    )
    .unwrap();
    let load = |body: &str| {
        let main = dir.join("s.xml");
        std::fs::write(&main, wrap(body)).unwrap();
        raydiant::scene::mitsuba::load_mitsuba(&main, &[]).map_err(|e| e.to_string())
    };
    let obj = r#"<shape type="obj"><string name="filename" value="ball.obj"/></shape>"#;
    let s = load(&format!(r#"<path value="meshes"/>{obj}"#)).unwrap();
    assert_eq!(s.objects().len(), 1);
    assert!(s.inputs().iter().any(|p| p.ends_with("meshes/ball.obj")));
    // without it, the file is looked for beside the scene, and is not there
    let e = load(obj).unwrap_err();
    assert!(e.contains("ball.obj"), "{e}");
    let e = load(r#"<path value="nowhere"/>"#).unwrap_err();
    assert!(e.contains("s.xml:6:1") && e.contains("not a folder"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_spectrum_file_is_read_as_its_pairs_are() {
    let dir = std::env::temp_dir().join(format!("raydiant-mitsuba-spd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pairs = "400:0.1, 450:0.3, 500:0.8, 550:0.6, 600:0.2, 650:0.4, 700:0.9";
    let file = pairs
        .split(", ")
        .map(|p| p.replace(':', "  "))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("r.spd"), format!("# a reflectance\n{file}\n\n")).unwrap();
    std::fs::write(dir.join("bad.spd"), "400 0.1\n500 x\n").unwrap();
    let colour = |body: &str| -> Result<Color, String> {
        let main = dir.join("s.xml");
        std::fs::write(
            &main,
            wrap(&format!(
                r#"<shape type="sphere"><bsdf type="twosided"><bsdf type="diffuse">{body}</bsdf></bsdf></shape>"#
            )),
        )
        .unwrap();
        let s = raydiant::scene::mitsuba::load_mitsuba(&main, &[]).map_err(|e| e.to_string())?;
        Ok(s.materials()[s.objects()[0].material as usize]
            .color
            .eval(raydiant::math::Vec2::ZERO))
    };
    let inline = colour(&format!(
        r#"<spectrum name="reflectance" value="{pairs}"/>"#
    ))
    .unwrap();
    let read = colour(r#"<spectrum name="reflectance" filename="r.spd"/>"#).unwrap();
    assert_eq!(read, inline);
    assert!(
        inline.y > inline.x.min(inline.z),
        "{inline}: the 500-550 nm hump is green"
    );
    let e = colour(r#"<spectrum name="reflectance" filename="bad.spd"/>"#).unwrap_err();
    assert!(
        e.contains("s.xml:6:") && e.contains("bad.spd:2: \"500 x\""),
        "{e}"
    );
    let e = colour(r#"<spectrum name="reflectance" filename="none.spd"/>"#).unwrap_err();
    assert!(e.contains("s.xml:6:") && e.contains("none.spd"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn serialized_meshes_are_read_and_bad_ones_refused() {
    let good = common::root().join("crates/raydiant/tests/data/mitsuba/suite/meshes.serialized");
    let (ball, faces) = raydiant::scene::serialized::load_serialized(&good, 0).unwrap();
    assert_eq!(
        (ball.positions.len(), ball.indices.len(), faces),
        (66, 128, false)
    );
    assert!(ball.normals.is_empty());
    let (tile, _) = raydiant::scene::serialized::load_serialized(&good, 1).unwrap();
    assert_eq!((tile.positions.len(), tile.indices.len()), (49, 72));
    assert_eq!(tile.normals.len(), 49);
    let bytes = std::fs::read(&good).unwrap();
    let dir = std::env::temp_dir().join(format!("raydiant-serialized-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = |name: &str, data: &[u8], index: u32| {
        let p = dir.join(name);
        std::fs::write(&p, data).unwrap();
        raydiant::scene::serialized::load_serialized(&p, index)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = bad("index.serialized", &bytes, 2);
    assert!(e.contains("shape_index 2: the file holds 2 meshes"), "{e}");
    let mut wrong = bytes.clone();
    wrong[0] = 0;
    let e = bad("magic.serialized", &wrong, 0);
    assert!(e.contains("not a serialized mesh's 0x041c"), "{e}");
    // cut in the middle of the first mesh's stream, its table kept
    let mut cut = bytes[..200].to_vec();
    cut.extend_from_slice(&bytes[bytes.len() - 20..]);
    let e = bad("cut.serialized", &cut, 0);
    assert!(e.contains("mesh 0"), "{e}");
    let e = bad("short.serialized", &bytes[..5], 0);
    assert!(e.contains("too short"), "{e}");
    // found by fuzz/ (serialized target): a mesh offset near 2^64, past which offset + 4
    // overflowed
    let found =
        common::root().join("crates/raydiant/tests/data/mitsuba/fuzz/offset-overflow.serialized");
    for index in 0..4 {
        assert!(raydiant::scene::serialized::load_serialized(&found, index).is_err());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn reconstruction_filters_are_mitsubas() {
    let with = |rfilter: &str| {
        let xml = wrap("").replace(
            r#"<integer name="height" value="16"/>"#,
            &format!(r#"<integer name="height" value="16"/>{rfilter}"#),
        );
        scene(&xml, &[]).unwrap().settings().filter.clone()
    };
    use raydiant::film::Filter;
    // no rfilter: Mitsuba's default Gaussian of deviation 0.5, cut at 4 deviations
    assert_eq!(
        with(""),
        Filter::Gaussian {
            radius: 2.0,
            sigma: 0.5
        }
    );
    assert_eq!(
        with(r#"<rfilter type="lanczos"><integer name="lobes" value="2"/></rfilter>"#),
        Filter::Lanczos {
            radius: 2.0,
            tau: 2.0
        }
    );
    assert!(matches!(
        with(r#"<rfilter type="mitchell"/>"#),
        Filter::Mitchell { radius, .. } if radius == 2.0
    ));
}
