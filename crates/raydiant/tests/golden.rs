//! Golden images: the example scenes at a small resolution against references committed in
//! `tests/data/golden/`, compared by error statistics (not byte for byte, so a different
//! platform's float rounding at a silhouette does not fail them). `RAYDIANT_BLESS=1 cargo test`
//! rewrites the references after an intended change; look at them before committing.

mod common;

use std::path::PathBuf;

fn golden(name: &str, w: u32, h: u32) {
    let mut scene = common::scene(&format!("{name}.toml"));
    scene.settings_mut().width = w;
    scene.settings_mut().height = h;
    let ours = common::render_rgb8(&scene, 2, 16);
    let path: PathBuf =
        common::root().join(format!("crates/raydiant/tests/data/golden/{name}.png"));
    if std::env::var_os("RAYDIANT_BLESS").is_some() {
        let img = raydiant::Image {
            width: w,
            height: h,
            pixels: ours
                .chunks(3)
                .map(|p| [0, 1, 2].map(|k| p[k] as f32 / 255.0))
                .collect(),
        };
        let out = raydiant::image_io::OutputSettings {
            encoding: raydiant::image_io::Encoding::Gamma(1.0),
            ..Default::default()
        };
        raydiant::write_image(&img, &path, &out).unwrap();
    }
    let (rw, rh, reference) =
        raydiant::read_rgb8(&path).expect("reference image (RAYDIANT_BLESS=1 makes it)");
    assert_eq!((rw, rh), (w, h));
    let d = common::diff(&ours, &reference, 24);
    assert!(
        d.rmse < 2.0 && d.outliers < 0.005,
        "{name}: RMSE {:.2}, {:.2}% of pixels off by more than 24",
        d.rmse,
        d.outliers * 100.0
    );
}

#[test]
fn whitted_golden() {
    golden("whitted", 160, 120);
}

#[test]
fn shapes_golden() {
    golden("shapes", 160, 100);
}

#[test]
fn whitted_povray_golden() {
    golden("whitted-povray", 128, 128);
}

#[test]
fn golden_comparison_has_teeth() {
    // a mirror that stops reflecting must fail the whitted comparison
    let path = common::root().join("scenes/whitted.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let dull = text.replace("reflect = 0.7", "reflect = 0");
    assert_ne!(text, dull);
    let mut scene = raydiant::parse_scene(&dull, &path).unwrap();
    scene.settings_mut().width = 160;
    scene.settings_mut().height = 120;
    let ours = common::render_rgb8(&scene, 2, 16);
    let (_, _, reference) =
        raydiant::read_rgb8(&common::root().join("crates/raydiant/tests/data/golden/whitted.png"))
            .unwrap();
    let d = common::diff(&ours, &reference, 24);
    assert!(d.rmse >= 2.0 || d.outliers >= 0.005);
}
