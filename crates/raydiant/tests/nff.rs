//! Eric Haines' NFF scenes: every entity read onto the builder, the SPD's conventions (lights of
//! 1/sqrt(n), Ks as the mirror, gamma 1), and bad input at its line.

mod common;

use raydiant::math::Vec3;
use raydiant::shape::Shape;
use std::path::Path;

const VIEW: &str =
    "v\nfrom 0 -6 1\nat 0 0 0.5\nup 0 0 1\nangle 40\nhither 0.01\nresolution 48 32\n";

fn parse(src: &str) -> Result<raydiant::Scene, raydiant::Error> {
    raydiant::scene::nff::parse_nff(src, Path::new("s.nff"))
}

#[test]
fn every_entity_is_read() {
    // a concave floor (an L of 6 vertices), a patch, a sphere, a cylinder and a cone
    let src = format!(
        "# a comment\nb 0.1 0.2 0.3\n{VIEW}l 3 -3 4\nl -3 -3 4 1 0.5 0.25\nf 0.8 0.7 0.6 0.7 0.3 30 0 1\np 6\n-2 -2 0\n2 -2 0\n2 0 0\n0 0 0\n0 2 0\n-2 2 0\nf 1 0 0 0.8 0.2 10 0.5 1.5\npp 3\n-1 0 0.1 0 0 1\n1 0 0.1 0 0 1\n0 1 0.1 0 0 1\ns 0 0 1 0.5\nc 1 1 0 0.2 1 1 1 0.2\nc -1 1 0 0.3 -1 1 1 0.1\n"
    );
    let s = parse(&src).unwrap();
    let set = s.settings();
    assert_eq!((set.width, set.height, set.max_depth), (48, 32, 5));
    match s.background() {
        raydiant::scene::Background::Color(c) => assert_eq!(*c, Vec3::new(0.1, 0.2, 0.3)),
        other => panic!("{other:?}"),
    }
    // two lights sharing a unit: 1/sqrt(2) each, the second's colour kept; no falloff
    let lights: Vec<_> = s.lights().iter().collect();
    assert_eq!(lights.len(), 2);
    match lights[1] {
        raydiant::light::Light::Point {
            intensity, falloff, ..
        } => {
            let k = 1.0 / 2f32.sqrt();
            assert!((*intensity - Vec3::new(1.0, 0.5, 0.25) * k).length() < 1e-6);
            assert_eq!(*falloff, raydiant::light::Falloff::None);
        }
        other => panic!("{other:?}"),
    }
    let kinds: Vec<&str> = s.objects().iter().map(|o| o.shape.kind()).collect();
    assert_eq!(kinds.iter().filter(|k| **k == "sphere").count(), 1);
    assert_eq!(kinds.iter().filter(|k| **k == "cylinder").count(), 1);
    // meshes: the floor (flat), the red patch and cone (smooth): 4 floor triangles, 1 patch
    // triangle, 128 of the cone's
    let tris: Vec<usize> = s
        .objects()
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Mesh(m) => Some(m.triangle_count()),
            _ => None,
        })
        .collect();
    assert_eq!(tris.iter().sum::<usize>(), 4 + 1 + 128, "{tris:?}");
    // Ks is the highlight and the mirror; T the transmission, with shadows through it
    let red = s.materials().iter().find(|m| m.transmit.x > 0.0).unwrap();
    assert_eq!(
        (red.reflect.x, red.specular.x, red.ior, red.transmit_shadows),
        (0.2, 0.2, 1.5, true)
    );
    assert_eq!(red.ambient, 0.0);
    // it renders; where a camera ray misses everything the pixel is the background as it is
    // (gamma 1: 0.1 0.2 0.3 written as 26 51 77)
    let img = common::render_rgb8(&s, 1, 16);
    assert_eq!(&img[..3], &[26, 51, 77]);
}

#[test]
fn a_cone_is_its_facets_within_their_sagitta() {
    // a cone of base radius 1 to apex radius 0.25 over height 2, seen side on: the hit of a ray
    // toward its axis is on the analytic cone to within 64 facets' sagitta, 1 - cos(pi/64)
    let s = parse(&format!(
        "{VIEW}l 0 -5 5\nf 1 1 1 1 0 1 0 1\nc 0 0 0 1 0 0 2 0.25\n"
    ))
    .unwrap();
    for k in 0..20 {
        let z = 0.05 + k as f32 * 0.095;
        let r = raydiant::math::Ray::new(Vec3::new(0.3, -5.0, z), Vec3::Y);
        let h = s.intersect(&r, f32::INFINITY).expect("the cone");
        let want = 1.0 - 0.375 * z;
        let got = h.p.x.hypot(h.p.y);
        let sag = want * (1.0 - (std::f32::consts::PI / 64.0).cos());
        assert!(
            got <= want + 1e-5 && got >= want - sag - 1e-4,
            "z {z}: {got} vs {want}"
        );
        // the shading normal leans up the slope: (radial + 0.375 axis), normalised
        let n = (Vec3::new(h.p.x, h.p.y, 0.0).normalize() + Vec3::Z * 0.375).normalize();
        assert!(h.ns.dot(n) > 0.999, "{:?} vs {n:?}", h.ns);
    }
}

#[test]
fn bad_input_names_the_line() {
    for (src, at, what) in [
        (
            format!("{VIEW}q 1 2 3\n"),
            "s.nff:8:1",
            "unknown entity \"q\"",
        ),
        (
            format!("{VIEW}s 0 0 zero 1\n"),
            "s.nff:8:7",
            "expected a finite number, found \"zero\"",
        ),
        (
            format!("{VIEW}p 4\n0 0 0\n1 0 0\n1 1 0\n"),
            "s.nff:",
            "the file ends where p: a vertex should be",
        ),
        (
            format!("{VIEW}p 2\n0 0 0\n1 0 0\n"),
            "s.nff:8:3",
            "count of vertices from 3",
        ),
        (
            format!("{VIEW}p 3\n0 0 0\n1 0 0\n2 0 0\n"),
            "s.nff:8:1",
            "no area",
        ),
        (
            format!("{VIEW}f 1 1 1 1 0 1 0.5 0\n"),
            "s.nff:8:1",
            "index of refraction 0",
        ),
        (
            format!("{VIEW}c 0 0 0 1 0 0 0 1\n"),
            "s.nff:8:1",
            "the same point",
        ),
        ("s 0 0 0 1\n".to_string(), "s.nff:1:1", "no view"),
        (
            "v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangle 200\n".to_string(),
            "s.nff:5:1",
            "angle 200",
        ),
    ] {
        let e = parse(&src).unwrap_err().to_string();
        assert!(e.contains(at) && e.contains(what), "{src:?}: {e}");
    }
}

#[test]
fn mutated_files_read_or_fail_cleanly() {
    // bytes replaced, dropped and repeated at random: a scene or an error, never a panic
    let src = format!(
        "b 0.1 0.2 0.3\n{VIEW}l 3 -3 4\nf 0.8 0.7 0.6 0.7 0.3 30 0.5 1.5\np 6\n-2 -2 0\n2 -2 0\n2 0 0\n0 0 0\n0 2 0\n-2 2 0\npp 3\n-1 0 0.1 0 0 1\n1 0 0.1 0 0 1\n0 1 0.1 0 0 1\ns 0 0 1 0.5\nc 1 1 0 0.2 1 1 1 0.2\nc -1 1 0 0.3 -1 1 1 0.1\n"
    );
    let mut s = 0x0bad_5eed_1234_5678u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let alphabet = b" \n-.0123456789eEpfsvlcb#x";
    let (mut ok, mut n) = (0, 0);
    for _ in 0..3000 {
        let mut b = src.as_bytes().to_vec();
        for _ in 0..1 + next() % 4 {
            let i = (next() % b.len() as u64) as usize;
            match next() % 3 {
                0 => b[i] = alphabet[(next() % alphabet.len() as u64) as usize],
                1 => {
                    b.remove(i);
                }
                _ => {
                    let c = b[i];
                    b.insert(i, c);
                }
            }
        }
        let Ok(text) = String::from_utf8(b) else {
            continue;
        };
        n += 1;
        if let Ok(scene) = std::panic::catch_unwind(|| parse(&text)).expect("no panic") {
            ok += 1;
            let _ = scene.objects().len();
        }
    }
    assert!(n > 2000 && ok > 100, "{ok} of {n} read");
}

#[test]
fn a_file_renders_the_same_bytes_on_one_and_two_threads() {
    let s = raydiant::load_scene(
        &common::root().join("crates/raydiant/tests/data/nff/every-entity.nff"),
    )
    .unwrap();
    assert_eq!((s.settings().width, s.settings().height), (16, 16));
    common::assert_same_bytes_on_one_and_two_threads(&s);
}
