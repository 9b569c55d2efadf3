//! CSG nodes in scenes: read from the scene file (children by name), rendered by every
//! integrator, closed meshes as solids, and the errors of a node that cannot be built.

mod common;

use raydiant::scene::IntegratorKind;
use std::path::Path;

const CAMERA: &str = "[camera]\nposition = [0, 0.5, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n";

fn scene(body: &str) -> Result<raydiant::Scene, raydiant::Error> {
    raydiant::parse_scene(&format!("{CAMERA}{body}"), Path::new("c.toml"))
}

fn error(body: &str) -> String {
    scene(body).unwrap_err().to_string()
}

/// A lit room (floor, a quad light) around `object`, a table or tables naming their material
/// `m`, in `integrator`.
fn lit(object: &str, integrator: IntegratorKind) -> raydiant::Scene {
    let src = format!(
        "{CAMERA}[render]\nresolution = [16, 16]\nspp = 16\nmax_depth = 4\n\n[material.m]\ntype = \"diffuse\"\ncolor = 0.7\n\n[material.glow]\ncolor = 0\ndiffuse = 0\nambient = 0\nemission = 4\n\n[[plane]]\npoint = [0, -1, 0]\nnormal = [0, 1, 0]\n\n{object}\n[[quad]]\nname = \"light\"\ncorner = [-1, 3, -1]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nmaterial = \"glow\"\n\n[[area_light]]\nobject = \"light\"\n"
    );
    let mut s = raydiant::parse_scene(&src, Path::new("lit.toml")).unwrap();
    s.settings_mut().integrator = integrator;
    s
}

#[test]
fn every_integrator_sees_a_ball_cut_by_csg_as_the_ball_it_is() {
    // a ball intersected with a larger box, joined with a smaller ball inside it, and less a
    // ball outside it: the same solid as the ball, so the same picture within the noise
    let csg = "[[sphere]]\nname = \"ball\"\ncenter = [0, 0, 0]\nradius = 1\n\n[[box]]\nname = \"big\"\nmin = [-2, -2, -2]\nmax = [2, 2, 2]\n\n[[sphere]]\nname = \"core\"\ncenter = [0.2, 0, 0]\nradius = 0.5\n\n[[sphere]]\nname = \"away\"\ncenter = [3, 0, 0]\nradius = 0.5\n\n[[csg]]\nname = \"kept\"\nop = \"intersection\"\nchildren = [\"ball\", \"big\"]\n\n[[csg]]\nname = \"joined\"\nop = \"union\"\nchildren = [\"kept\", \"core\"]\n\n[[csg]]\nop = \"difference\"\nchildren = [\"joined\", \"away\"]\nmaterial = \"m\"\n";
    let ball = "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n";
    for integrator in common::EVERY_INTEGRATOR {
        let a = lit(csg, integrator);
        assert_eq!(a.objects().len(), 3, "the children are part of the node");
        let (ia, ib) = (
            common::render_image(&a),
            common::render_image(&lit(ball, integrator)),
        );
        assert!(ia.mean()[1] > 0.0, "{integrator:?}");
        common::assert_means_within(&ia, &ib, 0.03);
        common::assert_same_bytes_on_one_and_two_threads(&a);
    }
}

#[test]
fn a_closed_mesh_is_a_solid_and_a_child_keeps_its_material() {
    use raydiant::math::{Color, Vec3};
    use raydiant::scene::{ObjectRef, ObjectSpec};
    use raydiant::shape::{CsgOp, Cuboid, MeshData, Shape, Sphere};
    // a cube as twelve triangles less a ball, against the analytic box less the same ball;
    // the ball's wall is red in both
    let picture = |mesh: bool| {
        let cam = raydiant::Camera::look_at(Vec3::new(1.5, 2.0, -4.0), Vec3::ZERO, Vec3::Y, 35.0)
            .unwrap();
        let mut b = common::builder(cam);
        let grey = common::material(
            &mut b,
            raydiant::material::Material {
                color: raydiant::texture::Texture::Constant(Color::splat(0.7)),
                ..Default::default()
            },
        );
        let red = common::material(
            &mut b,
            raydiant::material::Material {
                color: raydiant::texture::Texture::Constant(Color::new(0.8, 0.1, 0.1)),
                ..Default::default()
            },
        );
        let cube = if mesh {
            let p: Vec<[f32; 3]> = (0..8)
                .map(|i| {
                    [(i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32].map(|v| v - 0.5)
                })
                .collect();
            // two triangles a face, wound outward
            let quads = [
                [0, 2, 3, 1],
                [4, 5, 7, 6],
                [0, 1, 5, 4],
                [2, 6, 7, 3],
                [0, 4, 6, 2],
                [1, 3, 7, 5],
            ];
            let indices = quads
                .iter()
                .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
                .collect();
            let data = MeshData {
                positions: p,
                indices,
                ..Default::default()
            };
            let m = b
                .mesh(data, Vec::new(), &raydiant::scene::Location::in_code())
                .unwrap();
            common::add_object(&mut b, ObjectSpec::mesh(m))
        } else {
            common::add(
                &mut b,
                Shape::Cuboid(Cuboid::new(Vec3::splat(-0.5), Vec3::splat(0.5))),
                grey,
            )
        };
        let ball = common::add(
            &mut b,
            Shape::Sphere(Sphere::new(Vec3::new(0.3, 0.35, -0.3), 0.5)),
            red,
        );
        common::add_object(
            &mut b,
            ObjectSpec::csg(
                CsgOp::Difference,
                vec![ObjectRef::Id(cube), ObjectRef::Id(ball)],
            )
            .with_material(grey),
        );
        common::point_light(&mut b, Vec3::new(2.0, 4.0, -3.0), 30.0);
        let mut s = b.build().unwrap();
        (s.settings_mut().width, s.settings_mut().height) = (40, 40);
        common::render_image(&s)
    };
    let (a, b) = (picture(true), picture(false));
    let red = |img: &raydiant::Image| {
        img.pixels
            .iter()
            .filter(|p| p[0] > 0.1 && p[0] > 3.0 * p[1])
            .count()
    };
    assert!(
        red(&b) > 40,
        "the bite shows the ball's red wall: {}",
        red(&b)
    );
    let differ = common::pixels_differing(&a, &b, 0.02);
    assert!(differ <= 16, "{differ} of 1600 pixels differ");
}

#[test]
fn a_node_that_cannot_be_built_is_an_error_at_its_place() {
    let ball = |n: &str| format!("[[sphere]]\nname = \"{n}\"\ncenter = [0, 0, 0]\nradius = 1\n\n");
    // one child
    let e = error(&format!(
        "{}[[csg]]\nop = \"union\"\nchildren = [\"a\"]\n",
        ball("a")
    ));
    assert!(
        e.contains("c.toml:13:12") && e.contains("a union of 1 child"),
        "{e}"
    );
    // an unknown child, and an unknown op
    let e = error(&format!(
        "{}[[csg]]\nop = \"union\"\nchildren = [\"a\", \"b\"]\n",
        ball("a")
    ));
    assert!(
        e.contains("c.toml:13:18") && e.contains("csg: child \"b\" names no object"),
        "{e}"
    );
    let e = error(&format!(
        "{}{}[[csg]]\nop = \"xor\"\nchildren = [\"a\", \"b\"]\n",
        ball("a"),
        ball("b")
    ));
    assert!(e.contains("c.toml:17:6") && e.contains("xor"), "{e}");
    // an open surface
    let e = error(&format!(
        "{}[[disk]]\nname = \"d\"\ncenter = [0, 0, 0]\nnormal = [0, 1, 0]\nradius = 1\n\n[[csg]]\nop = \"difference\"\nchildren = [\"a\", \"d\"]\n",
        ball("a")
    ));
    assert!(
        e.contains("c.toml:19:18") && e.contains("child \"d\" is a disk, an open surface"),
        "{e}"
    );
    let e = error(&format!(
        "{}[[cylinder]]\nname = \"c\"\nbase = [0, 0, 0]\ntop = [0, 1, 0]\nradius = 1\ncapped = false\n\n[[csg]]\nop = \"union\"\nchildren = [\"a\", \"c\"]\n",
        ball("a")
    ));
    assert!(e.contains("uncapped cylinder"), "{e}");
    // a child of two nodes, and a node inside itself
    let e = error(&format!(
        "{}{}[[csg]]\nname = \"x\"\nop = \"union\"\nchildren = [\"a\", \"b\"]\n\n[[csg]]\nname = \"y\"\nop = \"union\"\nchildren = [\"a\", \"x\"]\n",
        ball("a"),
        ball("b")
    ));
    assert!(
        e.contains("child \"a\" is already part of csg \"x\""),
        "{e}"
    );
    let e = error(&format!(
        "{}[[csg]]\nname = \"x\"\nop = \"union\"\nchildren = [\"a\", \"y\"]\n\n[[csg]]\nname = \"y\"\nop = \"union\"\nchildren = [\"x\", \"a\"]\n",
        ball("a")
    ));
    assert!(
        e.contains("contains itself") || e.contains("already part of"),
        "{e}"
    );
    // a light naming a child: the node is the object
    let e = error(&format!(
        "[material.glow]\nemission = 1\n\n{}{}[[csg]]\nop = \"union\"\nchildren = [\"a\", \"b\"]\nmaterial = \"glow\"\n\n[[area_light]]\nobject = \"a\"\n",
        ball("a"),
        ball("b")
    ));
    assert!(
        e.contains("area light: object \"a\" is part of a CSG node"),
        "{e}"
    );
}

#[test]
fn an_open_mesh_in_a_node_is_an_error_that_counts_its_open_edges() {
    use raydiant::math::Vec3;
    use raydiant::scene::{ObjectRef, ObjectSpec};
    use raydiant::shape::{CsgOp, MeshData, Shape, Sphere};
    let cam =
        raydiant::Camera::look_at(Vec3::new(0.0, 0.0, -4.0), Vec3::ZERO, Vec3::Y, 35.0).unwrap();
    let mut b = common::builder(cam);
    let data = MeshData {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    };
    let m = b
        .mesh(data, Vec::new(), &raydiant::scene::Location::in_code())
        .unwrap();
    let sheet = common::add_object(&mut b, ObjectSpec::mesh(m));
    let ball = common::add_object(
        &mut b,
        ObjectSpec::new(Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0))),
    );
    common::add_object(
        &mut b,
        ObjectSpec::csg(
            CsgOp::Union,
            vec![ObjectRef::Id(ball), ObjectRef::Id(sheet)],
        ),
    );
    let e = b.build().unwrap_err().to_string();
    assert!(
        e.contains("a mesh with 4 edges on only one triangle"),
        "{e}"
    );
}

#[test]
fn the_example_scene_renders_the_same_bytes_on_one_and_two_threads() {
    let s = common::scene_at("csg.toml", 24, 16, 2);
    common::assert_same_bytes_on_one_and_two_threads(&s);
    assert!(common::render_image(&s).mean()[1] > 0.0);
}
