//! Images in memory and on disk: linear RGB in `f32`, written as PNG (8-bit, through exposure, a
//! tone mapper and the output encoding), PPM (binary P6, likewise), or the linear values themselves
//! as OpenEXR (32-bit float) or Radiance HDR, chosen by the file's extension. A file is written under a temporary name and renamed, so a failed
//! run never leaves a broken image behind.

use crate::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A linear RGB image, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB, row by row from the top, `width * height` of them.
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// The pixel at column `x`, row `y` (from the top left).
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// 8-bit RGB, through exposure, the tone mapper and the output encoding.
    pub fn to_rgb8(&self, out: &OutputSettings) -> Vec<u8> {
        let scale = exposure_scale(out.exposure);
        let steps = Steps::new(out.encoding);
        let mut bytes = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for v in tonemap(p.map(|v| saturate(v * scale)), out.tonemap) {
                bytes.push(steps.encode(v));
            }
        }
        bytes
    }

    /// Mean of each channel.
    pub fn mean(&self) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for p in &self.pixels {
            for k in 0..3 {
                m[k] += p[k] as f64;
            }
        }
        m.map(|v| v / self.pixels.len().max(1) as f64)
    }
}

/// How linear values become 8-bit pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Encoding {
    /// The sRGB transfer curve (the standard for PNG).
    Srgb,
    /// `v^(1/gamma)`; `gamma = 1` writes linear values.
    Gamma(f32),
}

/// How the image is written.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSettings {
    /// File to write when none is given on the command line.
    pub file: Option<std::path::PathBuf>,
    /// Multiply by `2^exposure` before encoding.
    pub exposure: f32,
    /// How values above 1 are brought into range for 8-bit files.
    pub tonemap: Tonemap,
    /// The transfer curve for 8-bit files.
    pub encoding: Encoding,
}

impl Default for OutputSettings {
    fn default() -> OutputSettings {
        OutputSettings {
            file: None,
            exposure: 0.0,
            tonemap: Default::default(),
            encoding: Encoding::Srgb,
        }
    }
}

/// The largest `|exposure|` the output accepts (`docs/scene-format.md`): `2^64` keeps every
/// scale finite and far from `f32`'s limits.
pub const MAX_EXPOSURE: f32 = 64.0;

/// `2^exposure`, with the exposure held to `[-MAX_EXPOSURE, MAX_EXPOSURE]`.
pub(crate) fn exposure_scale(exposure: f32) -> f32 {
    if exposure.is_finite() {
        exposure.clamp(-MAX_EXPOSURE, MAX_EXPOSURE).exp2()
    } else {
        1.0
    }
}

/// A linear value as it may be written: NaN becomes 0, negative values 0, and values past
/// `f32::MAX` (an exposure's overflow) `f32::MAX`, so no file holds NaN, infinity or a negative.
#[inline]
fn saturate(v: f32) -> f32 {
    if v > 0.0 {
        v.min(f32::MAX)
    } else {
        0.0
    }
}

/// How linear radiance is brought into `[0, 1]` for an 8-bit image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemap {
    /// Values above 1 clip.
    #[default]
    Clamp,
    /// `x / (1 + x)` on each channel (Reinhard et al. 2002).
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve: `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`.
    Aces,
}

crate::names::named!(Tonemap, "tone mapper" {
    Clamp = "clamp",
    Reinhard = "reinhard",
    Aces = "aces",
});

/// Applies a tone mapper to linear RGB.
pub fn tonemap(c: [f32; 3], t: Tonemap) -> [f32; 3] {
    match t {
        Tonemap::Clamp => c,
        Tonemap::Reinhard => c.map(|x| if x > 0.0 { x / (1.0 + x) } else { 0.0 }),
        Tonemap::Aces => c.map(|x| {
            let x = x.max(0.0);
            (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
        }),
    }
}

/// The sRGB transfer curve: linear below 0.0031308, then `1.055 v^(1/2.4) - 0.055`.
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`linear_to_srgb`].
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

#[inline]
fn encode(v: f32, enc: Encoding) -> u8 {
    if !(v > 0.0) {
        return 0; // also NaN
    }
    let e = match enc {
        Encoding::Srgb => linear_to_srgb(v.min(1.0)),
        Encoding::Gamma(1.0) => v,
        Encoding::Gamma(g) => v.min(1.0).powf(1.0 / g),
    };
    (e.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// [`encode`] as a table: the least value that encodes to each byte from 1 to 255. `encode` is
/// monotone, so a value's byte is the number of steps at or below it, the same byte `encode`
/// gives (a test compares them): the transfer curve was 12% of a 1 spp Whitted render's
/// instructions (`whitted-povray.toml`), a `powf` and a rounding for each channel of each pixel.
/// The count starts from a second table, indexed by a float's top 16 bits (its exponent and 7
/// bits of mantissa), of the steps at or below the least float with those bits; where no such
/// bucket holds more than one step (sRGB's steps are all wider than its buckets), one
/// comparison finishes it. A binary search over the steps took 8 unpredictable branches a
/// channel: 6% of the render's time at 1024x1024.
struct Steps {
    edges: [f32; 255],
    /// For each bucket of floats in `[0, 1)` (`bits >> BUCKET_SHIFT`): the steps at or below
    /// its least float.
    start: Vec<u8>,
    /// Whether every bucket holds at most one step above its least float.
    one_each: bool,
}

/// A float's bucket in [`Steps`] is its bits shifted right by this.
const BUCKET_SHIFT: u32 = 16;

impl Steps {
    fn new(enc: Encoding) -> Steps {
        let edges: [f32; 255] = std::array::from_fn(|k| {
            // the least positive float (by bits: they order as the floats) encoding to k + 1 or
            // more; every value above 1 encodes to 255, so the search ends at 1
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if encode(f32::from_bits(mid), enc) as usize > k {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            f32::from_bits(hi)
        });
        let buckets = (1.0f32.to_bits() >> BUCKET_SHIFT) as usize;
        let least = |b: usize| f32::from_bits((b as u32) << BUCKET_SHIFT);
        let start: Vec<u8> = (0..buckets)
            .map(|b| edges.partition_point(|&t| t <= least(b)) as u8)
            .collect();
        let one_each = (0..buckets).all(|b| {
            // the steps below the next bucket's least float, less those at or below this one's
            edges.partition_point(|&t| t < least(b + 1)) - start[b] as usize <= 1
        });
        Steps {
            edges,
            start,
            one_each,
        }
    }

    #[inline]
    fn encode(&self, v: f32) -> u8 {
        if !(v > 0.0) {
            return 0; // also NaN
        }
        let Some(&k) = self.start.get((v.to_bits() >> BUCKET_SHIFT) as usize) else {
            return 255; // 1 and above (every step is at most 1)
        };
        let mut k = k as usize;
        if self.one_each {
            k += self.edges.get(k).is_some_and(|&t| t <= v) as usize;
        } else {
            while self.edges.get(k).is_some_and(|&t| t <= v) {
                k += 1;
            }
        }
        k as u8
    }
}

/// A path's extension in lower case, if it has one.
pub fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
}

/// The image formats raydiant writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PNG, 8-bit sRGB (or the chosen encoding).
    Png,
    /// Binary PPM (P6), 8-bit.
    Ppm,
    /// OpenEXR, 32-bit float linear RGB.
    Exr,
    /// Radiance HDR (RGBE), linear.
    Hdr,
}

impl Format {
    /// The format for a path's extension.
    pub fn from_path(path: &Path) -> Result<Format, Error> {
        let ext = crate::image_io::extension(path);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("ppm") => Ok(Format::Ppm),
            Some("exr") => Ok(Format::Exr),
            Some("hdr") => Ok(Format::Hdr),
            other => Err(Error::Options(format!(
                "{}: unknown image format {:?}: use .png, .ppm, .exr or .hdr",
                path.display(),
                other.unwrap_or("")
            ))),
        }
    }
}

/// Checks, before a long render, that `path` has a known extension, that writing it would
/// replace none of `inputs` (the files the scene was read from) nor a file the user may not
/// write, and that its folder can be written to (by creating and removing the temporary file the
/// image will be written to).
pub fn check_output_path(path: &Path, inputs: &[PathBuf]) -> Result<(), Error> {
    Format::from_path(path)?;
    crate::files::check_output_target(path, inputs)?;
    let tmp = temp_path(path);
    std::fs::File::create(&tmp).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes an OpenEXR file of one layer of `channels` (any order: they are sorted by name as the
/// format wants), ZIP-compressed scanlines in increasing order (so the same image is the same
/// bytes, however the compression's threads finish), atomically: under a temporary name,
/// renamed into place.
pub(crate) fn write_exr_channels(
    path: &Path,
    (w, h): (u32, u32),
    channels: Vec<exr::prelude::AnyChannel<exr::prelude::FlatSamples>>,
    attrs: exr::prelude::LayerAttributes,
) -> Result<(), Error> {
    use exr::prelude::{AnyChannels, Layer, WritableImage};
    let layer = Layer::new(
        (w as usize, h as usize),
        attrs,
        exr::image::Encoding {
            compression: exr::compression::Compression::ZIP16,
            blocks: exr::image::Blocks::ScanLines,
            line_order: exr::meta::attribute::LineOrder::Increasing,
        },
        AnyChannels::sort(channels.into()),
    );
    let tmp = temp_path(path);
    let io_err = |error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    crate::files::check_output_target(path, &[])?;
    let written = exr::prelude::Image::from_layer(layer)
        .write()
        .to_file(&tmp)
        .map_err(|e| match e {
            exr::error::Error::Io(error) => io_err(error),
            other => Error::Internal(format!("{}: {other}", path.display())),
        });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(io_err)
}

/// A file beside `path`, named by `path`'s stem followed by `tail` (`beside("a/x.png",
/// ".checkpoint.exr")` is `a/x.checkpoint.exr`): where the files written with an image go.
pub fn beside(path: &Path, tail: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|x| x.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}{tail}"))
}

/// Where an AOV goes when the image is not OpenEXR: `NAME.AOV.exr` beside it.
pub fn aov_path(image: &Path, aov: crate::aov::Aov) -> PathBuf {
    beside(image, &format!(".{}.exr", aov.name()))
}

/// Writes `image` and its AOVs: into one OpenEXR file as named layers (`R`, `G`, `B` and
/// `albedo.R`, `normal.X`, ...) where `path` is `.exr`, else the image in its format and each
/// AOV as its own OpenEXR file ([`aov_path`]). The AOVs are data: no exposure, and values as
/// they are. The files written, in order.
pub fn write_image_and_aovs(
    image: &Image,
    aovs: &[crate::aov::AovImage],
    path: &Path,
    out: &OutputSettings,
) -> Result<Vec<PathBuf>, Error> {
    use exr::prelude::{AnyChannel, FlatSamples, LayerAttributes};
    let plane = |name: &str, v: Vec<f32>| AnyChannel::new(name, FlatSamples::F32(v));
    // an AOV's channels, named as its layer's
    let planes = |a: &crate::aov::AovImage| -> Vec<AnyChannel<FlatSamples>> {
        let names = a.aov.channels().iter();
        names
            .zip(&a.planes)
            .map(|(n, v)| plane(n, v.clone()))
            .collect()
    };
    let size = (image.width, image.height);
    if aovs.is_empty() || Format::from_path(path)? != Format::Exr {
        write_image(image, path, out)?;
        let mut written = vec![path.to_path_buf()];
        for a in aovs {
            let p = aov_path(path, a.aov);
            write_exr_channels(&p, size, planes(a), LayerAttributes::named(a.aov.name()))?;
            written.push(p);
        }
        return Ok(written);
    }
    let scale = exposure_scale(out.exposure);
    let mut channels: Vec<_> = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(k, n)| {
            plane(
                n,
                image
                    .pixels
                    .iter()
                    .map(|p| saturate(p[k] * scale))
                    .collect(),
            )
        })
        .collect();
    for a in aovs {
        channels.extend(planes(a));
    }
    write_exr_channels(path, size, channels, LayerAttributes::default())?;
    Ok(vec![path.to_path_buf()])
}

/// Writes `image` to `path` in the format its extension names.
pub fn write_image(image: &Image, path: &Path, out: &OutputSettings) -> Result<(), Error> {
    let format = Format::from_path(path)?;
    let tmp = temp_path(path);
    let io_err = |error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    // an encoder's failure to write is the output's fault (a full disk: exit 2); any other
    // failure of an encoder on an image raydiant made is its own (exit 1)
    let img_err = |e: image::ImageError| match e {
        image::ImageError::IoError(error) => io_err(error),
        other => Error::Internal(format!("{}: {other}", path.display())),
    };
    crate::files::check_output_target(path, &[])?;
    let scale = exposure_scale(out.exposure);
    let linear = |i: usize| image.pixels[i].map(|v| saturate(v * scale));
    let result = (|| -> Result<(), Error> {
        if format == Format::Exr {
            let w = image.width as usize;
            exr::prelude::write_rgb_file(&tmp, w, image.height as usize, |x, y| {
                let p = linear(y * w + x);
                (p[0], p[1], p[2])
            })
            .map_err(|e| match e {
                exr::error::Error::Io(error) => io_err(error),
                other => Error::Internal(format!("{}: {other}", path.display())),
            })?;
            return std::fs::rename(&tmp, path).map_err(io_err);
        }
        let file = std::fs::File::create(&tmp).map_err(io_err)?;
        let mut w = std::io::BufWriter::new(file);
        let rgb = || image.to_rgb8(out);
        match format {
            Format::Exr => unreachable!("written above"),
            Format::Hdr => {
                let px: Vec<image::Rgb<f32>> = (0..image.pixels.len())
                    .map(|i| image::Rgb(linear(i)))
                    .collect();
                image::codecs::hdr::HdrEncoder::new(&mut w)
                    .encode(&px, image.width as usize, image.height as usize)
                    .map_err(img_err)?;
            }
            Format::Png => {
                let rgb = rgb();
                let enc = image::codecs::png::PngEncoder::new(&mut w);
                image::ImageEncoder::write_image(
                    enc,
                    &rgb,
                    image.width,
                    image.height,
                    image::ExtendedColorType::Rgb8,
                )
                .map_err(img_err)?;
            }
            Format::Ppm => {
                write!(w, "P6\n{} {}\n255\n", image.width, image.height).map_err(io_err)?;
                w.write_all(&rgb()).map_err(io_err)?;
            }
        }
        w.into_inner()
            .map_err(|e| io_err(e.into_error()))?
            .sync_all()
            .map_err(io_err)?;
        std::fs::rename(&tmp, path).map_err(io_err)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The image box-filtered down by an integer factor `k` in both directions.
pub fn downsample(img: &Image, k: u32) -> Image {
    let (w, h) = (img.width / k, img.height / k);
    let mut pixels = vec![[0.0f32; 3]; (w * h) as usize];
    let inv = 1.0 / (k * k) as f32;
    for y in 0..h * k {
        for x in 0..w * k {
            let p = img.get(x, y);
            let o = &mut pixels[((y / k) * w + x / k) as usize];
            for c in 0..3 {
                o[c] += p[c] * inv;
            }
        }
    }
    Image {
        width: w,
        height: h,
        pixels,
    }
}

/// Reads the first RGB(A) layer of an OpenEXR file as linear RGB.
pub fn read_exr(path: &Path) -> Result<Image, Error> {
    let bytes = crate::files::read_limited(path, crate::files::MAX_IMAGE_BYTES, "image")?;
    decode_exr(&bytes, path)
}

/// An image with no pixels, or more than [`MAX_PIXELS`](crate::render::MAX_PIXELS), is refused
/// before anything is allocated for it.
fn check_size(width: u64, height: u64, path: &Path) -> Result<(), Error> {
    if width == 0 || height == 0 || width.saturating_mul(height) > crate::render::MAX_PIXELS {
        return Err(Error::Image {
            path: path.to_path_buf(),
            message: format!(
                "the image is {width}x{height}: it must have at least one pixel and at most {} in all",
                crate::render::MAX_PIXELS
            ),
        });
    }
    Ok(())
}

/// Decodes the first RGB(A) layer of an OpenEXR file held in memory; `path` names it in messages.
pub fn decode_exr(bytes: &[u8], path: &Path) -> Result<Image, Error> {
    let bad = |e: exr::error::Error| Error::Image {
        path: path.to_path_buf(),
        message: format!("not a readable OpenEXR file: {e}"),
    };
    // the headers first: a file that claims a huge image is refused before it is allocated
    let meta =
        exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).map_err(bad)?;
    for h in meta.headers.iter() {
        check_size(h.layer_size.0 as u64, h.layer_size.1 as u64, path)?;
    }
    use exr::prelude::{ReadChannels, ReadLayers};
    let img = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |res, _| (res.width(), vec![[0.0f32; 3]; res.width() * res.height()]),
            |(w, px): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                if let Some(p) = px.get_mut(pos.y() * *w + pos.x()) {
                    *p = [r, g, b];
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(bad)?;
    let size = img.layer_data.size;
    Ok(Image {
        width: size.width() as u32,
        height: size.height() as u32,
        pixels: img.layer_data.channel_data.pixels.1,
    })
}

/// Decodes a Radiance HDR (RGBE) file held in memory. Both signatures are read: `#?RADIANCE`
/// and `#?RGBE` (which Mitsuba writes).
pub fn decode_hdr(bytes: &[u8], path: &Path) -> Result<Image, Error> {
    let bad = |m: String| Error::Image {
        path: path.to_path_buf(),
        message: m,
    };
    let fixed;
    let bytes = match bytes.strip_prefix(b"#?RGBE") {
        Some(rest) => {
            fixed = [b"#?RADIANCE".as_slice(), rest].concat();
            &fixed[..]
        }
        None => bytes,
    };
    let cursor = std::io::Cursor::new(bytes);
    let decoder = image::codecs::hdr::HdrDecoder::new(cursor)
        .map_err(|e| bad(format!("not a readable Radiance HDR file: {e}")))?;
    let (w, h) = image::ImageDecoder::dimensions(&decoder);
    check_size(w as u64, h as u64, path)?;
    let img = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| bad(format!("not a readable Radiance HDR file: {e}")))?
        .into_rgb32f();
    Ok(Image {
        width: img.width(),
        height: img.height(),
        pixels: img.pixels().map(|p| p.0).collect(),
    })
}

/// Decodes an 8-bit image (PNG, JPEG) held in memory to linear values: through the sRGB curve
/// when `srgb` (colours), or as stored (normal and roughness maps, which hold data).
pub fn decode_8bit(bytes: &[u8], path: &Path, srgb: bool) -> Result<Image, Error> {
    let img = decode_checked(bytes, path)?;
    let rgb = img.to_rgb8();
    let lut: Vec<f32> = (0..256)
        .map(|c| {
            let v = c as f32 / 255.0;
            if srgb {
                srgb_to_linear(v)
            } else {
                v
            }
        })
        .collect();
    Ok(Image {
        width: rgb.width(),
        height: rgb.height(),
        pixels: rgb.pixels().map(|p| p.0.map(|c| lut[c as usize])).collect(),
    })
}

/// Decodes an image the `image` crate reads (its format from the bytes, else, for TGA, which
/// has no signature, from the extension), its size checked before its pixels are.
fn decode_checked(bytes: &[u8], path: &Path) -> Result<image::DynamicImage, Error> {
    let bad = |e: image::ImageError| Error::Image {
        path: path.to_path_buf(),
        message: format!("not a readable image: {e}"),
    };
    let reader = || -> Result<_, Error> {
        let mut r = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|error| Error::Io {
                path: path.to_path_buf(),
                error,
            })?;
        if r.format().is_none() {
            if let Ok(f) = image::ImageFormat::from_path(path) {
                r.set_format(f);
            }
        }
        Ok(r)
    };
    let (w, h) = reader()?.into_dimensions().map_err(bad)?;
    check_size(w as u64, h as u64, path)?;
    reader()?.decode().map_err(bad)
}

/// Decodes a portable float map (`.pfm`) held in memory: `PF` (colour) or `Pf` (grey), the width
/// and height, a scale whose sign says the byte order (negative: little-endian), then the rows of
/// 32-bit floats from the bottom one up.
pub fn decode_pfm(bytes: &[u8], path: &Path) -> Result<Image, Error> {
    let bad = |m: String| Error::Image {
        path: path.to_path_buf(),
        message: format!("not a readable PFM file: {m}"),
    };
    // four whitespace-separated header fields, then exactly one whitespace byte
    let mut fields = Vec::with_capacity(4);
    let mut i = 0;
    while fields.len() < 4 {
        while i < bytes.len() && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while i < bytes.len() && !bytes[i].is_ascii_whitespace() && i - start < 32 {
            i += 1;
        }
        if start == i {
            return Err(bad("the header ends early".into()));
        }
        fields.push(String::from_utf8_lossy(&bytes[start..i]).into_owned());
    }
    if i >= bytes.len() {
        return Err(bad("no pixel data".into()));
    }
    i += 1; // the one whitespace byte before the data
    let channels = match fields[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        m => return Err(bad(format!("it starts {m:?}, not PF or Pf"))),
    };
    let dim = |s: &str| {
        s.parse::<u32>()
            .map_err(|_| bad(format!("size {s:?} is not a whole number")))
    };
    let (w, h) = (dim(&fields[1])?, dim(&fields[2])?);
    check_size(w as u64, h as u64, path)?;
    let scale: f32 = fields[3]
        .parse()
        .ok()
        .filter(|s: &f32| s.is_finite() && *s != 0.0)
        .ok_or_else(|| {
            bad(format!(
                "scale {:?} is not a finite non-zero number",
                fields[3]
            ))
        })?;
    let n = w as usize * h as usize * channels;
    let data = &bytes[i..];
    if data.len() < n * 4 {
        return Err(bad(format!(
            "{w}x{h} needs {} bytes of pixels, the file has {}",
            n * 4,
            data.len()
        )));
    }
    let value = |k: usize| {
        let b = [
            data[4 * k],
            data[4 * k + 1],
            data[4 * k + 2],
            data[4 * k + 3],
        ];
        if scale < 0.0 {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let (w, h) = (w as usize, h as usize);
    let mut pixels = Vec::with_capacity(w * h);
    for y in 0..h {
        // raydiant's rows go from the top, the file's from the bottom
        let row = h - 1 - y;
        for x in 0..w {
            let k = (row * w + x) * channels;
            pixels.push(if channels == 3 {
                [value(k), value(k + 1), value(k + 2)]
            } else {
                [value(k); 3]
            });
        }
    }
    Ok(Image {
        width: w as u32,
        height: h as u32,
        pixels,
    })
}

/// A linear image from an `.exr`, `.hdr` or `.pfm` file, as a texture or an environment reads it.
pub fn read_linear_image(path: &Path) -> Result<Image, Error> {
    linear_decoder(path)?;
    let bytes = crate::files::read_limited(path, crate::files::MAX_IMAGE_BYTES, "image")?;
    decode_linear(&bytes, path)
}

/// A decoder of an image held in memory (`path` names it in messages).
type Decoder = fn(&[u8], &Path) -> Result<Image, Error>;

/// The decoder of a linear image format, by `path`'s extension.
fn linear_decoder(path: &Path) -> Result<Decoder, Error> {
    match extension(path).as_deref() {
        Some("exr") => Ok(decode_exr),
        Some("hdr") => Ok(decode_hdr),
        Some("pfm") => Ok(decode_pfm),
        _ => Err(Error::Image {
            path: path.to_path_buf(),
            message: "a linear image must be .exr, .hdr or .pfm".into(),
        }),
    }
}

/// Decodes an `.exr`, `.hdr` or `.pfm` image held in memory, by `path`'s extension.
pub fn decode_linear(bytes: &[u8], path: &Path) -> Result<Image, Error> {
    linear_decoder(path)?(bytes, path)
}

/// Decodes the alpha channel of an 8-bit image (PNG, JPEG...) held in memory, as stored, into
/// all three channels: 1 where the image has no alpha.
pub fn decode_alpha(bytes: &[u8], path: &Path) -> Result<Image, Error> {
    let img = decode_checked(bytes, path)?.to_rgba8();
    Ok(Image {
        width: img.width(),
        height: img.height(),
        pixels: img.pixels().map(|p| [p.0[3] as f32 / 255.0; 3]).collect(),
    })
}

/// Makes an image fit to light a scene: NaN or infinite values are an error (naming the first
/// pixel); negative values (which some HDR tools write) are clamped to zero, and the returned
/// warning says how many there were and where the lowest was.
pub fn clamp_radiance(img: &mut Image, path: &Path) -> Result<Option<String>, Error> {
    let (mut negative, mut lowest, mut at) = (0usize, 0.0f32, 0usize);
    let w = img.width.max(1) as usize;
    for (i, p) in img.pixels.iter_mut().enumerate() {
        for v in p.iter_mut() {
            if !v.is_finite() {
                return Err(Error::Image {
                    path: path.to_path_buf(),
                    message: format!(
                        "pixel ({}, {}) holds {v}: values must be finite",
                        i % w,
                        i / w
                    ),
                });
            }
            if *v < 0.0 {
                negative += 1;
                if *v < lowest {
                    (lowest, at) = (*v, i);
                }
                *v = 0.0;
            }
        }
    }
    Ok((negative > 0).then(|| {
        format!(
            "{}: {negative} negative values clamped to 0 (the lowest {lowest} at pixel ({}, {}))",
            path.display(),
            at % w,
            at / w
        )
    }))
}

/// Reads an 8-bit PNG or PPM (P3 or P6) as RGB bytes: for comparing renders with references.
pub fn read_rgb8(path: &Path) -> Result<(u32, u32, Vec<u8>), Error> {
    let bytes = std::fs::read(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let bad = |m: &str| Error::Image {
        path: path.to_path_buf(),
        message: m.to_string(),
    };
    if bytes.starts_with(b"P3") || bytes.starts_with(b"P6") {
        // header: magic, width, height, maxval, separated by white space (comments not supported)
        let mut fields = Vec::new();
        let mut i = 2;
        while fields.len() < 3 {
            while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            let s = i;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            let v: u32 = std::str::from_utf8(&bytes[s..i])
                .ok()
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| bad("malformed PPM header"))?;
            fields.push(v);
        }
        let (w, h, maxval) = (fields[0], fields[1], fields[2]);
        if maxval != 255 {
            return Err(bad("only 8-bit PPM is supported"));
        }
        let n = w as usize * h as usize * 3;
        let data = if bytes.starts_with(b"P6") {
            bytes
                .get(i + 1..i + 1 + n)
                .ok_or_else(|| bad("truncated PPM"))?
                .to_vec()
        } else {
            let text = std::str::from_utf8(&bytes[i..]).map_err(|_| bad("PPM is not text"))?;
            let v: Result<Vec<u8>, _> = text
                .split_ascii_whitespace()
                .map(|t| t.parse::<u8>())
                .collect();
            let v = v.map_err(|_| bad("PPM value is not a number in 0..=255"))?;
            if v.len() != n {
                return Err(bad("PPM has the wrong number of values"));
            }
            v
        };
        return Ok((w, h, data));
    }
    let img = image::load_from_memory(&bytes).map_err(|e| bad(&e.to_string()))?;
    let rgb = img.to_rgb8();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// The heights of a greyscale image, for a height field: a PNG (8 or 16 bits, each value over
/// its largest) or an OpenEXR file (its channels equal in every pixel, values in `[0, 1]`).
/// Returns the width, the height and the heights row by row from the image's bottom row up (the
/// bottom row is `z = 0`, as POV-Ray maps its `height_field`). A colour image, one smaller than
/// 2x2 or a value out of range is an error naming the file and the pixel.
pub fn read_heights(path: &Path) -> Result<(usize, usize, Vec<f32>), Error> {
    let bad = |message: String| Error::Image {
        path: path.to_path_buf(),
        message,
    };
    let bytes = crate::files::read_limited(path, crate::files::MAX_IMAGE_BYTES, "image")?;
    let (w, h, rows): (usize, usize, Vec<f32>) = if extension(path).as_deref() == Some("exr") {
        let img = decode_exr(&bytes, path)?;
        let (w, h) = (img.width as usize, img.height as usize);
        let mut v = Vec::with_capacity(w * h);
        for (k, p) in img.pixels.iter().enumerate() {
            if p[0] != p[1] || p[0] != p[2] {
                return Err(bad(format!(
                    "not greyscale: pixel ({}, {}) is {:?} (a height field's image has one value a pixel)",
                    k % w.max(1),
                    k / w.max(1),
                    p
                )));
            }
            if !(0.0..=1.0).contains(&p[0]) {
                return Err(bad(format!(
                    "pixel ({}, {}) is {}: heights are 0 to 1",
                    k % w.max(1),
                    k / w.max(1),
                    p[0]
                )));
            }
            v.push(p[0]);
        }
        (w, h, v)
    } else {
        let img = decode_checked(&bytes, path)?;
        let (w, h) = (img.width() as usize, img.height() as usize);
        use image::ColorType as C;
        let v: Vec<f32> = match img.color() {
            C::L8 | C::La8 => img.to_luma8().pixels().map(|p| p.0[0] as f32 / 255.0).collect(),
            C::L16 | C::La16 => img
                .to_luma16()
                .pixels()
                .map(|p| p.0[0] as f32 / 65535.0)
                .collect(),
            other => {
                return Err(bad(format!(
                    "not greyscale: the image is {other:?}; a height field reads a greyscale (L8 or L16) PNG"
                )))
            }
        };
        (w, h, v)
    };
    if w < 2 || h < 2 {
        return Err(bad(format!(
            "the image is {w}x{h}: a height field needs at least 2x2 samples"
        )));
    }
    if w > crate::shape::MAX_SAMPLES || h > crate::shape::MAX_SAMPLES {
        return Err(bad(format!(
            "the image is {w}x{h}: a height field takes at most {} samples a side",
            crate::shape::MAX_SAMPLES
        )));
    }
    // bottom row first
    let mut heights = Vec::with_capacity(w * h);
    for r in (0..h).rev() {
        heights.extend_from_slice(&rows[r * w..(r + 1) * w]);
    }
    Ok((w, h, heights))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_files_read_bottom_up_in_their_byte_order() {
        // 2x2 colour, little-endian (negative scale): rows from the bottom
        let mut f = b"PF\n2 2\n-1.0\n".to_vec();
        for v in 0..12 {
            f.extend_from_slice(&(v as f32).to_le_bytes());
        }
        let img = decode_pfm(&f, Path::new("a.pfm")).unwrap();
        assert_eq!((img.width, img.height), (2, 2));
        assert_eq!(
            img.get(0, 1),
            [0.0, 1.0, 2.0],
            "the file's first row is the bottom"
        );
        assert_eq!(img.get(1, 0), [9.0, 10.0, 11.0]);
        // grey, big-endian
        let mut g = b"Pf 1 1 2.5 ".to_vec();
        g.extend_from_slice(&0.75f32.to_be_bytes());
        assert_eq!(
            decode_pfm(&g, Path::new("g.pfm")).unwrap().pixels,
            vec![[0.75; 3]]
        );
        // bad ones: truncated, a wrong magic, no size, a zero scale, too many pixels
        let e = |b: &[u8]| decode_pfm(b, Path::new("b.pfm")).unwrap_err().to_string();
        assert!(e(&f[..f.len() - 1]).contains("needs 48 bytes of pixels, the file has 47"));
        assert!(e(b"P6\n1 1\n-1\n....").contains("not PF or Pf"));
        assert!(e(b"PF\n0 1\n-1\n").contains("0x1"));
        assert!(e(b"PF\n1 1\n0\n....").contains("scale"));
        assert!(e(b"PF\n99999 99999\n-1\n").contains("99999x99999"));
        assert!(e(b"PF\n1").contains("header ends early"));
    }

    #[test]
    fn tga_images_are_read_by_their_extension() {
        // TGA has no signature: the extension says what it is
        let mut bytes = Vec::new();
        image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 0, 0, 255])
            .unwrap()
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Tga,
            )
            .unwrap();
        let img = decode_8bit(&bytes, Path::new("t.tga"), false).unwrap();
        assert_eq!(img.pixels, vec![[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    }

    #[test]
    fn srgb_curve_endpoints_and_midpoint() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        // 18% grey encodes to about 46%
        assert!((linear_to_srgb(0.18) - 0.4614).abs() < 1e-3);
    }

    #[test]
    fn srgb_round_trips() {
        for v in [0.0f32, 0.001, 0.02, 0.18, 0.5, 1.0] {
            assert!((srgb_to_linear(linear_to_srgb(v)) - v).abs() < 1e-5);
        }
    }

    #[test]
    fn encoding_clamps_and_drops_nan() {
        let lin = Encoding::Gamma(1.0);
        assert_eq!(encode(f32::NAN, lin), 0);
        assert_eq!(encode(-1.0, lin), 0);
        assert_eq!(encode(2.0, lin), 255);
        assert_eq!(encode(0.5, lin), 128);
        assert_eq!(encode(f32::INFINITY, Encoding::Srgb), 255);
    }

    #[test]
    fn the_table_of_steps_encodes_as_the_curve_does() {
        // (a gamma below 1 crowds several steps into a bucket near 1: the loop's path)
        for (enc, one_each) in [
            (Encoding::Srgb, true),
            (Encoding::Gamma(1.0), true),
            (Encoding::Gamma(2.2), true),
            (Encoding::Gamma(0.3), false),
        ] {
            let steps = Steps::new(enc);
            assert_eq!(steps.one_each, one_each, "{enc:?}");
            let check = |v: f32| assert_eq!(steps.encode(v), encode(v, enc), "{v:e} {enc:?}");
            // every step's edge and the floats beside it
            for &t in &steps.edges {
                let b = t.to_bits();
                for d in b.saturating_sub(64)..b + 64 {
                    check(f32::from_bits(d));
                }
            }
            // and a spread of floats from 0 to past 1, by bits
            for b in (0..1.5f32.to_bits()).step_by(9973) {
                check(f32::from_bits(b));
            }
            for v in [
                0.0,
                -0.0,
                -1.0,
                1.0,
                2.0,
                f32::NAN,
                f32::INFINITY,
                f32::MIN_POSITIVE,
            ] {
                check(v);
            }
        }
    }

    #[test]
    fn round_trip_png_and_ppm() {
        let dir = std::env::temp_dir().join(format!("raydiant-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![[1.0, 0.0, 0.5], [0.0, 0.25, 1.0]],
        };
        let out = OutputSettings {
            encoding: Encoding::Gamma(1.0),
            ..Default::default()
        };
        for name in ["a.png", "a.ppm"] {
            let p = dir.join(name);
            write_image(&img, &p, &out).unwrap();
            let (w, h, rgb) = read_rgb8(&p).unwrap();
            assert_eq!((w, h), (2, 1));
            assert_eq!(rgb, vec![255, 0, 128, 0, 64, 255]);
        }
        assert!(write_image(&img, &dir.join("a.gif"), &out).is_err());
        let leftovers = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count();
        assert_eq!(leftovers, 0, "no temporary files left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
