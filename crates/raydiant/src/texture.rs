//! Textures: what colour a material has at a point of a surface.

use crate::image_io::Image;
use crate::math::{Color, Vec2};
use std::sync::Arc;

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
    /// An image (linear RGB) over the uv square, repeated `scale` times, bilinearly filtered.
    Image {
        /// The image.
        image: Arc<Image>,
        /// Repeats across the uv square, `(u, v)`.
        scale: Vec2,
    },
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
    /// The colour at `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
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
            Texture::Image { image, scale } => bilinear(image, uv * *scale),
            Texture::Scale(a, b) => a.eval(uv) * b.eval(uv),
            Texture::Mix { a, b, amount } => {
                let t = amount.eval(uv).x;
                a.eval(uv) * (1.0 - t) + b.eval(uv) * t
            }
        }
    }
}

/// Bilinear lookup with wrap-around: `(0, 0)` is the image's bottom-left corner (v up, as OBJ's
/// texture coordinates), and pixel centres are at half-integers.
fn bilinear(img: &Image, uv: Vec2) -> Color {
    if img.width == 0
        || img.height == 0
        || img.pixels.len() < img.width as usize * img.height as usize
    {
        return Color::ZERO; // (a scene file's image always has pixels; one built in code may not)
    }
    let (w, h) = (img.width as f32, img.height as f32);
    let x = uv.x.rem_euclid(1.0) * w - 0.5;
    let y = (1.0 - uv.y.rem_euclid(1.0)) * h - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |xi: f32, yi: f32| {
        let xi = (xi as i64).rem_euclid(img.width as i64) as u32;
        let yi = (yi as i64).rem_euclid(img.height as i64) as u32;
        Color::from(img.get(xi, yi))
    };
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
            scale: Vec2::ONE,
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
