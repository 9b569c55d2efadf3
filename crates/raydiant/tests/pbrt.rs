//! The pbrt-v4 importer: Bitterli's Cornell box and Veach's MIS scene against Tungsten's
//! reference renders, and the format itself on small files of known meaning (transforms, the
//! camera, materials, lights, instancing, includes, gzip) and on bad ones (each error names the
//! file, line and column).

mod common;

use raydiant::math::{Ray, Vec3};
use raydiant::scene::pbrt::{load_pbrt, parse_pbrt, PbrtOptions};
use raydiant::shape::Shape;
use raydiant::{RenderOptions, Scene};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    common::root().join("crates/raydiant/tests/data").join(name)
}

/// A scene from pbrt text, with a camera and world around `world`.
fn world(world: &str) -> Result<Scene, raydiant::Error> {
    let src = format!(
        "LookAt 0 0 -5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" [ 40 ]\nFilm \"rgb\" \"integer xresolution\" [ 40 ] \"integer yresolution\" [ 20 ]\nWorldBegin\n{world}"
    );
    parse_pbrt(&src, Path::new("t.pbrt"), PbrtOptions::default())
}

fn err(src: &str) -> String {
    world(src).expect_err("an error").to_string()
}

#[test]
fn cornell_box_matches_tungsten() {
    // Bitterli's pbrt-v4 Cornell box at 32x32 against Tungsten's reference box-filtered to
    // 32x32: each channel's mean within 1% (the TOML version of the scene meets 2% in path.rs)
    let mut s = load_pbrt(&data("pbrt/cornell-box.pbrt"), PbrtOptions::default()).unwrap();
    let set = s.settings_mut();
    (set.width, set.height, set.spp) = (32, 32, 256);
    set.filter = raydiant::film::Filter::Box { radius: 0.5 };
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = raydiant::image_io::read_exr(&data("cornell-32.exr")).unwrap();
    let (a, b) = (img.mean(), reference.mean());
    for k in 0..3 {
        assert!(
            (a[k] / b[k] - 1.0).abs() < 0.01,
            "channel {k}: mean {} vs {}",
            a[k],
            b[k]
        );
    }
}

#[test]
fn veach_mis_walls_match_tungsten_with_direct_lighting() {
    // Tungsten's reference of Veach's scene is direct lighting only, and its plates reflect
    // about 0.3 of copper's Fresnel (an albedo the pbrt-v4 file does not carry: docs/pbrt.md).
    // The diffuse floor and wall, lit by the three spheres, are compared: at maxdepth 1 within
    // 2% of the reference (at 160x90, 64 spp). The lights and the plates are left out by where
    // each pixel's centre ray lands.
    let path = data("pbrt/veach-mis.pbrt");
    let text = std::fs::read_to_string(&path).unwrap();
    let direct = text.replace("\"integer maxdepth\" [ 3 ]", "\"integer maxdepth\" [ 1 ]");
    assert_ne!(text, direct);
    let mut s = parse_pbrt(&direct, &path, PbrtOptions::default()).unwrap();
    let set = s.settings_mut();
    (set.width, set.height, set.spp) = (160, 90, 64);
    set.filter = raydiant::film::Filter::Box { radius: 0.5 };
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = raydiant::image_io::read_exr(&data("pbrt/veach-mis-160x90.exr")).unwrap();
    let diffuse = |x: u32, y: u32| {
        // every corner of the pixel sees a diffuse surface
        [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
            .iter()
            .all(|(dx, dy)| {
                let r = s.camera().ray(160, 90, x as f32 + dx, y as f32 + dy);
                s.intersect(&r, f32::INFINITY).is_some_and(|h| {
                    matches!(
                        s.materials()[h.material as usize].model,
                        raydiant::material::Model::Diffuse
                    ) && s.materials()[h.material as usize].emission == raydiant::math::Color::ZERO
                })
            })
    };
    let (mut a, mut b, mut n) = ([0.0f64; 3], [0.0f64; 3], 0);
    for y in 0..90 {
        for x in 0..160 {
            if diffuse(x, y) {
                let (p, q) = (img.get(x, y), reference.get(x, y));
                for k in 0..3 {
                    a[k] += p[k] as f64;
                    b[k] += q[k] as f64;
                }
                n += 1;
            }
        }
    }
    assert!(n > 8000, "most of the image is wall and floor: {n}");
    for k in 0..3 {
        assert!(
            (a[k] / b[k] - 1.0).abs() < 0.02,
            "channel {k}: {} vs {}",
            a[k] / n as f64,
            b[k] / n as f64
        );
    }
}

#[test]
fn transforms_compose_as_pbrt_composes_them() {
    // Translate then Scale: the sphere of radius 1 is scaled first, then moved (CTM = T S)
    let s =
        world("Translate 1 2 3\nScale 2 2 2\nShape \"sphere\" \"float radius\" [ 1 ]\n").unwrap();
    let b = s.objects()[0].bounds();
    assert!((b.min - Vec3::new(-1.0, 0.0, 1.0)).length() < 1e-4, "{b:?}");
    assert!((b.max - Vec3::new(3.0, 4.0, 5.0)).length() < 1e-4, "{b:?}");
    // Transform's sixteen numbers go column by column; AttributeEnd restores the CTM;
    // Rotate turns counter-clockwise about its axis (x to y about z)
    let s = world(
        "AttributeBegin\nTransform [ 1 0 0 0  0 1 0 0  0 0 1 0  5 0 0 1 ]\nShape \"sphere\"\nAttributeEnd\nRotate 90 0 0 1\nTranslate 3 0 0\nShape \"sphere\" \"float radius\" [ 0.5 ]\n",
    )
    .unwrap();
    let c = |i: usize| {
        let b = s.objects()[i].bounds();
        (b.min + b.max) * 0.5
    };
    assert!((c(0) - Vec3::new(5.0, 0.0, 0.0)).length() < 1e-4);
    assert!(
        (c(1) - Vec3::new(0.0, 3.0, 0.0)).length() < 1e-4,
        "{:?}",
        c(1)
    );
    // CoordinateSystem and CoordSysTransform
    let s = world("Translate 0 7 0\nCoordinateSystem \"up\"\nIdentity\nCoordSysTransform \"up\"\nShape \"sphere\"\n").unwrap();
    assert!((c_of(&s, 0) - Vec3::new(0.0, 7.0, 0.0)).length() < 1e-4);
}

fn c_of(s: &Scene, i: usize) -> Vec3 {
    let b = s.objects()[i].bounds();
    (b.min + b.max) * 0.5
}

#[test]
fn the_camera_is_pbrts() {
    // LookAt from -5 on z toward the origin, up y; fov 40 spans the shorter side (the 20-pixel
    // height): the ray through the top edge's middle leaves 20 degrees above the axis, and the
    // image's left is pbrt's (its camera frame is left-handed: +x of the image is up x dir)
    let s = world("Shape \"sphere\"\n").unwrap();
    let cam = s.camera();
    let top = cam.ray(40, 20, 20.0, 0.0);
    let angle = top.d.dot(Vec3::Z).acos().to_degrees();
    assert!((angle - 20.0).abs() < 1e-3, "{angle}");
    assert!(top.d.y > 0.0);
    let left = cam.ray(40, 20, 0.0, 10.0);
    // pbrt: right = normalize(cross(up, dir)) = cross(y, z) = +x, so the image's left is -x
    assert!(left.d.x < 0.0, "{:?}", left.d);
    let right = cam.ray(40, 20, 40.0, 10.0);
    assert!((right.d.x.atan2(right.d.z).to_degrees() - 36.0).abs() < 1.0);
}

#[test]
fn materials_lights_and_named_things_map_onto_raydiants() {
    let s = world(
        r#"MakeNamedMaterial "gold" "string type" [ "conductor" ] "rgb eta" [ 0.2 0.4 1.4 ] "rgb k" [ 4 2.4 1.6 ] "float roughness" [ 0.01 ]
MakeNamedMaterial "glass" "string type" [ "dielectric" ] "float eta" [ 1.33 ]
MakeNamedMaterial "half" "string type" [ "mix" ] "string materials" [ "gold" "glass" ] "float amount" [ 0.25 ]
Texture "checks" "spectrum" "checkerboard" "rgb tex1" [ 1 0 0 ] "rgb tex2" [ 0 0 1 ] "float uscale" [ 4 ] "float vscale" [ 4 ]
Material "coateddiffuse" "texture reflectance" "checks" "float roughness" [ 0 ]
Shape "sphere"
NamedMaterial "half"
Shape "disk"
AttributeBegin
  AreaLightSource "diffuse" "blackbody L" [ 6504 ] "float scale" [ 3 ]
  Translate 0 4 0
  Shape "sphere" "float radius" [ 0.5 ]
AttributeEnd
LightSource "point" "rgb I" [ 2 2 2 ] "point3 from" [ 1 1 1 ]
LightSource "infinite" "rgb L" [ 0.1 0.2 0.3 ]
"#,
    )
    .unwrap();
    use raydiant::material::Model;
    // (the objects come in the order of raydiant's own format: the glowing sphere, the disk,
    // then the textured sphere, a mesh with pbrt's uv)
    let kinds: Vec<&str> = s.objects().iter().map(|o| o.shape.kind()).collect();
    assert_eq!(kinds, ["sphere", "disk", "mesh"]);
    let m = |i: usize| &s.materials()[s.objects()[[2, 0, 1][i]].material as usize];
    assert!(matches!(m(0).model, Model::Plastic { .. }));
    assert!(matches!(
        m(0).color,
        raydiant::texture::Texture::Checker { scale: 4.0, .. }
    ));
    let Model::Blend { a, b, .. } = &m(2).model else {
        panic!("mix is a blend: {:?}", m(2).model)
    };
    // pbrt's roughness 0.01, remapped: alpha = sqrt(0.01) = 0.1, raydiant's sqrt(alpha)
    let gold = &s.materials()[*a as usize];
    assert!(matches!(gold.model, Model::Conductor(_)));
    let r = gold.roughness.eval(raydiant::math::Vec2::ZERO).x;
    assert!((r * r - 0.1).abs() < 1e-6, "{r}");
    assert_eq!(s.materials()[*b as usize].ior, 1.33);
    // the black body at 6504 K, luminance 1, times the scale: near white, luminance 3
    let glow = m(1).emission;
    let y = raydiant::math::luminance(glow);
    assert!((y - 3.0).abs() < 0.06, "{glow:?}");
    assert_eq!(s.lights().len(), 2, "the area light and the point light");
    assert!(matches!(
        s.background(),
        raydiant::scene::Background::Environment(_)
    ));
    let sky = s.background().eval(Vec3::Y);
    assert!((sky - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-5, "{sky:?}");
}

#[test]
fn layered_thin_and_translucent_materials_map_onto_raydiants() {
    use raydiant::material::Model;
    let s = world(
        r#"Material "coatedconductor" "float interface.roughness" [ 0.01 ] "float interface.eta" [ 1.6 ] "rgb conductor.eta" [ 0.2 0.4 1.4 ] "rgb conductor.k" [ 4 2.4 1.6 ] "float conductor.roughness" [ 0.09 ] "float thickness" [ 0.02 ]
Shape "sphere"
Material "thindielectric"
Shape "sphere" "float radius" [ 2 ]
Material "diffusetransmission" "rgb transmittance" [ 0.5 0.4 0.3 ] "float scale" [ 0.5 ]
Shape "sphere" "float radius" [ 3 ]
Material "coatedconductor" "float interface.roughness" [ 0 ]
Shape "sphere" "float radius" [ 4 ]
"#,
    )
    .unwrap();
    let m = |i: usize| &s.materials()[s.objects()[i].material as usize];
    let at0 = |t: &raydiant::texture::Texture| t.eval(raydiant::math::Vec2::ZERO);
    let Model::CoatedConductor {
        metal,
        base_roughness,
    } = &m(0).model
    else {
        panic!("{:?}", m(0).model)
    };
    assert_eq!(metal.eta, Vec3::new(0.2, 0.4, 1.4));
    // pbrt's roughness r is GGX alpha sqrt(r); raydiant's roughness is sqrt(alpha)
    assert!((at0(base_roughness).x - 0.09f32.sqrt().sqrt()).abs() < 1e-6);
    assert!((at0(&m(0).roughness).x - 0.01f32.sqrt().sqrt()).abs() < 1e-6);
    assert_eq!(m(0).ior, 1.6);
    assert!(m(0).roughness_v.is_none());
    // pbrt-v4's thin dielectric: eta 1.5, no bend (the Whitted integrator's ior is 1)
    assert_eq!(m(1).model, Model::ThinDielectric { eta: 1.5 });
    assert_eq!(m(1).ior, 1.0);
    // pbrt's defaults: reflectance 0.25; scale multiplies both
    let Model::DiffuseTransmission { transmittance } = &m(2).model else {
        panic!("{:?}", m(2).model)
    };
    assert_eq!(at0(transmittance), Vec3::new(0.25, 0.2, 0.15));
    assert_eq!(at0(&m(2).color), Vec3::splat(0.125));
    // the default metal under a coat is pbrt-v4's copper
    let Model::CoatedConductor { metal, .. } = &m(3).model else {
        panic!()
    };
    assert!(metal.eta.x < 0.3 && metal.k.x > 3.0, "{metal:?}");
    assert!(
        err("Material \"coatedconductor\" \"rgb albedo\" [ 0.5 0.5 0.5 ]\nShape \"sphere\"\n")
            .contains("an absorbing coat")
    );
}

#[test]
fn scale_and_mix_of_textures_are_raydiants_scale_and_mix_textures() {
    let s = world(
        r#"Texture "c" "spectrum" "checkerboard" "rgb tex1" [ 1 0.5 0 ] "rgb tex2" [ 0 0 1 ] "float uscale" [ 2 ] "float vscale" [ 2 ]
Texture "half" "spectrum" "scale" "texture tex" "c" "float scale" [ 0.5 ]
Texture "f" "float" "checkerboard" "float tex1" [ 0 ] "float tex2" [ 1 ] "float uscale" [ 2 ] "float vscale" [ 2 ]
Texture "m" "spectrum" "mix" "texture tex1" "half" "rgb tex2" [ 0.2 0.4 0.6 ] "texture amount" "f"
Texture "folded" "spectrum" "scale" "rgb tex" [ 0.5 0.5 0.5 ] "float scale" [ 0.5 ]
Material "diffuse" "texture reflectance" "m"
Shape "sphere"
Material "diffuse" "texture reflectance" "folded"
Shape "sphere" "float radius" [ 2 ]
"#,
    )
    .unwrap();
    // (the textured sphere is a mesh, after the other sphere)
    let m = |i: usize| &s.materials()[s.objects()[1 - i].material as usize];
    let at = |i: usize, u: f32, v: f32| m(i).color.eval(raydiant::math::Vec2::new(u, v));
    // (0.25, 0.25): the checkers' even square: amount 0, the scaled checker's tex1 times 0.5
    assert_eq!(at(0, 0.25, 0.25), Vec3::new(0.5, 0.25, 0.0));
    // (0.75, 0.25): odd: amount 1, tex2
    assert_eq!(at(0, 0.75, 0.25), Vec3::new(0.2, 0.4, 0.6));
    // of values only, one value
    assert!(
        matches!(m(1).color, raydiant::texture::Texture::Constant(c) if c == Vec3::splat(0.25))
    );
}

#[test]
fn partial_spheres_disks_and_cylinders_keep_only_their_parts() {
    // the camera looks along +z from z = -5 (world() puts it there); a hemisphere z >= 0 seen
    // from -z shows its inside: rays at the centre go through to its far half
    let s = world(
        r#"Shape "sphere" "float zmin" [ 0 ]
AttributeBegin
  Translate 5 0 0
  Shape "sphere" "float phimax" [ 90 ]
AttributeEnd
AttributeBegin
  Translate -5 0 0
  Shape "disk" "float phimax" [ 180 ] "float innerradius" [ 0.5 ]
AttributeEnd
AttributeBegin
  Translate 0 5 0
  Shape "cylinder" "float phimax" [ 180 ] "float zmin" [ -1 ] "float zmax" [ 1 ]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 1 1 1 ] "float power" [ 10 ]
  Translate 0 -5 0
  Shape "sphere" "float radius" [ 0.5 ] "float zmax" [ 0 ]
AttributeEnd
"#,
    )
    .unwrap();
    let hit = |o: Vec3, d: Vec3| s.intersect(&Ray::new(o, d), f32::INFINITY).map(|h| h.p);
    // the hemisphere: the ray along z through the centre meets it at z = 1 only (its -z half is
    // not there)
    let p = hit(Vec3::new(0.0, 0.0, -5.0), Vec3::Z).unwrap();
    assert!((p - Vec3::Z).length() < 1e-3, "{p:?}");
    // the quarter sphere at x = 5 spans phi in [0, 90]: +x and +y, not -x or -y
    let at5 = |d: Vec3| hit(Vec3::new(5.0, 0.0, 0.0) + d * 3.0, -d);
    assert!(at5(Vec3::new(1.0, 1.0, 0.0).normalize()).is_some());
    // from the -x -y side the ray passes the missing part and meets the far, +x +y side
    let back = Vec3::new(-1.0, -1.0, 0.3).normalize();
    let far = at5(back).unwrap();
    assert!((far - Vec3::new(5.0, 0.0, 0.0)).dot(back) < 0.0, "{far:?}");
    // the half annulus at x = -5: y >= 0 between radii 0.5 and 1
    let down = |x: f32, y: f32| hit(Vec3::new(x, y, -1.0), Vec3::Z);
    assert!(down(-5.0, 0.75).is_some() && down(-5.0, -0.75).is_none() && down(-5.0, 0.2).is_none());
    // the half cylinder at y = 5: x = r cos phi with phi in [0, 180] is the +y half
    assert!(hit(Vec3::new(0.0, 8.0, 0.0), -Vec3::Y).is_some_and(|p| (p.y - 6.0).abs() < 1e-3));
    assert!(
        hit(Vec3::new(0.0, 2.0, 0.0), Vec3::Y).is_some_and(|p| (p.y - 6.0).abs() < 1e-3),
        "only the far half is there"
    );
    // the glowing lower hemisphere of radius 0.5: area 2 pi r^2, so L = P / (pi A)
    let l = s.lights().iter().find_map(|l| match l {
        raydiant::light::Light::Area { radiance, .. } => Some(radiance.x),
        _ => None,
    });
    let want = 10.0 / (std::f32::consts::PI * 2.0 * std::f32::consts::PI * 0.25);
    assert!((l.unwrap() - want).abs() < 2e-3 * want, "{l:?} vs {want}");
}

#[test]
fn a_textured_sphere_has_pbrts_uv() {
    // pbrt's sphere: u = phi / phimax around +z from +x, v from the -z pole (0) to +z (1)
    let s = world(
        r#"Texture "c" "spectrum" "checkerboard" "rgb tex1" [ 1 0 0 ] "rgb tex2" [ 0 0 1 ] "float uscale" [ 2 ] "float vscale" [ 2 ]
Material "diffuse" "texture reflectance" "c"
Shape "sphere"
"#,
    )
    .unwrap();
    assert_eq!(s.objects()[0].shape.kind(), "mesh");
    let uv = |d: Vec3| {
        let h = s.intersect(&Ray::new(d * 3.0, -d), f32::INFINITY).unwrap();
        h.uv
    };
    // +x at the equator: u 0 (or 1), v 1/2; +y: u 1/4; -z pole: v 0
    let e = uv(Vec3::new(1.0, 0.01, 0.0));
    assert!(e.x < 0.01 && (e.y - 0.5).abs() < 0.01, "{e:?}");
    let y = uv(Vec3::Y);
    assert!(
        (y.x - 0.25).abs() < 0.01 && (y.y - 0.5).abs() < 0.01,
        "{y:?}"
    );
    assert!(uv(Vec3::new(0.01, 0.0, -1.0)).y < 0.01);
}

#[test]
fn a_curve_is_a_tube_of_its_width_along_its_bezier_segments() {
    // a cubic Bézier from (-2, 0, 0) to (2, 0, 0) with its middle points raised: the curve's
    // midpoint is at height 3/4 of theirs (B(1/2) = (P0 + 3 P1 + 3 P2 + P3) / 8)
    let s = world(
        r#"Shape "curve" "point3 P" [ -2 0 0  -1 1 0  1 1 0  2 0 0 ] "float width0" [ 0.4 ] "float width1" [ 0.2 ] "string type" [ "cylinder" ]
"#,
    )
    .unwrap();
    let hit = |x: f32, y: f32| {
        s.intersect(&Ray::new(Vec3::new(x, y, -5.0), Vec3::Z), f32::INFINITY)
            .map(|h| h.p)
    };
    // at the middle the width is 0.3: the tube (an octagon in section, between radii 0.15 cos
    // 22.5 degrees and 0.15) spans y in 0.75 +- 0.15
    let z = hit(0.0, 0.75).unwrap().z;
    assert!((-0.15..=-0.138).contains(&z), "{z}");
    assert!(hit(0.0, 0.87).is_some() && hit(0.0, 0.92).is_none() && hit(0.0, 0.58).is_none());
    // flat curves are drawn round, with a warning
    let flat = world(r#"Shape "curve" "point3 P" [ -2 0 0  -1 1 0  1 1 0  2 0 0 ]"#).unwrap();
    assert!(
        flat.warnings().iter().any(|w| w.contains("round tube")),
        "{:?}",
        flat.warnings()
    );
}

#[test]
fn an_anisotropic_conductor_keeps_both_roughnesses() {
    let s = world(
        r#"Material "conductor" "float uroughness" [ 0.25 ] "float vroughness" [ 0.01 ]
Shape "sphere"
Material "dielectric" "float uroughness" [ 0.25 ] "float vroughness" [ 0.01 ]
Shape "sphere" "float radius" [ 2 ]
"#,
    )
    .unwrap();
    let m = |i: usize| &s.materials()[s.objects()[i].material as usize];
    let at0 = |t: &raydiant::texture::Texture| t.eval(raydiant::math::Vec2::ZERO).x;
    // pbrt's alpha sqrt(r) along u and v: raydiant's roughnesses sqrt(alpha)
    assert!((at0(&m(0).roughness) - 0.25f32.sqrt().sqrt()).abs() < 1e-6);
    assert!((at0(m(0).roughness_v.as_ref().unwrap()) - 0.01f32.sqrt().sqrt()).abs() < 1e-6);
    // a rough dielectric is isotropic, a warning: the geometric mean of the alphas
    assert!(m(1).roughness_v.is_none());
    assert!(s
        .warnings()
        .iter()
        .any(|w| w.contains("anisotropic roughness")));
}

#[test]
fn rgb_values_are_read_in_the_colour_space_of_their_attributes() {
    let s = world(
        r#"AttributeBegin
  ColorSpace "rec2020"
  Material "diffuse" "rgb reflectance" [ 1 1 1 ]
  Shape "sphere"
  Material "diffuse" "rgb reflectance" [ 0.4 0.2 0.1 ]
  Shape "sphere" "float radius" [ 2 ]
  LightSource "point" "rgb I" [ 1 0 0 ]
AttributeEnd
Material "diffuse" "rgb reflectance" [ 0.4 0.2 0.1 ]
Shape "sphere" "float radius" [ 3 ]
"#,
    )
    .unwrap();
    let c = |i: usize| {
        s.materials()[s.objects()[i].material as usize]
            .color
            .eval(raydiant::math::Vec2::ZERO)
    };
    // white stays white; an orange in Rec. 2020 is a more saturated orange in sRGB; outside the
    // attribute block, sRGB again
    assert!((c(0) - Vec3::ONE).abs().max_element() < 1e-4, "{:?}", c(0));
    assert!(c(1).x > 0.4 && c(1).z < 0.1, "{:?}", c(1));
    assert_eq!(c(2), Vec3::new(0.4, 0.2, 0.1));
    // Rec. 2020's red is beyond sRGB's: clamped, a warning
    assert!(s
        .warnings()
        .iter()
        .any(|w| w.contains("outside sRGB's gamut")));
    let e = err("ColorSpace \"prophoto\"\n");
    assert!(
        e.contains("t.pbrt:5:12: unknown ColorSpace \"prophoto\""),
        "{e}"
    );
}

#[test]
fn an_object_instance_shares_its_mesh() {
    let s = world(
        r#"ObjectBegin "tri"
Shape "trianglemesh" "point3 P" [ 0 0 0 1 0 0 0 1 0 ] "integer indices" [ 0 1 2 ]
ObjectEnd
Translate 2 0 0
ObjectInstance "tri"
Translate 2 0 0
ObjectInstance "tri"
"#,
    )
    .unwrap();
    assert_eq!(s.objects().len(), 2);
    let mesh = |i: usize| match &s.objects()[i].shape {
        Shape::Mesh(m) => m.clone(),
        other => panic!("{other:?}"),
    };
    assert!(std::sync::Arc::ptr_eq(&mesh(0), &mesh(1)));
    assert!((s.objects()[1].bounds().min.x - 4.0).abs() < 1e-5);
    // a ray at the second instance hits it
    let h = s
        .intersect(&Ray::new(Vec3::new(4.2, 0.2, -1.0), Vec3::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(h.object, 1);
}

#[test]
fn an_area_light_mesh_emits_on_the_side_its_normals_give() {
    // the same quad wound both ways, with normals toward -z: it glows toward the camera at -5
    for indices in ["0 1 2 0 2 3", "0 2 1 0 3 2"] {
        let s = world(&format!(
            r#"AreaLightSource "diffuse" "rgb L" [ 1 1 1 ]
Shape "trianglemesh" "point3 P" [ -1 -1 0  1 -1 0  1 1 0  -1 1 0 ] "normal N" [ 0 0 -1 0 0 -1 0 0 -1 0 0 -1 ] "integer indices" [ {indices} ]
"#
        ))
        .unwrap();
        let h = s
            .intersect(&Ray::new(Vec3::new(0.1, 0.2, -5.0), Vec3::Z), f32::INFINITY)
            .unwrap();
        assert!(h.front_face, "{indices}: the camera sees the emitting side");
    }
}

#[test]
fn includes_gzip_and_the_main_files_folder() {
    let d = std::env::temp_dir().join(format!("raydiant-pbrt-{}", std::process::id()));
    std::fs::create_dir_all(d.join("sub")).unwrap();
    // paths in an included file are taken from the main file's folder, as pbrt-v4 does
    std::fs::write(d.join("sub/ball.pbrt"), "Include \"sub/more.pbrt\"\n").unwrap();
    std::fs::write(d.join("sub/more.pbrt"), "Shape \"sphere\"\n").unwrap();
    let main = "Camera \"perspective\"\nWorldBegin\nInclude \"sub/ball.pbrt\"\n";
    let gz = d.join("scene.pbrt.gz");
    {
        use std::io::Write;
        let f = std::fs::File::create(&gz).unwrap();
        let mut e = flate2::write::GzEncoder::new(f, flate2::Compression::default());
        e.write_all(main.as_bytes()).unwrap();
        e.finish().unwrap();
    }
    let s = raydiant::load_scene(&gz).unwrap();
    assert_eq!(s.objects().len(), 1);
    assert_eq!(s.inputs().len(), 3, "{:?}", s.inputs());
    // an include of itself, through another file, is an error at the Include
    std::fs::write(d.join("sub/more.pbrt"), "Include \"sub/ball.pbrt\"\n").unwrap();
    let e = raydiant::load_scene(&gz).unwrap_err().to_string();
    assert!(
        e.contains("more.pbrt:1:9") && e.contains("ball.pbrt includes itself"),
        "{e}"
    );
    // a missing include, a broken gzip
    std::fs::write(d.join("sub/more.pbrt"), "Include \"nothere.pbrt\"\n").unwrap();
    let e = raydiant::load_scene(&gz).unwrap_err().to_string();
    assert!(
        e.contains("more.pbrt:1:9") && e.contains("nothere.pbrt"),
        "{e}"
    );
    std::fs::write(&gz, b"\x1f\x8b\x08\x00garbage").unwrap();
    let e = raydiant::load_scene(&gz).unwrap_err().to_string();
    assert!(e.contains("scene.pbrt.gz") && e.contains("gzip"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_files_are_errors_at_their_place() {
    let cases: &[(&str, &str)] = &[
        ("Shpe \"sphere\"\n", "t.pbrt:5:1: unknown directive \"Shpe\""),
        (
            "Shape \"sphere\" \"float radius\" [ 1 ] \"float radios\" [ 2 ]\n",
            "t.pbrt:5:37: Shape \"sphere\": parameter \"float radios\" is not read",
        ),
        (
            "Shape \"sphere\" \"rgb radius\" [ 1 2 3 ]\n",
            "t.pbrt:5:16: \"rgb radius\": \"radius\" must be of type float",
        ),
        (
            "Shape \"sphere\" \"float radius\" [ 1 2 ]\n",
            "t.pbrt:5:16: \"float radius\": expects one value, found 2",
        ),
        (
            "Shape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"integer indices\" [ 0 1 3 ]\n",
            "t.pbrt:5:55: indices: 3 is out of range for 3 vertices",
        ),
        ("Shape \"sphere\" \"float radius\" [ 1\n", "t.pbrt:5:16: parameter \"radius\": the file ends before its ]"),
        ("Shape \"sphere\" \"float radius\" [ one ]\n", "t.pbrt:5:33: parameter \"float radius\": expected a finite number, found \"one\""),
        ("Translate 1 2\n", "t.pbrt:6:1: Translate: the file ends after 2 of its 3 numbers"),
        ("AttributeEnd\n", "t.pbrt:5:1: AttributeEnd without a matching begin"),
        ("AttributeBegin\n", "t.pbrt:5:1: AttributeBegin without AttributeEnd"),
        ("NamedMaterial \"x\"\nShape \"sphere\"\n", "t.pbrt:5:15: NamedMaterial: no material named \"x\""),
        ("Material \"matte\"\n", "t.pbrt:5:10: Material \"matte\": this is pbrt-v3's syntax"),
        ("Shape \"cone\"\n", "t.pbrt:5:7: shape \"cone\" is not supported yet"),
        ("Shape \"curve\" \"point3 P\" [ 0 0 0 1 0 0 2 0 0 ]\n", "t.pbrt:5:15: curve: a degree-3 Bézier curve takes 3 k + 1 control points, found 3"),
        ("Shape \"curve\" \"point3 P\" [ 0 0 0 1 0 0 2 0 0 3 0 0 ] \"string type\" [ \"hair\" ]\n", "t.pbrt:5:54: curve: unknown type \"hair\""),
        ("MakeNamedMedium \"fog\" \"string type\" [ \"homogeneous\" ]\n", "t.pbrt:5:1: MakeNamedMedium: participating media are not supported yet"),
        ("Shape \"sphere\" \"float radius\" [ -1 ]\n", "t.pbrt:5:16: radius -1 must be positive"),
        ("Shape \"disk\" \"float phimax\" [ -10 ]\n", "t.pbrt:5:14: phimax -10 must be above 0 (and is at most 360)"),
        ("AttributeBegin\nAreaLightSource \"diffuse\"\nShape \"sphere\" \"float alpha\" [ 0.5 ]\nAttributeEnd\n", "t.pbrt:6:17: area light: \"#0\" has a cut-out"),
    ];
    for (src, want) in cases {
        let e = err(src);
        assert!(e.starts_with(want), "{src:?}:\n  got  {e}\n  want {want}");
    }
    // options after WorldBegin, shapes before it
    let e = parse_pbrt(
        "Shape \"sphere\"\n",
        Path::new("o.pbrt"),
        PbrtOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("o.pbrt:1:1: Shape is only allowed after WorldBegin"),
        "{e}"
    );
    // the pbrt-v3 file of the shared data says what it is
    let v3 =
        "LookAt 0 0 0 0 0 1 0 1 0\nCamera \"perspective\"\nFilm \"image\"\nWorldBegin\nWorldEnd\n";
    let e = parse_pbrt(v3, Path::new("v3.pbrt"), PbrtOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("v3.pbrt:3:6") && e.contains("pbrt-v3"), "{e}");
}

#[test]
fn alpha_cuts_holes_for_every_ray_and_half_alpha_lets_half_through() {
    // a checkerboard alpha over a unit quad in front of a wall: camera rays and shadow feelers
    // pass the holes and stop at the solid squares
    let s = world(
        r#"Texture "holes" "float" "checkerboard" "float tex1" [ 1 ] "float tex2" [ 0 ] "float uscale" [ 2 ] "float vscale" [ 2 ]
AttributeBegin
  Shape "trianglemesh" "point3 P" [ -1 -1 0  1 -1 0  1 1 0  -1 1 0 ] "integer indices" [ 0 1 2 0 2 3 ] "point2 uv" [ 0 0 1 0 1 1 0 1 ] "texture alpha" "holes"
AttributeEnd
AttributeBegin
  Translate 0 0 3
  Shape "trianglemesh" "point3 P" [ -9 -9 0  9 -9 0  9 9 0  -9 9 0 ] "integer indices" [ 0 1 2 0 2 3 ] "float alpha" [ 0.5 ]
AttributeEnd
Shape "sphere" "float radius" [ 0.1 ] "float alpha" [ 1 ]
"#,
    )
    .unwrap();
    assert!(s.objects().iter().filter(|o| o.alpha.is_some()).count() == 2);
    let down = |x: f32, y: f32| Ray::new(Vec3::new(x, y, -5.0), Vec3::Z);
    // uv (0.25, 0.25): floor(0.5) + floor(0.5) = 0, even: tex1, solid; (0.75, 0.25): a hole
    let at = |x: f32, y: f32| s.intersect(&down(x, y), f32::INFINITY).map(|h| h.object);
    let quad = s
        .objects()
        .iter()
        .position(|o| {
            o.alpha
                .as_ref()
                .is_some_and(|a| !matches!(a, raydiant::texture::Texture::Constant(_)))
        })
        .unwrap() as u32;
    assert_eq!(at(-0.5, -0.5), Some(quad));
    assert_ne!(at(0.5, -0.5), Some(quad));
    assert_eq!(at(0.5, 0.5), Some(quad));
    assert!(s.occluded(&down(-0.5, -0.5), 6.0, None));
    assert!(!s.occluded(&down(0.5, -0.5), 6.0, None));
    // the wall of alpha 0.5 stops about half of the rays (a hash of each ray decides, the same
    // each time it is traced), and the hit distance is the wall's
    let (mut stopped, n) = (0, 4000);
    for k in 0..n {
        let x = 2.0 + (k % 100) as f32 * 0.05;
        let y = 2.0 + (k / 100) as f32 * 0.05;
        let r = down(x, y);
        let h = s.intersect(&r, f32::INFINITY);
        assert_eq!(
            h.as_ref().map(|h| h.object),
            s.intersect(&r, f32::INFINITY).map(|h| h.object)
        );
        if let Some(h) = h {
            assert!((h.t - 8.0).abs() < 1e-4, "{}", h.t);
            stopped += 1;
        }
    }
    let share = stopped as f32 / n as f32;
    assert!((share - 0.5).abs() < 0.03, "{share}");
}

#[test]
fn a_shape_of_alpha_zero_is_not_there() {
    let s = world("Shape \"sphere\" \"float alpha\" [ 0 ] \"float radius\" [ 2 ]\nShape \"disk\" \"float alpha\" [ 1 ]\n").unwrap();
    assert_eq!(s.objects().len(), 1);
    assert_eq!(s.objects()[0].shape.kind(), "disk");
}

#[test]
fn strict_makes_a_warning_an_error() {
    let src = "Integrator \"mlt\"\nCamera \"perspective\"\nWorldBegin\nShape \"sphere\"\n";
    let s = parse_pbrt(src, Path::new("w.pbrt"), PbrtOptions::default()).unwrap();
    assert_eq!(s.warnings().len(), 1);
    assert!(
        s.warnings()[0].starts_with("w.pbrt:1:12: Integrator \"mlt\""),
        "{:?}",
        s.warnings()
    );
    let e = parse_pbrt(
        src,
        Path::new("w.pbrt"),
        PbrtOptions {
            strict: true,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("w.pbrt:1:12") && e.contains("--strict"), "{e}");
}

#[test]
fn bdpts_strategy_images_are_read_weighted_or_not() {
    // visualizeweights: the weighted images; visualizestrategies: each strategy's own estimate
    for (params, images, weights) in [
        ("", false, true),
        ("\"bool visualizeweights\" true", true, true),
        ("\"bool visualizestrategies\" true", true, false),
    ] {
        let src = format!(
            "Integrator \"bdpt\" {params}\nCamera \"perspective\"\nWorldBegin\nShape \"sphere\"\n"
        );
        let s = parse_pbrt(&src, Path::new("b.pbrt"), PbrtOptions::default()).unwrap();
        let set = s.settings();
        assert_eq!(
            (set.strategy_images, set.strategy_weights),
            (images, weights),
            "{params}"
        );
        assert!(s.warnings().is_empty(), "{:?}", s.warnings());
    }
}

#[test]
fn loop_subdivision_and_bilinear_patches_become_meshes() {
    // a tetrahedron subdivided twice: 4 x 16 triangles, smooth, inside the control hull
    let s = world(
        "Shape \"loopsubdiv\" \"integer levels\" [ 2 ] \"point3 P\" [ 1 1 1  -1 -1 1  -1 1 -1  1 -1 -1 ] \"integer indices\" [ 0 1 2  0 3 1  0 2 3  1 3 2 ]\nShape \"bilinearmesh\" \"point3 P\" [ 0 0 5  1 0 5  0 1 5  1 1 6 ]\n",
    )
    .unwrap();
    let Shape::Mesh(m) = &s.objects()[0].shape else {
        panic!()
    };
    assert_eq!(m.triangle_count(), 64);
    assert!(m.has_normals());
    let b = s.objects()[0].bounds();
    assert!(b.max.max_element() < 1.0 && b.min.min_element() > -1.0);
    // the twisted patch is cut into a grid; the midpoint of p(u, v) is at z = 5.25
    let h = s
        .intersect(&Ray::new(Vec3::new(0.5, 0.5, 0.0), Vec3::Z), f32::INFINITY)
        .unwrap();
    assert!((h.p.z - 5.25).abs() < 1e-3, "{:?}", h.p);
}

/// Renders a scene small, to bytes.
#[test]
fn an_orthographic_camera_sends_parallel_rays_across_its_screen_window() {
    let src = "LookAt 0 0 -5  0 0 0  0 1 0\nCamera \"orthographic\" \"float screenwindow\" [ -2 2 -1 1 ]\nFilm \"rgb\" \"integer xresolution\" [ 40 ] \"integer yresolution\" [ 20 ]\nWorldBegin\nShape \"sphere\"\n";
    let s = parse_pbrt(src, Path::new("t.pbrt"), PbrtOptions::default()).unwrap();
    let cam = s.camera();
    for (x, y) in [(0.0, 0.0), (20.0, 10.0), (40.0, 20.0)] {
        let r = cam.ray(40, 20, x, y);
        assert!((r.d - Vec3::Z).length() < 1e-6, "{:?}", r.d);
        // pbrt's image x is up x dir = +x here; the window is in scene units
        let want = Vec3::new(-2.0 + x / 10.0, 1.0 - y / 10.0, -5.0);
        assert!((r.o - want).length() < 1e-5, "{:?} vs {want:?}", r.o);
    }
    // the sphere of radius 1 covers a quarter of the 4 x 2 window's width: a pixel's ray hits
    // it exactly when its origin is within 1 of the axis
    let hit = |x: f32| {
        s.intersect(&cam.ray(40, 20, x, 10.0), f32::INFINITY)
            .is_some()
    };
    assert!(hit(20.0) && hit(11.0) && hit(29.0) && !hit(9.0) && !hit(31.0));
    // an orthographic camera has no fov
    let e = parse_pbrt(
        &src.replace("[ -2 2 -1 1 ]", "[ -2 2 -1 1 ] \"float fov\" [ 30 ]"),
        Path::new("t.pbrt"),
        PbrtOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("\"float fov\" is not read"), "{e}");
}

fn small(mut s: Scene) -> Vec<u8> {
    let set = s.settings_mut();
    (set.width, set.height, set.spp) = (24, 24, 2);
    common::render_rgb8(&s, 2, 8)
        .into_iter()
        .chain(
            raydiant::render(&s, &RenderOptions::default(), None)
                .unwrap()
                .image
                .pixels
                .iter()
                .flat_map(|p| p.iter().flat_map(|v| v.to_le_bytes()))
                .collect::<Vec<u8>>(),
        )
        .collect()
}

#[test]
fn a_converted_scene_renders_the_same_bytes() {
    let d = std::env::temp_dir().join(format!("raydiant-convert-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    // a file with a bit of everything convert must say: a left-handed camera, loop subdivision,
    // instances, every light, textures, a blend, motion
    let extra = d.join("extra.pbrt");
    std::fs::write(
        &extra,
        r#"LookAt 0 1 -6  0 0.5 0  0 1 0
Camera "perspective" "float fov" [ 45 ] "float lensradius" [ 0.05 ] "float focaldistance" [ 6 ]
Sampler "stratified" "integer xsamples" [ 2 ] "integer ysamples" [ 2 ]
PixelFilter "mitchell"
Film "rgb" "integer xresolution" [ 64 ] "integer yresolution" [ 48 ]
WorldBegin
LightSource "infinite" "rgb L" [ 0.2 0.25 0.3 ]
LightSource "spot" "point3 from" [ 0 4 -2 ] "point3 to" [ 0 0 0 ] "rgb I" [ 10 10 10 ]
LightSource "distant" "point3 to" [ 0 -1 1 ] "blackbody L" [ 3000 ]
Texture "c" "spectrum" "checkerboard" "float uscale" [ 8 ] "float vscale" [ 8 ]
MakeNamedMaterial "floor" "string type" [ "diffuse" ] "texture reflectance" "c"
MakeNamedMaterial "gold" "string type" [ "conductor" ] "rgb eta" [ 0.2 0.4 1.4 ] "rgb k" [ 4 2.4 1.6 ] "float roughness" [ 0.05 ]
MakeNamedMaterial "glass" "string type" [ "dielectric" ] "float eta" [ 1.45 ]
MakeNamedMaterial "half" "string type" [ "mix" ] "string materials" [ "gold" "glass" ] "float amount" [ 0.3 ]
NamedMaterial "floor"
Shape "bilinearmesh" "point3 P" [ -5 0 -5  5 0 -5  -5 0 5  5 0 5 ] "point2 uv" [ 0 0 1 0 0 1 1 1 ]
ObjectBegin "blob"
NamedMaterial "half"
Shape "loopsubdiv" "integer levels" [ 2 ] "point3 P" [ 1 1 1  -1 -1 1  -1 1 -1  1 -1 -1 ] "integer indices" [ 0 1 2  0 3 1  0 2 3  1 3 2 ]
ObjectEnd
AttributeBegin
Translate -1.2 0.6 0 Scale 0.5 0.5 0.5
ObjectInstance "blob"
AttributeEnd
AttributeBegin
Translate 1.2 0.6 0 Rotate 30 0 1 0 Scale 0.5 0.5 0.5
ObjectInstance "blob"
AttributeEnd
AttributeBegin
ActiveTransform EndTime
Translate 0 0.3 0
ActiveTransform All
Translate 0 0.4 1
NamedMaterial "glass"
Shape "sphere" "float radius" [ 0.4 ]
AttributeEnd
AttributeBegin
AreaLightSource "diffuse" "rgb L" [ 4 4 4 ]
Translate 0 3 0
Shape "disk" "float radius" [ 0.5 ]
AttributeEnd
"#,
    )
    .unwrap();
    // and the rest of what pbrt-v4 has and raydiant reads: an orthographic camera, named
    // spectra, a two-sided light, the coated conductor, thin and diffusely transmitting
    // materials, cut-outs, textures of textures, partial quadrics, curves
    let more = data("pbrt/features.pbrt");
    for scene in [
        data("pbrt/cornell-box.pbrt"),
        data("pbrt/veach-mis.pbrt"),
        extra.clone(),
        more.clone(),
    ] {
        let options = PbrtOptions {
            keep_mesh_data: true,
            ..Default::default()
        };
        let b = raydiant::scene::pbrt::import_pbrt(&scene, options).unwrap();
        let toml = d.join("converted.toml");
        let written = b.write_toml(&toml).unwrap();
        assert_eq!(written.last(), Some(&toml));
        let original = b.build().unwrap();
        let converted = raydiant::load_scene(&toml).unwrap();
        assert_eq!(original.objects().len(), converted.objects().len());
        assert!(
            small(original) == small(converted),
            "{}: the converted scene renders other bytes",
            scene.display()
        );
    }
    // what the format cannot say: nothing written
    let mut b = raydiant::scene::SceneBuilder::new(raydiant::scene::Location::in_code());
    b.camera = Some(raydiant::Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap());
    let here = raydiant::scene::Location::in_code();
    b.finished_material(raydiant::material::Material::default(), &here)
        .unwrap();
    let out = d.join("no.toml");
    let e = b.write_toml(&out).unwrap_err().to_string();
    assert!(
        e.contains("cannot say") && e.contains("finished material"),
        "{e}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_crop_window_renders_its_pixels_of_the_full_film() {
    let full = "LookAt 0 0 -5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" [ 40 ]\nFilm \"rgb\" \"integer xresolution\" [ 40 ] \"integer yresolution\" [ 20 ]\n";
    let crop = full.replace(
        "\"integer yresolution\" [ 20 ]",
        "\"integer yresolution\" [ 20 ] \"float cropwindow\" [ 0.25 0.5 0.5 1 ]",
    );
    let bounds = full.replace(
        "\"integer yresolution\" [ 20 ]",
        "\"integer yresolution\" [ 20 ] \"integer pixelbounds\" [ 10 20 10 20 ]",
    );
    let load = |s: &str| {
        parse_pbrt(
            &format!("{s}WorldBegin\nShape \"sphere\"\n"),
            Path::new("c.pbrt"),
            PbrtOptions::default(),
        )
        .unwrap()
    };
    let f = load(full);
    for s in [load(&crop), load(&bounds)] {
        // pixels [10, 20) x [10, 20) of the 40x20 film (pbrt: ceil(40 * 0.25) = 10 ...)
        assert_eq!((s.settings().width, s.settings().height), (10, 10));
        for (i, j) in [(0, 0), (9, 9), (3, 7)] {
            let a = s.camera().ray(10, 10, i as f32 + 0.5, j as f32 + 0.5);
            let b = f.camera().ray(40, 20, i as f32 + 10.5, j as f32 + 10.5);
            assert!(
                (a.d - b.d).length() < 1e-6,
                "pixel ({i}, {j}): {:?} vs {:?}",
                a.d,
                b.d
            );
        }
    }
    let e = err_full(&full.replace(
        "\"integer yresolution\" [ 20 ]",
        "\"integer yresolution\" [ 20 ] \"float cropwindow\" [ 0.5 0.25 0 1 ]",
    ));
    assert!(
        e.contains("cropwindow") && e.contains("not be empty"),
        "{e}"
    );
}

fn err_full(head: &str) -> String {
    parse_pbrt(
        &format!("{head}WorldBegin\n"),
        Path::new("c.pbrt"),
        PbrtOptions::default(),
    )
    .unwrap_err()
    .to_string()
}

#[test]
fn power_and_illuminance_set_a_lights_strength() {
    let pi = std::f32::consts::PI;
    let s = world(
        r#"LightSource "point" "rgb I" [ 1 0.5 0.25 ] "float power" [ 100 ]
LightSource "distant" "blackbody L" [ 5500 ] "float illuminance" [ 3 ]
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 1 1 1 ] "float power" [ 60 ]
  Scale 2 2 2
  Shape "trianglemesh" "point3 P" [ 0 0 0  1 0 0  1 1 0  0 1 0 ] "integer indices" [ 0 1 2 0 2 3 ]
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [ 1 1 1 ] "float power" [ 60 ] "bool twosided" true
  Translate 5 0 0
  Scale 2 2 2
  Shape "trianglemesh" "point3 P" [ 0 0 0  1 0 0  1 1 0  0 1 0 ] "integer indices" [ 0 1 2 0 2 3 ]
AttributeEnd
"#,
    )
    .unwrap();
    let mut seen = 0;
    for l in s.lights() {
        match l {
            // a point light's power spreads over 4 pi: I = P / (4 pi), times its colour
            raydiant::light::Light::Point { intensity, .. } => {
                let want = Vec3::new(1.0, 0.5, 0.25) * (100.0 / (4.0 * pi));
                assert!((*intensity - want).length() < 1e-4, "{intensity:?}");
                seen += 1;
            }
            // a distant light's colour has luminance 1: the illuminance is its luminance
            raydiant::light::Light::Directional { radiance, .. } => {
                let y = raydiant::math::luminance(*radiance);
                assert!((y - 3.0).abs() < 0.03, "{radiance:?}");
                seen += 1;
            }
            // an area light of 4 square units (scaled by 2): L = P / (pi A), half of it from
            // each side of a two-sided one
            raydiant::light::Light::Area {
                radiance,
                two_sided,
                ..
            } => {
                let sides = if *two_sided { 2.0 } else { 1.0 };
                let want = 60.0 / (pi * 4.0 * sides);
                assert!((radiance.x - want).abs() < 1e-4, "{radiance:?}");
                seen += 1;
            }
            _ => {}
        }
    }
    assert_eq!(seen, 4);
}

#[test]
fn an_equal_area_environment_map_is_seen_through_the_lights_transform() {
    // a 32x32 equal-area octahedral map: white over the +z hemisphere (the inner diamond of the
    // square), black over -z (the corners)
    let d = std::env::temp_dir().join(format!("raydiant-env-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let n = 32;
    let pixels = (0..n * n)
        .map(|k| {
            let (u, v) = ((k % n) as f32 + 0.5, (k / n) as f32 + 0.5);
            let inner = (u / n as f32 - 0.5).abs() + (v / n as f32 - 0.5).abs() < 0.5;
            if inner {
                [1.0; 3]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let img = raydiant::Image {
        width: n as u32,
        height: n as u32,
        pixels,
    };
    let out = raydiant::image_io::OutputSettings {
        encoding: raydiant::image_io::Encoding::Gamma(1.0),
        ..Default::default()
    };
    raydiant::write_image(&img, &d.join("sky.exr"), &out).unwrap();
    let scene = |xf: &str| {
        let src = format!(
            "Camera \"perspective\"\nWorldBegin\nAttributeBegin\n{xf}\nLightSource \"infinite\" \"string filename\" [ \"sky.exr\" ] \"float scale\" [ 2 ]\nAttributeEnd\n"
        );
        parse_pbrt(&src, &d.join("s.pbrt"), PbrtOptions::default()).unwrap()
    };
    let s = scene("");
    let sky = |s: &Scene, v: Vec3| s.background().eval(v.normalize()).x;
    assert!(
        (sky(&s, Vec3::Z) - 2.0).abs() < 1e-4,
        "{}",
        sky(&s, Vec3::Z)
    );
    assert!(sky(&s, -Vec3::Z) < 1e-4);
    assert!(sky(&s, Vec3::new(0.3, -0.2, 1.0)) > 1.99);
    assert!(sky(&s, Vec3::new(0.3, 0.2, -1.0)) < 1e-4);
    // turned so that pbrt's +z is the world's +y (as y-up scenes write it)
    let s = scene("Rotate -90 1 0 0");
    assert!((sky(&s, Vec3::Y) - 2.0).abs() < 1e-4);
    assert!(sky(&s, -Vec3::Y) < 1e-4);
    // a latitude-longitude image (twice as wide as high), pbrt-v3's layout: u = phi / 2 pi
    // around +z from +x, v = theta / pi from +z. Here the +z hemisphere is white and of the
    // other, the quarter of phi in [0, pi/2) (toward +x and +y) is grey
    let (w, h) = (64usize, 32usize);
    let pixels = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            if y < h / 2 {
                [1.0; 3]
            } else if x < w / 4 {
                [0.5; 3]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let wide = raydiant::Image {
        width: w as u32,
        height: h as u32,
        pixels,
    };
    raydiant::write_image(&wide, &d.join("sky.exr"), &out).unwrap();
    let s = scene("");
    assert!((sky(&s, Vec3::new(0.2, -0.5, 1.0)) - 2.0).abs() < 1e-4);
    assert!((sky(&s, Vec3::new(0.6, 0.7, -1.0)) - 1.0).abs() < 1e-4);
    assert!(sky(&s, Vec3::new(-0.6, 0.7, -1.0)) < 1e-4);
    assert!(sky(&s, Vec3::new(0.6, -0.7, -1.0)) < 1e-4);
    // any other shape is neither layout
    let odd = raydiant::Image {
        width: 8,
        height: 5,
        pixels: vec![[1.0; 3]; 40],
    };
    raydiant::write_image(&odd, &d.join("sky.exr"), &out).unwrap();
    let src = "Camera \"perspective\"\nWorldBegin\nLightSource \"infinite\" \"string filename\" [ \"sky.exr\" ]\n";
    let e = parse_pbrt(src, &d.join("s.pbrt"), PbrtOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.pbrt:3:24") && e.contains("square"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn named_spectra_and_spectrum_files_are_read() {
    use raydiant::material::Model;
    let d = std::env::temp_dir().join(format!("raydiant-spectra-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    // a flat spectrum in a file: eta 1.6 everywhere (comments and commas as pbrt allows)
    std::fs::write(
        d.join("flat.spd"),
        "# a constant index\n300 1.6, 500 1.6\n900 1.6\n",
    )
    .unwrap();
    std::fs::write(d.join("odd.spd"), "300 1.6 500\n").unwrap();
    let scene = |world: &str| {
        let src = format!(
            "LookAt 0 0 -5  0 0 0  0 1 0\nCamera \"perspective\"\nFilm \"rgb\" \"integer xresolution\" [ 8 ] \"integer yresolution\" [ 8 ]\nWorldBegin\n{world}"
        );
        let path = d.join("s.pbrt");
        std::fs::write(&path, src).unwrap();
        load_pbrt(&path, PbrtOptions::default())
    };
    let s = scene(
        r#"Material "conductor" "spectrum eta" "metal-Au-eta" "spectrum k" "metal-Au-k"
Shape "sphere"
Material "conductor"
Shape "sphere"
Material "dielectric" "spectrum eta" "flat.spd"
Shape "sphere"
Material "dielectric" "spectrum eta" "glass-BK7"
Shape "sphere"
AttributeBegin
  AreaLightSource "diffuse" "spectrum L" "stdillum-D65"
  Shape "disk"
AttributeEnd
"#,
    )
    .unwrap();
    let m = |i: usize| &s.materials()[s.objects()[i].material as usize];
    let metal = |i: usize| match &m(i).model {
        Model::Conductor(metal) => *metal,
        other => panic!("{other:?}"),
    };
    // gold: absorbs most in the blue (k falls, eta rises toward short wavelengths)
    let au = metal(0);
    assert!(
        au.eta.x < 0.2 && au.eta.z > 1.2 && au.k.x > au.k.z,
        "{au:?}"
    );
    // the default conductor is pbrt-v4's, copper's tables: red more than blue
    let cu = metal(1);
    assert!(cu.eta.x < 0.3 && cu.eta.y > 0.8 && cu.k.x > 3.0, "{cu:?}");
    assert!((m(2).ior - 1.6).abs() < 1e-5, "{}", m(2).ior);
    // BK7 at green (raydiant has no dispersion)
    assert!((m(3).ior - 1.5168).abs() < 3e-3, "{}", m(3).ior);
    // D65 is sRGB's white, at luminance 1
    let glow = m(4).emission;
    assert!((glow - Vec3::ONE).abs().max_element() < 3e-3, "{glow:?}");

    let e = |w: &str| scene(w).expect_err("an error").to_string();
    let got = e("Material \"conductor\" \"spectrum eta\" \"metal-CuZn-eta\" \"spectrum k\" \"metal-Au-k\"\nShape \"sphere\"\n");
    assert!(
        got.contains("s.pbrt:5:22") && got.contains("\"metal-CuZn-eta\": raydiant does not have"),
        "{got}"
    );
    let got = e("Material \"dielectric\" \"spectrum eta\" \"nofile.spd\"\nShape \"sphere\"\n");
    assert!(
        got.contains("s.pbrt:5:23")
            && got.contains("not a named spectrum")
            && got.contains("nofile.spd"),
        "{got}"
    );
    let got = e("Material \"dielectric\" \"spectrum eta\" \"odd.spd\"\nShape \"sphere\"\n");
    assert!(
        got.contains("odd.spd") && got.contains("found 3 numbers"),
        "{got}"
    );
    let got = e("Material \"diffuse\" \"spectrum reflectance\" \"stdillum-A\"\nShape \"sphere\"\n");
    assert!(got.contains("an illuminant is a light's colour"), "{got}");
    std::fs::remove_dir_all(&d).unwrap();
}
