//! Mesh files: OBJ with MTL, PLY ascii and binary, and the errors for malformed and truncated
//! files; meshes placed in scenes, shared between instances.

mod common;

use raydiant::math::{Ray, Vec3};
use raydiant::scene::import::load_mesh;
use raydiant::shape::{Mesh, Shape};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    common::root()
        .join("crates/raydiant/tests/data/mesh")
        .join(name)
}

#[test]
fn obj_with_materials_normals_and_uv() {
    let f = load_mesh(&data("two_quads.obj")).unwrap();
    assert_eq!(f.data.indices.len(), 4, "two quads, triangulated");
    assert_eq!(f.data.normals.len(), f.data.positions.len());
    assert_eq!(f.data.uvs.len(), f.data.positions.len());
    let names: Vec<&str> = f.materials.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["red", "shiny"]);
    let shiny = &f.materials[1].1;
    assert_eq!(shiny.shininess, 200.0);
    assert!(shiny.reflect.x > 0.4, "illum 3 reflects");
    assert_eq!(f.data.materials, [0, 0, 1, 1]);
    // a hit on the second quad reports its material slot and interpolated uv
    let mesh = Mesh::new(f.data);
    let ray = Ray::new(Vec3::new(2.25, 0.75, 1.0), -Vec3::Z);
    let c = mesh.hit(&ray, f32::INFINITY).unwrap();
    assert_eq!(mesh.material_slot(c.part), Some(1));
    let s = mesh.surface(&ray, &c);
    assert!(
        (s.uv.x - 0.25).abs() < 1e-5 && (s.uv.y - 0.75).abs() < 1e-5,
        "{:?}",
        s.uv
    );
    assert!((s.ns - Vec3::Z).length() < 1e-6);
}

#[test]
fn ply_ascii_splits_polygons_and_skips_degenerate_faces() {
    let d = raydiant::scene::import::load_ply(&data("tetra_ascii.ply")).unwrap();
    assert_eq!(d.positions.len(), 5);
    assert_eq!(d.indices.len(), 6, "3 triangles, 1 degenerate, a quad as 2");
    let m = Mesh::new(d);
    assert_eq!((m.triangle_count(), m.degenerate), (5, 1));
}

#[test]
fn ply_binary_with_normals() {
    let d = raydiant::scene::import::load_ply(&data("tetra_binary.ply")).unwrap();
    assert_eq!(
        (d.positions.len(), d.indices.len(), d.normals.len()),
        (4, 4, 4)
    );
    assert_eq!(d.normals[3], [0.0, 0.0, 1.0]);
}

#[test]
fn truncated_binary_ply_names_the_byte_offset() {
    let e = raydiant::scene::import::load_ply(&data("tetra_truncated.ply"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tetra_truncated.ply") && e.contains("face") && e.contains("at byte"),
        "{e}"
    );
}

#[test]
fn malformed_obj_names_the_line() {
    let e = load_mesh(&data("bad_vertex.obj")).unwrap_err().to_string();
    assert!(e.contains("bad_vertex.obj") && e.contains("line 3"), "{e}");
    let e = load_mesh(&data("bad_index.obj")).unwrap_err().to_string();
    assert!(e.contains("bad_index.obj") && e.contains("line 4"), "{e}");
    let e = load_mesh(&data("nothere.ply")).unwrap_err().to_string();
    assert!(e.contains("nothere.ply"), "{e}");
    let e = load_mesh(&data("README.md")).unwrap_err().to_string();
    assert!(e.contains("unknown mesh format"), "{e}");
}

#[test]
fn instances_share_one_mesh() {
    let scene = common::scene("instances.toml");
    let meshes: Vec<_> = scene
        .objects()
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Mesh(m) => Some(m.clone()),
            _ => None,
        })
        .collect();
    assert!(meshes.len() >= 100, "hundreds of bunnies: {}", meshes.len());
    let distinct: std::collections::HashSet<*const raydiant::shape::Mesh> =
        meshes.iter().map(std::sync::Arc::as_ptr).collect();
    assert_eq!(distinct.len(), 1, "one mesh, shared");
}

#[test]
fn mesh_scene_renders_the_bunny() {
    let mut scene = common::scene("bunny.toml");
    scene.settings_mut().width = 64;
    scene.settings_mut().height = 48;
    let img = common::render_rgb8(&scene, 2, 16);
    // the bunny's clay colour (red > blue) fills the middle of the image
    let at = |x: usize, y: usize| {
        let i = 3 * (y * 64 + x);
        (img[i], img[i + 1], img[i + 2])
    };
    let (r, _, b) = at(32, 26);
    assert!(r > b + 20, "clay at the centre: {:?}", at(32, 26));
}

#[test]
fn image_texture_from_a_png_is_decoded_to_linear() {
    let dir = common::root().join("crates/raydiant/tests/data/golden");
    let scene = format!(
        "[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\nfov = 40\n\
         [image_texture.photo]\nfile = \"{}\"\n\
         [material.m]\ntexture = \"photo\"\n\
         [[quad]]\ncorner = [-1, -1, 0]\nedge_u = [2, 0, 0]\nedge_v = [0, 2, 0]\nmaterial = \"m\"\n",
        dir.join("whitted.png").display()
    );
    let s = raydiant::parse_scene(&scene, std::path::Path::new("inline.toml")).unwrap();
    let (w, h, rgb) = raydiant::read_rgb8(&dir.join("whitted.png")).unwrap();
    let tex = &s.materials().last().unwrap().color;
    // the centre of pixel (x, y): u = (x + 0.5) / w, v = 1 - (y + 0.5) / h
    let (x, y) = (37u32, 81u32);
    let c = tex.eval(raydiant::math::Vec2::new(
        (x as f32 + 0.5) / w as f32,
        1.0 - (y as f32 + 0.5) / h as f32,
    ));
    let want = raydiant::image_io::srgb_to_linear(rgb[3 * (y * w + x) as usize] as f32 / 255.0);
    assert!((c.x - want).abs() < 1e-5, "{} vs {want}", c.x);
    let e = raydiant::parse_scene(
        "[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\nfov = 40\n[image_texture.p]\nfile = \"nope.png\"\n[material.m]\ntexture = \"p\"\n",
        std::path::Path::new("inline.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("inline.toml:6:8") && e.contains("nope.png"),
        "{e}"
    );
}

#[test]
fn obj_and_mtl_that_tobj_would_misread_are_errors_not_panics() {
    // found by `fuzz/` (obj target): an index past the vertices read so far, as a relative index
    // whose arithmetic overflows inside tobj; an index of 0; an MTL colour of two numbers
    use raydiant::scene::import::{read_mtl, read_obj};
    let none = |_: &std::path::Path| read_mtl(b"");
    for (obj, needle) in [
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/-00709551615 3/1\n",
            "line 5",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "line 4"),
        ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "line 3"),
        ("v 0 0\n", "line 1"),
    ] {
        let e = read_obj(obj.as_bytes(), Path::new("m.obj"), &none)
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.obj") && e.contains(needle), "{obj:?}: {e}");
    }
    let obj = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
    let short = |_: &std::path::Path| read_mtl(b"newmtl red\nKd 1 0\n");
    assert!(read_obj(obj, Path::new("m.obj"), &short).is_err());
    let good = |_: &std::path::Path| read_mtl(b"newmtl red\nKd 1 0 0\n");
    let m = read_obj(obj, Path::new("m.obj"), &good).unwrap();
    assert_eq!(m.materials.len(), 1);
    assert_eq!(m.data.materials, vec![0]);
}
