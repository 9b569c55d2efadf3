//! `cargo bench -p raydiant --bench render`: renders `scenes/whitted.toml` at 512x512 on 1 and 2
//! threads and reports rays per second (criterion's throughput is in rays: camera, secondary and
//! shadow rays together).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use raydiant::RenderOptions;
use std::path::Path;

fn whitted(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/whitted.toml");
    let mut scene = raydiant::load_scene(&path).expect("scene loads");
    scene.settings_mut().width = 512;
    scene.settings_mut().height = 512;
    let mut group = c.benchmark_group("whitted_512");
    group.sample_size(20);
    for threads in [1usize, 2] {
        let opts = RenderOptions {
            threads: Some(threads),
            ..RenderOptions::default()
        };
        let rays = raydiant::render(&scene, &opts, None)
            .unwrap()
            .stats
            .total_rays();
        group.throughput(Throughput::Elements(rays));
        group.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| raydiant::render(&scene, &opts, None).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, whitted);
criterion_main!(benches);
