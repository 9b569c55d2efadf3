//! Textures: what colour a material has at a point of a surface.

use crate::image_io::Image;
use crate::math::{Color, Vec2};
use std::sync::Arc;

/// What a texture is looked up by at a surface point: the surface coordinates (a mesh may have
/// a second set, glTF's `TEXCOORD_1`) and the vertex colour (RGBA; white where a surface has
/// none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexCoord {
    /// The surface's uv.
    pub uv: Vec2,
    /// The second set of uv (the first where there is no second).
    pub uv1: Vec2,
    /// Interpolated vertex colour and alpha.
    pub color: [f32; 4],
}

impl TexCoord {
    /// At `uv`, with no second set and no vertex colour.
    pub fn at(uv: Vec2) -> TexCoord {
        TexCoord {
            uv,
            uv1: uv,
            color: [1.0; 4],
        }
    }
}

/// How an image's texel coordinates outside the image are brought back into it, along one axis
/// (glTF's and OpenGL's sampler wrap modes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image repeats.
    #[default]
    Repeat,
    /// The edge texel goes on.
    Clamp,
    /// The image repeats, every other copy mirrored.
    Mirror,
}

crate::names::named!(Wrap, "wrap mode" {
    Repeat = "repeat",
    Clamp = "clamp",
    Mirror = "mirror",
});

impl Wrap {
    /// Texel index `i` of an axis of `n` texels brought into `0..n`.
    #[inline]
    fn index(self, i: i64, n: i64) -> i64 {
        match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let k = i.rem_euclid(2 * n);
                if k < n {
                    k
                } else {
                    2 * n - 1 - k
                }
            }
        }
    }
}

/// How an image is laid over a surface: which uv set, an affine map of it, the wrap modes and
/// the filter. The default: the first set as it is, repeated, bilinear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mapping {
    /// Which set of surface coordinates (0 or 1).
    pub set: u8,
    /// `(u, v) -> m (u, v) + t`, applied before the lookup (glTF's `KHR_texture_transform`,
    /// a scale of repeats).
    pub transform: glam::Affine2,
    /// Along u, along v.
    pub wrap: [Wrap; 2],
    /// Nearest texel instead of bilinear.
    pub nearest: bool,
}

impl Default for Mapping {
    fn default() -> Mapping {
        Mapping {
            set: 0,
            transform: glam::Affine2::IDENTITY,
            wrap: [Wrap::Repeat; 2],
            nearest: false,
        }
    }
}

/// A colour over a surface, by its uv coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    /// One colour everywhere.
    Constant(Color),
    /// The classic floor: squares of side `1 / scale` in the surface's uv coordinates, alternating
    /// between `even` (where `floor(u s) + floor(v s)` is even) and `odd`.
    Checker {
        /// Colour where `floor(u s) + floor(v s)` is even.
        even: Color,
        /// Colour where it is odd.
        odd: Color,
        /// `s`: squares per uv unit.
        scale: f32,
    },
    /// An image (linear RGB) over the uv square, as `mapping` lays it.
    Image {
        /// The image.
        image: Arc<Image>,
        /// Which uv, transformed how, wrapped and filtered how.
        mapping: Mapping,
    },
    /// One channel (0 red, 1 green, 2 blue) of a texture, in all three (glTF packs metalness
    /// in blue and roughness in green).
    Channel(Box<Texture>, u8),
    /// The surface's vertex colour.
    VertexColor,
    /// The surface's vertex alpha, in all three channels.
    VertexAlpha,
    /// 1 where the first channel of the texture is at least `cutoff`, else 0 (glTF's alpha
    /// mask).
    Threshold(Box<Texture>, f32),
    /// The product of two textures, channel by channel (a tinted image).
    Scale(Box<Texture>, Box<Texture>),
    /// `(1 - t) a + t b`, `t` the first channel of `amount`.
    Mix {
        /// The texture at amount 0.
        a: Box<Texture>,
        /// The texture at amount 1.
        b: Box<Texture>,
        /// The amount.
        amount: Box<Texture>,
    },
}

impl Texture {
    /// Whether the texture's value depends on the surface coordinates (uv) of the point: a
    /// shape whose materials' textures do not need them need not work them out (a sphere's
    /// are an `atan2` and an `acos`).
    pub fn reads_uv(&self) -> bool {
        match self {
            Texture::Constant(_) | Texture::VertexColor | Texture::VertexAlpha => false,
            Texture::Checker { .. } | Texture::Image { .. } => true,
            Texture::Channel(t, _) | Texture::Threshold(t, _) => t.reads_uv(),
            Texture::Scale(a, b) => a.reads_uv() || b.reads_uv(),
            Texture::Mix { a, b, amount } => a.reads_uv() || b.reads_uv() || amount.reads_uv(),
        }
    }

    /// The colour at `uv` (no second set, no vertex colour).
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        self.eval_at(&TexCoord::at(uv))
    }

    /// The colour at a surface point.
    pub fn eval_at(&self, at: &TexCoord) -> Color {
        let uv = at.uv;
        match self {
            Texture::Constant(c) => *c,
            Texture::Checker { even, odd, scale } => {
                let s = ((uv.x * scale).floor() + (uv.y * scale).floor()) as i64;
                if s.rem_euclid(2) == 0 {
                    *even
                } else {
                    *odd
                }
            }
            Texture::Image { image, mapping } => {
                let uv = if mapping.set == 1 { at.uv1 } else { uv };
                lookup(image, mapping, mapping.transform.transform_point2(uv))
            }
            Texture::Channel(t, k) => Color::splat(t.eval_at(at)[(*k as usize).min(2)]),
            Texture::VertexColor => Color::new(at.color[0], at.color[1], at.color[2]),
            Texture::VertexAlpha => Color::splat(at.color[3]),
            Texture::Threshold(t, cutoff) => {
                Color::splat(if t.eval_at(at).x >= *cutoff { 1.0 } else { 0.0 })
            }
            Texture::Scale(a, b) => a.eval_at(at) * b.eval_at(at),
            Texture::Mix { a, b, amount } => {
                let t = amount.eval_at(at).x;
                a.eval_at(at) * (1.0 - t) + b.eval_at(at) * t
            }
        }
    }
}

/// Image lookup: `(0, 0)` is the image's bottom-left corner (v up, as OBJ's texture
/// coordinates), pixel centres are at half-integers; texels outside are brought in by the
/// mapping's wrap modes; nearest texel or bilinear.
fn lookup(img: &Image, mapping: &Mapping, uv: Vec2) -> Color {
    if img.width == 0
        || img.height == 0
        || img.pixels.len() < img.width as usize * img.height as usize
    {
        return Color::ZERO; // (a scene file's image always has pixels; one built in code may not)
    }
    if !uv.is_finite() {
        return Color::ZERO;
    }
    let (w, h) = (img.width as f32, img.height as f32);
    // (far outside the image, a repeat's phase is all that matters: keep the index in range)
    let x = uv.x.clamp(-1e6, 1e6) * w;
    let y = (1.0 - uv.y.clamp(-1e6, 1e6)) * h;
    let at = |xi: f32, yi: f32| {
        let xi = mapping.wrap[0].index(xi as i64, img.width as i64) as u32;
        let yi = mapping.wrap[1].index(yi as i64, img.height as i64) as u32;
        Color::from(img.get(xi, yi))
    };
    if mapping.nearest {
        return at(x.floor(), y.floor());
    }
    let (x, y) = (x - 0.5, y - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    at(x0, y0) * ((1.0 - fx) * (1.0 - fy))
        + at(x0 + 1.0, y0) * (fx * (1.0 - fy))
        + at(x0, y0 + 1.0) * ((1.0 - fx) * fy)
        + at(x0 + 1.0, y0 + 1.0) * (fx * fy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn image_texture_is_bilinear_and_wraps() {
        // 2 x 1: left black, right white
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![[0.0; 3], [1.0; 3]],
        };
        let t = Texture::Image {
            image: Arc::new(img),
            mapping: Mapping::default(),
        };
        assert_eq!(
            t.eval(Vec2::new(0.25, 0.5)),
            Color::ZERO,
            "left pixel centre"
        );
        assert_eq!(
            t.eval(Vec2::new(0.75, 0.5)),
            Color::ONE,
            "right pixel centre"
        );
        assert!(
            (t.eval(Vec2::new(0.5, 0.5)).x - 0.5).abs() < 1e-6,
            "halfway"
        );
        // u = 0 lies halfway between the right pixel (wrapped) and the left one
        assert!((t.eval(Vec2::new(0.0, 0.5)).x - 0.5).abs() < 1e-6);
        assert_eq!(t.eval(Vec2::new(1.25, 0.5)), t.eval(Vec2::new(0.25, 0.5)));
    }

    #[test]
    fn checker_alternates_across_zero() {
        let t = Texture::Checker {
            even: Color::ONE,
            odd: Color::ZERO,
            scale: 2.0,
        };
        assert_eq!(t.eval(Vec2::new(0.1, 0.1)), Color::ONE);
        assert_eq!(t.eval(Vec2::new(0.6, 0.1)), Color::ZERO);
        assert_eq!(t.eval(Vec2::new(-0.1, 0.1)), Color::ZERO);
        assert_eq!(t.eval(Vec2::new(-0.1, -0.1)), Color::ONE);
    }
}
