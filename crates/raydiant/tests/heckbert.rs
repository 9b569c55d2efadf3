//! `scenes/heckbert.toml` reproduces the output of Heckbert's business-card program
//! (`../shared/seed/heckbert.c`, whose 32x32 output is committed as `tests/data/heckbert-c.ppm`):
//! no channel more than 2 of 255 off, except on at most 1% of the pixels.

mod common;

#[test]
fn heckbert_scene_matches_the_business_card_program() {
    let scene = common::scene("heckbert.toml");
    assert_eq!((scene.settings().width, scene.settings().height), (32, 32));
    let ours = common::render_rgb8(&scene, 2, 16);
    let reference = common::root().join("crates/raydiant/tests/data/heckbert-c.ppm");
    let (w, h, theirs) = raydiant::read_rgb8(&reference).unwrap();
    assert_eq!((w, h), (32, 32));
    let d = common::diff(&ours, &theirs, 2);
    assert!(
        d.outliers <= 0.01,
        "{:.2}% of pixels differ by more than 2 (max {})",
        d.outliers * 100.0,
        d.max
    );
}

#[test]
fn heckbert_check_can_fail() {
    // the same comparison with a wrong index of refraction must fail: the test has teeth
    let path = common::root().join("scenes/heckbert.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let inverted = text
        .replace("ior = 1.7", "ior = 0.5882353")
        .replace("ior = 1.2", "ior = 0.8333333");
    assert_ne!(text, inverted);
    let scene = raydiant::parse_scene(&inverted, &path).unwrap();
    let ours = common::render_rgb8(&scene, 1, 16);
    let reference = common::root().join("crates/raydiant/tests/data/heckbert-c.ppm");
    let (_, _, theirs) = raydiant::read_rgb8(&reference).unwrap();
    assert!(common::diff(&ours, &theirs, 2).outliers > 0.01);
}
