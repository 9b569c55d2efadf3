//! Box-filters an OpenEXR image down by an integer factor:
//! `cargo run --release --example downsample_exr -- IN.exr FACTOR OUT.exr`
//! (how `tests/data/cornell-32.exr` was made from Tungsten's 1024x1024 reference).

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 4 {
        return Err("usage: downsample_exr IN.exr FACTOR OUT.exr".into());
    }
    let img = raydiant::image_io::read_exr(Path::new(&args[1]))?;
    let k: u32 = args[2].parse()?;
    let small = raydiant::image_io::downsample(&img, k);
    let out = raydiant::image_io::OutputSettings {
        encoding: raydiant::image_io::Encoding::Gamma(1.0),
        ..Default::default()
    };
    raydiant::write_image(&small, Path::new(&args[3]), &out)?;
    Ok(())
}
