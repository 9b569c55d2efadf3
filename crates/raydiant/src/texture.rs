//! Textures: what colour a material has at a point of a surface.

use crate::math::{Color, Vec2};

#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    Constant(Color),
    /// The classic floor: squares of side `1 / scale` in the surface's uv coordinates, alternating
    /// between `even` (where `floor(u s) + floor(v s)` is even) and `odd`.
    Checker {
        even: Color,
        odd: Color,
        scale: f32,
    },
}

impl Texture {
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
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
