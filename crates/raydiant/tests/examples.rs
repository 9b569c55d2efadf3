//! The examples build what they say: `examples/spheres.rs`'s scene, rendered small, shows its
//! three spheres against the sky and the floor (a scene left uncommitted once rendered the
//! background alone).

#[path = "../examples/spheres.rs"]
mod spheres;

#[test]
fn the_spheres_example_renders_its_spheres() {
    let mut scene = spheres::build().unwrap();
    scene.settings.width = 96;
    scene.settings.height = 64;
    scene.settings.spp = 1;
    let img = raydiant::render(&scene, &raydiant::RenderOptions::default(), None)
        .unwrap()
        .image;
    // the centre of each sphere's image (glass, mirror and red from the left) against the sky
    let red = img.get(80, 30);
    assert!(
        red[0] > 2.0 * red[1] && red[0] > 2.0 * red[2],
        "red sphere: {red:?}"
    );
    let sky = img.get(48, 2);
    assert!(sky[2] > sky[0], "sky: {sky:?}");
    for x in [16, 48] {
        let p = img.get(x, 30);
        assert_ne!(p, img.get(x, 2), "sphere at x = {x} is the sky");
    }
    // the image differs from what the scene minus its objects renders
    let mut empty = spheres::build().unwrap();
    empty.objects.clear();
    empty.settings = scene.settings.clone();
    empty.commit();
    let bare = raydiant::render(&empty, &raydiant::RenderOptions::default(), None)
        .unwrap()
        .image;
    let differ = img
        .pixels
        .iter()
        .zip(&bare.pixels)
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > img.pixels.len() / 4, "{differ} pixels differ");
}

#[test]
fn an_uncommitted_scene_is_committed_by_render() {
    // objects and a light added after build's commit: render commits a copy
    let mut scene = spheres::build().unwrap();
    scene.settings.width = 32;
    scene.settings.height = 24;
    let before = raydiant::render(&scene, &raydiant::RenderOptions::default(), None)
        .unwrap()
        .image;
    let m = scene.materials.len() as u32 - 1;
    scene.objects.push(raydiant::scene::Object::new(
        raydiant::shape::Shape::Sphere(raydiant::shape::Sphere::new(
            raydiant::math::Vec3::new(0.0, 2.5, 0.0),
            0.8,
        )),
        m,
    ));
    assert!(scene.needs_commit());
    let after = raydiant::render(&scene, &raydiant::RenderOptions::default(), None)
        .unwrap()
        .image;
    assert_ne!(before, after, "the new sphere is in the picture");
}
