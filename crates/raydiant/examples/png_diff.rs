//! The share of pixels of two 8-bit images (PNG, PPM) whose channels all lie within `N`/255 of
//! each other, and the largest difference: `cargo run --release --example png_diff -- A.png
//! B.png [N]` (N = 8 by default; `bench/shapes_vs_povray.sh` judges raydiant against POV-Ray by it).

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: png_diff A.png B.png [N]".into());
    }
    let (wa, ha, a) = raydiant::read_rgb8(Path::new(&args[1]))?;
    let (wb, hb, b) = raydiant::read_rgb8(Path::new(&args[2]))?;
    if (wa, ha) != (wb, hb) {
        return Err(format!("{wa}x{ha} against {wb}x{hb}").into());
    }
    let n: u8 = args.get(3).map_or(Ok(8), |s| s.parse())?;
    let (mut within, mut max) = (0usize, 0u8);
    for (p, q) in a.chunks(3).zip(b.chunks(3)) {
        let d = (0..3).map(|k| p[k].abs_diff(q[k])).max().unwrap_or(0);
        max = max.max(d);
        within += (d <= n) as usize;
    }
    let share = within as f64 / (a.len() / 3).max(1) as f64;
    println!(
        "within {n}/255: {:.2}% of pixels; largest difference {max}/255",
        100.0 * share
    );
    Ok(())
}
