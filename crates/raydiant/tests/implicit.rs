//! Implicit surfaces typed into a scene file: read, rendered by every integrator, and their
//! errors placed at the character of the expression.

mod common;

use raydiant::scene::IntegratorKind;
use raydiant::RenderOptions;
use std::path::Path;

const CAMERA: &str = "[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n";

fn scene(implicit: &str) -> Result<raydiant::Scene, raydiant::Error> {
    raydiant::parse_scene(&format!("{CAMERA}{implicit}"), Path::new("i.toml"))
}

#[test]
fn an_error_in_the_expression_names_its_line_column_and_column_in_the_expression() {
    for (f, col, what) in [
        (
            "x^2 + w",
            12,
            "column 7 of the expression: unknown name \"w\"",
        ),
        (
            "x^2 + cot(y)",
            12,
            "column 7 of the expression: unknown function \"cot\"",
        ),
        (
            "x / (1 - 1)",
            8,
            "column 3 of the expression: division by zero",
        ),
        ("(x + y", 12, "column 7 of the expression: expected ')'"),
    ] {
        let src = format!("[[implicit]]\nf = \"{f}\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n");
        let e = scene(&src).unwrap_err().to_string();
        assert!(
            e.contains(&format!("i.toml:7:{col}")) && e.contains(what),
            "{f}: {e}"
        );
    }
    // without a box: the box is what makes a surface finite
    let e = scene("[[implicit]]\nf = \"x + y\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("i.toml:6:1") && e.contains("needs its box, `min` and `max`"),
        "{e}"
    );
    // a box with no volume
    let e = scene("[[implicit]]\nf = \"x\"\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no volume"), "{e}");
    // a parameter named as a variable
    let e =
        scene("[[implicit]]\nf = \"x\"\nparams = { y = 1 }\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n")
            .unwrap_err()
            .to_string();
    assert!(e.contains("\"y\" has the name of a variable"), "{e}");
}

#[test]
fn every_integrator_renders_an_implicit_surface_the_same_on_one_and_two_threads() {
    // a ball of radius 1 typed as an expression, against the analytic sphere, in each
    // integrator: the same picture within the noise
    let with = |shape: &str, integrator: IntegratorKind| {
        let src = format!(
            "{CAMERA}[render]\nresolution = [12, 12]\nspp = 16\nmax_depth = 3\n\n[material.m]\ntype = \"diffuse\"\ncolor = 0.7\n\n[material.glow]\ncolor = 0\ndiffuse = 0\nambient = 0\nemission = 4\n\n{shape}material = \"m\"\n\n[[quad]]\nname = \"light\"\ncorner = [-1, 3, -1]\nedge_u = [2, 0, 0]\nedge_v = [0, 0, 2]\nmaterial = \"glow\"\n\n[[area_light]]\nobject = \"light\"\n"
        );
        let mut s = raydiant::parse_scene(&src, Path::new("b.toml")).unwrap();
        s.settings_mut().integrator = integrator;
        s
    };
    let implicit = "[[implicit]]\nf = \"x^2 + y^2 + z^2 - 1\"\nmin = [-1.1, -1.1, -1.1]\nmax = [1.1, 1.1, 1.1]\n";
    let sphere = "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n";
    for integrator in common::EVERY_INTEGRATOR {
        let a = with(implicit, integrator);
        let b = with(sphere, integrator);
        let img = |s: &raydiant::Scene| {
            raydiant::render(s, &RenderOptions::default(), None)
                .unwrap()
                .image
        };
        let (ia, ib) = (img(&a), img(&b));
        assert!(ia.mean()[1] > 0.0, "{integrator:?}");
        // the same sample numbers and nearly the same hits: nearly the same image
        common::assert_means_within(&ia, &ib, 0.03);
        common::assert_same_bytes_on_one_and_two_threads(&a);
    }
}

#[test]
fn the_example_scene_of_implicit_surfaces_renders() {
    let s = common::scene_at("implicit.toml", 16, 10, 1);
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    assert!(img.mean()[1] > 0.0);
}

#[test]
fn a_signed_distance_function_is_sphere_traced_and_its_bound_checked() {
    // a rounded box (Quilez's distance) smoothly joined to a ball, sphere traced: the same
    // picture as the same surface found by interval bisection
    let f = "smin(length(max(abs(x) - 0.5, 0), max(abs(y) - 0.5, 0), max(abs(z) - 0.5, 0)) - 0.1, length(x - 0.7, y - 0.5, z) - 0.4, 0.2)";
    let table = |kind: &str| {
        format!("[render]\nresolution = [24, 24]\n\n[[{kind}]]\nf = \"{f}\"\nmin = [-1, -1, -1]\nmax = [1.2, 1.1, 1]\n\n[[point_light]]\nposition = [2, 3, -4]\nintensity = 30\n")
    };
    let img = |kind: &str| {
        raydiant::render(
            &scene(&table(kind)).unwrap(),
            &RenderOptions::default(),
            None,
        )
        .unwrap()
        .image
    };
    let (a, b) = (img("sdf"), img("implicit"));
    let differ = common::pixels_differing(&a, &b, 0.02);
    assert!(differ <= 6, "{differ} of 576 pixels differ");
    assert!(a.mean()[1] > 0.01, "{:?}", a.mean());
    // a function that is not a distance bound of its lipschitz: an error at the table
    let e =
        scene("[[sdf]]\nf = \"3*(length(x, y, z) - 0.5)\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\n")
            .unwrap_err()
            .to_string();
    assert!(
        e.contains("i.toml:6:1") && e.contains("not a distance bound of lipschitz 1"),
        "{e}"
    );
}

#[test]
fn an_implicit_surface_named_as_an_area_light_is_an_error_that_says_why() {
    let src = "[material.glow]\nemission = 1\n\n[[implicit]]\nname = \"shell\"\nf = \"x^2 + y^2 + z^2 - 1\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\nmaterial = \"glow\"\n\n[[area_light]]\nobject = \"shell\"\n";
    let e = scene(src).unwrap_err().to_string();
    assert!(
        e.contains("i.toml:17:10") && e.contains("\"shell\" is an implicit: area lights are"),
        "{e}"
    );
    assert!(e.contains("pick points uniformly by area"), "{e}");
}
