//! Property tests of the BVH: its closest hit equals brute force over random meshes and rays, any-hit
//! agrees with closest-hit about occlusion, and the same holds for transformed instances in a scene.

use proptest::prelude::*;
use raydiant::math::{Ray, Transform, Vec3};
use raydiant::scene::{Location, ObjectSpec, SceneBuilder};
use raydiant::shape::{Mesh, MeshData, Triangle};
use raydiant::Camera;

fn v3() -> impl Strategy<Value = [f32; 3]> {
    [-4.0f32..4.0, -4.0f32..4.0, -4.0f32..4.0]
}

fn edge() -> impl Strategy<Value = [f32; 3]> {
    [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0]
}

/// A soup of 1 to 300 triangles, each within a unit of its first vertex.
fn soup() -> impl Strategy<Value = MeshData> {
    prop::collection::vec((v3(), edge(), edge()), 1..300).prop_map(|tris| {
        let mut d = MeshData::default();
        for (a, e1, e2) in tris {
            let b = d.positions.len() as u32;
            d.positions.push(a);
            d.positions.push([a[0] + e1[0], a[1] + e1[1], a[2] + e1[2]]);
            d.positions.push([a[0] + e2[0], a[1] + e2[1], a[2] + e2[2]]);
            d.indices.push([b, b + 1, b + 2]);
        }
        d
    })
}

fn rays() -> impl Strategy<Value = Vec<([f32; 3], [f32; 3])>> {
    prop::collection::vec((v3().prop_map(|o| o.map(|x| x * 2.0)), v3()), 64)
}

/// The rays as unit-direction rays, leaving out near-zero directions.
fn unit_rays(rays: Vec<([f32; 3], [f32; 3])>) -> impl Iterator<Item = Ray> {
    rays.into_iter().filter_map(|(o, d)| {
        let d = Vec3::from(d);
        (d.length() >= 1e-3).then(|| Ray::new(Vec3::from(o), d.normalize()))
    })
}

/// The nearest `t` over every triangle, by testing them all.
fn brute_force(tris: &[Triangle], ray: &Ray) -> Option<f32> {
    tris.iter()
        .filter_map(|t| t.hit(ray, f32::INFINITY).map(|c| c.t))
        .min_by(f32::total_cmp)
}

fn triangles(d: &MeshData) -> Vec<Triangle> {
    d.indices
        .iter()
        .map(|i| {
            let [a, b, c] = i.map(|k| Vec3::from(d.positions[k as usize]));
            Triangle::new(a, b, c)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn closest_hit_equals_brute_force(data in soup(), rays in rays()) {
        let tris = triangles(&data);
        let mesh = Mesh::new(data);
        for ray in unit_rays(rays) {
            let brute = brute_force(&tris, &ray);
            let got = mesh.hit(&ray, f32::INFINITY).map(|c| c.t);
            prop_assert_eq!(brute, got);
            // any-hit agrees with closest-hit about occlusion, before and beyond the hit
            prop_assert_eq!(mesh.occluded(&ray, f32::INFINITY), got.is_some());
            if let Some(t) = got {
                prop_assert!(!mesh.occluded(&ray, t * 0.999));
            }
        }
    }

    #[test]
    fn transformed_instances_equal_brute_force(
        data in soup(),
        rays in rays(),
        moves in prop::collection::vec((v3(), -180.0f32..180.0, 0.3f32..2.0), 1..6),
    ) {
        let tris = triangles(&data);
        let cam = Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0).unwrap();
        let here = Location::in_code();
        let mut b = SceneBuilder::new(here.clone());
        b.camera = Some(cam);
        // one mesh, placed by every object (instances)
        let mesh = b.mesh(data, Vec::new(), &here).unwrap();
        let mut world: Vec<Triangle> = Vec::new();
        for (t, deg, s) in &moves {
            let a = glam::Affine3A::from_translation(glam::Vec3::from(*t))
                * glam::Affine3A::from_axis_angle(glam::Vec3::new(1.0, 2.0, 3.0).normalize(), deg.to_radians())
                * glam::Affine3A::from_scale(glam::Vec3::splat(*s));
            let tr = Transform::new(a).unwrap();
            b.object(ObjectSpec::mesh(mesh).with_transform(tr), &here).unwrap();
            world.extend(tris.iter().map(|x| Triangle::new(tr.point(x.a), tr.point(x.b), tr.point(x.c))));
        }
        let scene = b.build().unwrap();
        // how close barycentrics (u, v) are to an edge of their triangle
        let edge_distance = |u: f32, v: f32| u.min(v).min(1.0 - u - v);
        for ray in unit_rays(rays) {
            let brute = brute_force(&world, &ray);
            let hit = scene.intersect(&ray, f32::INFINITY);
            let got = hit.map(|h| h.t);
            // a ray grazing an edge may fall either way after the transform's rounding (and then
            // find a farther triangle, or none): where the two disagree, the nearer hit must lie
            // within a hair of an edge of its triangle
            let brute_grazes = |a: f32| {
                let c = world
                    .iter()
                    .filter_map(|t| t.hit(&ray, f32::INFINITY))
                    .find(|c| c.t == a)
                    .unwrap();
                edge_distance(c.u, c.v) < 1e-4
            };
            // (a mesh hit without uv reports its barycentrics as uv)
            let scene_grazes = || hit.is_some_and(|h| edge_distance(h.uv.x, h.uv.y) < 1e-4);
            match (brute, got) {
                (None, None) => {}
                (Some(a), Some(b)) if (a - b).abs() <= 1e-3 * a.max(1.0) => {}
                (Some(a), Some(b)) if a < b => prop_assert!(brute_grazes(a), "{} vs {}", a, b),
                (Some(a), None) => prop_assert!(brute_grazes(a), "brute {} vs scene None", a),
                (a, b) => prop_assert!(scene_grazes(), "brute {:?} vs scene {:?}", a, b),
            }
            prop_assert_eq!(scene.occluded(&ray, f32::INFINITY, None), got.is_some());
        }
    }
}
