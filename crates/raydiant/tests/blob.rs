//! Blobs in scenes: read from the scene file, rendered by the integrators, moved over the
//! shutter, and what cannot make a surface an error at its table.

mod common;

use raydiant::scene::IntegratorKind;
use raydiant::RenderOptions;
use std::path::Path;

const CAMERA: &str = "[camera]\nposition = [0, 0, -6]\nlook_at = [0, 0, 0]\nfov = 40\n\n";

#[test]
fn a_one_component_blob_renders_as_its_sphere_in_every_integrator() {
    // strength 2, radius 1.5, threshold 0.5: the sphere of radius 1.5 sqrt(1 - sqrt(1/4)) = 1.0607
    let with = |shape: &str, integrator: IntegratorKind| {
        let src = format!(
            "{CAMERA}[render]\nresolution = [12, 12]\nspp = 16\nmax_depth = 3\n\n[material.m]\ntype = \"diffuse\"\ncolor = 0.7\n\n[material.glow]\ncolor = 0\ndiffuse = 0\nambient = 0\nemission = 4\n\n{shape}material = \"m\"\n\n[[quad]]\nname = \"light\"\ncorner = [-1, 3, -1]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nmaterial = \"glow\"\n\n[[area_light]]\nobject = \"light\"\n"
        );
        let mut s = raydiant::parse_scene(&src, Path::new("b.toml")).unwrap();
        s.settings_mut().integrator = integrator;
        raydiant::render(&s, &RenderOptions::default(), None)
            .unwrap()
            .image
    };
    let blob = "[[blob]]\nthreshold = 0.5\ncomponents = [{ center = [0, 0, 0], radius = 1.5, strength = 2 }]\n";
    let sphere = "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1.0606602\n";
    for integrator in [
        IntegratorKind::Whitted,
        IntegratorKind::Path,
        IntegratorKind::Bdpt,
    ] {
        let (a, b) = (with(blob, integrator), with(sphere, integrator));
        assert!(a.mean()[1] > 0.0, "{integrator:?}");
        common::assert_means_within(&a, &b, 0.02);
    }
}

#[test]
fn a_blob_that_cannot_reach_its_threshold_is_an_error_at_its_table() {
    for (blob, what) in [
        (
            "threshold = 0.5\ncomponents = [{ center = [0, 0, 0], radius = 1, strength = -1 }]\n",
            "no component of positive strength",
        ),
        (
            "threshold = 0\ncomponents = []\n",
            "expected a positive number, found 0",
        ),
    ] {
        let src = format!("{CAMERA}[[blob]]\n{blob}");
        let e = raydiant::parse_scene(&src, Path::new("b.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.toml:6:1") || e.contains("b.toml:7"), "{e}");
        assert!(e.contains(what), "{blob}: {e}");
    }
}
