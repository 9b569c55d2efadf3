//! The examples build what they say: `examples/spheres.rs`'s scene, rendered small, shows its
//! three spheres against the sky and the floor (a scene built in code once rendered the background
//! alone: its objects were added after the BVH was built).

#[path = "../examples/spheres.rs"]
mod spheres;

#[test]
fn the_spheres_example_renders_its_spheres() {
    let mut scene = spheres::build().unwrap();
    scene.settings_mut().width = 96;
    scene.settings_mut().height = 64;
    scene.settings_mut().spp = 1;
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
    // the image differs from what the scene minus its objects renders (the sky alone)
    let mut b = raydiant::scene::SceneBuilder::new(raydiant::scene::Location::in_code());
    b.camera = Some(scene.camera().clone());
    b.background = scene.background().clone();
    b.settings = scene.settings().clone();
    let bare = raydiant::render(
        &b.build().unwrap(),
        &raydiant::RenderOptions::default(),
        None,
    )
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
fn the_built_scene_holds_and_finds_everything_added() {
    // the builder is the only way to a scene, and its scene is ready: every object added is in
    // the BVH (a ray at each sphere's centre hits that sphere), every material and the light is
    // there
    let scene = spheres::build().unwrap();
    assert_eq!(scene.objects().len(), 4, "floor and three spheres");
    assert_eq!(scene.materials().len(), 5, "the default and four");
    assert_eq!(scene.lights().len(), 1);
    let eye = scene.camera().position;
    for (k, o) in scene.objects().iter().enumerate().skip(1) {
        let raydiant::shape::Shape::Sphere(s) = &o.shape else {
            panic!("object {k} is a sphere")
        };
        let ray = raydiant::math::Ray::new(eye, (s.center - eye).normalize());
        let hit = scene
            .intersect(&ray, f32::INFINITY)
            .expect("the sphere is hit");
        assert_eq!(hit.object as usize, k);
        assert_ne!(hit.material, 0, "its own material");
    }
}
