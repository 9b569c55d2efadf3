//! The film contract: a render split into parts (crops of the image, ranges of the sample
//! indices), rendered apart with any threads and tile sizes and merged in any order, is the
//! film of the whole render, bit for bit, for every integrator and both reconstructions.

mod common;

use raydiant::film::{Film, Filter, FilterMode, Part};
use raydiant::scene::IntegratorKind;
use raydiant::{RenderOptions, Scene};

/// The parts: three crops (one narrower than a tile, borders crossing the filter's reach) and,
/// where the integrator allows it, three ranges of samples.
fn parts(w: u32, h: u32, spp: u32, by_samples: bool) -> Vec<Part> {
    let crops = [[0, 0, w, 5], [0, 5, 3, h], [3, 5, w, h]];
    let ranges: Vec<std::ops::Range<u32>> = if by_samples {
        vec![0..1, 1..3, 3..spp]
    } else {
        std::iter::once(0..spp).collect()
    };
    crops
        .into_iter()
        .flat_map(|crop| {
            ranges.iter().map(move |samples| Part {
                crop,
                samples: samples.clone(),
            })
        })
        .collect()
}

fn check(scene: &Scene, by_samples: bool, what: &str) {
    let s = scene.settings();
    let (w, h, spp) = (s.width, s.height, s.spp);
    let whole = raydiant::render_part(
        scene,
        &RenderOptions::default(),
        &Part::whole(w, h, spp),
        None,
    )
    .unwrap_or_else(|e| panic!("{what}: {e}"));
    let mut films: Vec<Film> = parts(w, h, spp, by_samples)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let opts = RenderOptions {
                threads: Some(1 + k % 2),
                tile_size: [16, 3, 5][k % 3],
            };
            raydiant::render_part(scene, &opts, p, None)
                .unwrap_or_else(|e| panic!("{what} {p:?}: {e}"))
                .film
        })
        .collect();
    films.reverse();
    let mut merged = Film::new(w, h).unwrap();
    for f in &films {
        merged.merge(f).unwrap();
    }
    assert!(
        merged == whole.film,
        "{what}: the merged parts differ from the whole"
    );
    // and render()'s image is the film's
    let img = raydiant::render(scene, &RenderOptions::default(), None).unwrap();
    assert!(
        img.image.pixels == merged.image(spp),
        "{what}: render() differs"
    );
    assert!(
        img.image.mean()[1] > 0.0,
        "{what}: a black image proves nothing"
    );
}

#[test]
fn every_integrator_merges_crops_and_sample_ranges_into_the_same_bits() {
    for (kind, by_samples) in [
        (IntegratorKind::Path, true),
        (IntegratorKind::Whitted, true),
        (IntegratorKind::Photon, true),
        (IntegratorKind::Light, true),
        (IntegratorKind::Bdpt, true),
        (IntegratorKind::Vcm, true),
        (IntegratorKind::Sppm, false),
    ] {
        let mut scene = common::scene_at("cornell-box.toml", 13, 11, 5);
        let s = scene.settings_mut();
        s.integrator = kind;
        s.max_depth = 4;
        s.photons = 2000;
        check(&scene, by_samples, &format!("{kind:?}"));
    }
}

#[test]
fn wide_filters_and_both_reconstructions_merge_exactly() {
    for (filter, mode) in [
        (
            Filter::Gaussian {
                radius: 2.5,
                sigma: 0.8,
            },
            FilterMode::Splat,
        ),
        (
            Filter::Mitchell {
                radius: 2.0,
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            FilterMode::Splat,
        ),
        (Filter::Tent { radius: 1.5 }, FilterMode::Importance),
    ] {
        let mut scene = common::scene_at("materials.toml", 14, 9, 4);
        let s = scene.settings_mut();
        s.integrator = IntegratorKind::Path;
        s.filter = filter.clone();
        s.filter_mode = mode;
        check(&scene, true, &format!("{filter:?} {mode:?}"));
    }
}

#[test]
fn parts_outside_the_render_and_sample_ranges_of_sppm_are_errors() {
    let mut scene = common::scene_at("cornell-box.toml", 8, 8, 4);
    let opts = RenderOptions::default();
    for (part, want) in [
        (
            Part {
                crop: [0, 0, 9, 8],
                samples: 0..4,
            },
            "crop 0,0,9,8 is empty or outside the 8x8 image",
        ),
        (
            Part {
                crop: [4, 0, 4, 8],
                samples: 0..4,
            },
            "crop 4,0,4,8 is empty",
        ),
        (
            Part {
                crop: [0, 0, 8, 8],
                samples: 3..5,
            },
            "samples 3..5 is empty or outside the 4 samples",
        ),
    ] {
        let e = raydiant::render_part(&scene, &opts, &part, None).unwrap_err();
        assert!(e.to_string().contains(want), "{part:?}: {e}");
    }
    scene.settings_mut().integrator = IntegratorKind::Sppm;
    let part = Part {
        crop: [0, 0, 8, 8],
        samples: 0..2,
    };
    let e = raydiant::render_part(&scene, &opts, &part, None).unwrap_err();
    assert!(e.to_string().contains("splits by crop or tile only"), "{e}");
}
