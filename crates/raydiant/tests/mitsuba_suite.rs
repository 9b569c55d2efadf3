//! The Mitsuba suite: small XML scenes written for the purpose, each rendered by raydiant and
//! judged against Mitsuba 3's own reference by Mitsuba's own regression criterion (its
//! `src/render/tests/test_renders.py`): `2,000,000 / pixels` samples a pixel with a box filter,
//! the mean compared in XYZ with the reference's mean by a z-test against the reference's
//! per-sample variance, `z = |mean - ref| sqrt(spp / max(var, 1e-4))`, each pixel and channel at
//! the Šidák-corrected level `1 - 0.99^(1 / pixels)`; a scene passes when at least 99.75% of its
//! pixels pass. The references (`suite/refs`) were made by `bench/mitsuba_suite_refs.py`.
//!
//! A few scenes run with the suite; all of them, with a table of pass rates:
//! `cargo test --release -p raydiant --test mitsuba_suite -- --ignored --nocapture`.

mod common;

use raydiant::RenderOptions;
use std::path::PathBuf;

fn suite() -> PathBuf {
    common::root().join("crates/raydiant/tests/data/mitsuba/suite")
}

/// Linear sRGB (D65) to CIE XYZ, the matrix Mitsuba's `Bitmap` converts with.
fn xyz(c: [f32; 3]) -> [f64; 3] {
    let [r, g, b] = c.map(f64::from);
    [
        0.412453 * r + 0.357580 * g + 0.180423 * b,
        0.212671 * r + 0.715160 * g + 0.072169 * b,
        0.019334 * r + 0.119193 * g + 0.950227 * b,
    ]
}

/// The complementary error function, `erfc(x) = 1 - erf(x)` for `x >= 0`, by the Chebyshev
/// fit of Numerical Recipes (`erfcc`: fractional error below 1.2e-7 everywhere), so the
/// two-sided p-value of a standard normal `z` is `erfc(z / sqrt 2)`.
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x);
    let poly = -1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398
                                + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    t * (-x * x + poly).exp()
}

/// One scene's outcome.
struct Outcome {
    pixels: usize,
    /// Pixels passing, counted as Mitsuba counts them: passing channels over 3.
    passed: f64,
    spp: u32,
    /// The smallest p-value and the Šidák level it is held to.
    min_p: f64,
    alpha: f64,
    /// Mean Y of raydiant's image over the reference's.
    mean_ratio: f64,
}

impl Outcome {
    fn passes(&self) -> bool {
        self.passed >= 0.9975 * self.pixels as f64
    }
}

fn z_test(name: &str) -> Outcome {
    let dir = suite();
    let read = |k: &str| {
        raydiant::image_io::read_exr(&dir.join("refs").join(format!("{name}.{k}.exr")))
            .unwrap_or_else(|e| panic!("{name}: the reference's {k}: {e}"))
    };
    let (ref_mean, ref_var) = (read("mean"), read("var"));
    let pixels = ref_mean.pixels.len();
    let spp = (2_000_000 / pixels) as u32;
    let params = [("spp".to_string(), spp.to_string())];
    let scene =
        raydiant::scene::mitsuba::mitsuba_builder(&dir.join(format!("{name}.xml")), &params)
            .and_then(|b| b.build())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(scene.settings().spp, spp, "{name}: spp from the parameter");
    let img = raydiant::render(&scene, &RenderOptions::default(), None)
        .expect("renders")
        .image;
    assert_eq!(
        (img.width, img.height),
        (ref_mean.width, ref_mean.height),
        "{name}: the image's size"
    );
    let alpha = 1.0 - 0.99f64.powf(1.0 / pixels as f64);
    let (mut passing, mut min_p, mut y, mut y_ref) = (0usize, 1.0f64, 0.0, 0.0);
    for ((c, m), v) in img.pixels.iter().zip(&ref_mean.pixels).zip(&ref_var.pixels) {
        let c = xyz(*c);
        for k in 0..3 {
            let var = f64::from(v[k]).max(1e-4);
            let z = (c[k] - f64::from(m[k])).abs() * (f64::from(spp) / var).sqrt();
            let p = erfc(z / std::f64::consts::SQRT_2);
            min_p = min_p.min(p);
            if p > alpha {
                passing += 1;
            }
        }
        y += c[1];
        y_ref += f64::from(m[1]);
    }
    Outcome {
        pixels,
        passed: passing as f64 / 3.0,
        spp,
        min_p,
        alpha,
        mean_ratio: y / y_ref,
    }
}

fn check(name: &str) {
    let o = z_test(name);
    assert!(
        o.passes(),
        "{name}: {:.2}% of pixels pass Mitsuba's z-test (99.75% needed; min p {:.2e} against {:.2e}; mean Y ratio {:.4})",
        100.0 * o.passed / o.pixels as f64,
        o.min_p,
        o.alpha,
        o.mean_ratio
    );
}

#[test]
fn the_erfc_fit_gives_known_p_values() {
    // two-sided p-values of the standard normal
    for (z, p) in [
        (0.0, 1.0),
        (1.0, 0.3173105),
        (1.959964, 0.05),
        (3.290527, 0.001),
    ] {
        let got = erfc(z / std::f64::consts::SQRT_2);
        assert!((got - p).abs() < 1e-6 * p.max(1e-3), "{z}: {got} {p}");
    }
}

#[test]
fn area_light_over_diffuse_surfaces() {
    check("area_diffuse");
}

/// One-sided BSDFs are black from behind; an emitter's own BSDF is black.
#[test]
fn one_sided_bsdfs_and_twosided() {
    check("twosided");
}

/// The linear form, and a very rough coating's transmittance (the smooth Fresnel terms are 5%
/// too bright here).
#[test]
fn plastic_and_rough_plastic() {
    check("plastic");
    check("roughplastic_ggx_rough");
}

/// Mitsuba's sphere parametrisation (the brushing follows its dp/du) and its named metals.
#[test]
fn anisotropic_conductor_on_mitsubas_sphere() {
    check("roughconductor_anisotropic");
}

/// Mitsuba's v runs down the image.
#[test]
fn bitmap_textures_the_right_way_up() {
    check("bitmap");
}

/// Beckmann microfacets through rough glass.
#[test]
fn beckmann_rough_dielectric() {
    check("roughdielectric_beckmann");
}

/// Every scene of the suite, with its pass rate.
#[test]
#[ignore = "the whole suite: run with --release -- --ignored --nocapture"]
fn the_whole_suite() {
    let mut names: Vec<String> = std::fs::read_dir(suite())
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "xml").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut failed = Vec::new();
    println!("| scene | spp | pixels passing | min p (level) | mean Y / Mitsuba's |");
    println!("| --- | --- | --- | --- | --- |");
    for name in &names {
        let o = z_test(name);
        println!(
            "| {name} | {} | {:.2}% {} | {:.1e} ({:.1e}) | {:.4} |",
            o.spp,
            100.0 * o.passed / o.pixels as f64,
            if o.passes() { "pass" } else { "FAIL" },
            o.min_p,
            o.alpha,
            o.mean_ratio
        );
        if !o.passes() {
            failed.push(name.clone());
        }
    }
    println!("{} of {} pass", names.len() - failed.len(), names.len());
    assert!(failed.is_empty(), "failing: {failed:?}");
}

/// Mitsuba's envmap: its orientation and to_world, bilinear texels with the first and last rows
/// at the poles, and a sampling density that matches them.
#[test]
fn environment_map_bilinear_and_turned() {
    check("envmap");
}

/// Mitsuba's normalmap: no light across the unbent normal, a bent normal facing away from the
/// viewer mirrored, and Estevez et al.'s shadowing term.
#[test]
fn normal_map_as_mitsuba_perturbs_its_bsdf() {
    check("normalmap");
}

/// Mitsuba's bumpmap: heights' slopes along dp/du and dp/dv tilt the normal, then the BSDF is
/// perturbed as for a normal map.
#[test]
fn bump_map_tilts_the_normal_by_the_heights_slopes() {
    check("bumpmap");
}

/// Mitsuba's specular_reflectance and specular_transmittance of glass, a pane and plastics
/// (raydiant's specular_tint and colour), a bitmap read raw as colour, and one decoded from
/// sRGB where it weighs a blend (Mitsuba decodes a bitmap whatever reads it).
#[test]
fn specular_tints_and_bitmap_encodings() {
    check("specular_tints");
}

/// Mitsuba's projector (its slide's orientation, proportions and 1 / cos^3) and a spot's
/// texture cast through its cone.
#[test]
fn projector_and_textured_spot() {
    check("projector");
}

/// Mitsuba's principled BSDF: its diffuse, retro-reflection, sheen, clear coat, tinted and
/// metallic specular, transmission, anisotropy and flatness.
#[test]
fn principled_bsdf() {
    check("principled");
}

/// Mitsuba's normalmap without its flip of normals facing away from the viewer or its
/// shadowing term.
#[test]
fn normal_map_without_flip_or_shadowing() {
    check("normalmap_options");
}

/// Mitsuba's near_clip and far_clip: a sphere opened by the near plane (its inside lit by a
/// point light), a floor cut and a wall hidden by the far one, the sky seen past them.
#[test]
fn clipping_planes() {
    check("clip");
}
