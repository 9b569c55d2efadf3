//! Spectra reduced to raydiant's linear sRGB. raydiant renders in RGB, so a spectrum from a pbrt
//! file becomes three numbers when the scene is read:
//!
//! - a light's spectrum (`L`, `I`): its CIE 1931 XYZ, `X = int S(l) x(l) dl` and so on, scaled to
//!   luminance `Y = 1` (pbrt-v4 divides every light's scale by the spectrum's photometric
//!   value, so that a spectrum says only the light's colour), then the XYZ-to-sRGB matrix;
//! - a reflectance, an index of refraction or an absorption coefficient: its mean under each of
//!   sRGB's colour matching functions `r(l)`, `g(l)`, `b(l)` (the rows of the XYZ-to-sRGB matrix
//!   applied to `x, y, z`), `c = int S r / int r`, so that a constant spectrum keeps its value.
//!
//! The matching functions are Wyman, Sloan and Shirley's multi-lobe Gaussian fit of the CIE 1931
//! 2-degree observer ("Simple Analytic Approximations to the CIE XYZ Color Matching Functions",
//! JCGT 2013), within about 1% of the tabulated curves; the integrals are sums at every
//! nanometre from 360 to 830, pbrt-v4's range.

/// Shortest wavelength integrated, nm.
const LAMBDA_MIN: f32 = 360.0;
/// Longest wavelength integrated, nm.
const LAMBDA_MAX: f32 = 830.0;

/// A piecewise Gaussian: `sigma_lo` below the peak `mu`, `sigma_hi` above.
fn lobe(l: f32, mu: f32, sigma_lo: f32, sigma_hi: f32) -> f32 {
    let t = (l - mu) / if l < mu { sigma_lo } else { sigma_hi };
    (-0.5 * t * t).exp()
}

/// The CIE 1931 matching functions `(x, y, z)` at wavelength `l` nm (the fit).
pub fn cie_xyz(l: f32) -> [f32; 3] {
    let x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
        - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    [x, y, z]
}

/// CIE XYZ to linear sRGB (D65 white).
pub fn xyz_to_srgb([x, y, z]: [f32; 3]) -> [f32; 3] {
    [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ]
}

/// One of pbrt-v4's RGB colour spaces (`ColorSpace`): by its primaries' and white's CIE 1931
/// chromaticities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColorSpace {
    /// `(x, y)` of red, green and blue.
    pub primaries: [[f64; 2]; 3],
    /// `(x, y)` of its white.
    pub white: [f64; 2],
}

/// sRGB's primaries and D65.
pub const SRGB: ColorSpace = ColorSpace {
    primaries: [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]],
    white: [0.3127, 0.3290],
};

impl ColorSpace {
    /// pbrt-v4's colour space of this name: `srgb`, `rec2020` (ITU-R BT.2020), `dci-p3` (P3
    /// primaries, D65 white, as pbrt-v4 defines it) or `aces2065-1` (ACES AP0, its D60 white).
    pub fn named(name: &str) -> Option<ColorSpace> {
        Some(match name {
            "srgb" => SRGB,
            "rec2020" => ColorSpace {
                primaries: [[0.708, 0.292], [0.170, 0.797], [0.131, 0.046]],
                white: SRGB.white,
            },
            "dci-p3" => ColorSpace {
                primaries: [[0.680, 0.320], [0.265, 0.690], [0.150, 0.060]],
                white: SRGB.white,
            },
            "aces2065-1" => ColorSpace {
                primaries: [[0.7347, 0.2653], [0.0, 1.0], [0.0001, -0.077]],
                white: [0.32168, 0.33767],
            },
            _ => return None,
        })
    }

    /// The matrix taking its RGB to CIE XYZ: the primaries' XYZ as columns, each scaled so
    /// that RGB `(1, 1, 1)` is the white at luminance 1.
    fn xyz_matrix(&self) -> glam::DMat3 {
        let xyz = |[x, y]: [f64; 2]| glam::DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
        let m = glam::DMat3::from_cols(
            xyz(self.primaries[0]),
            xyz(self.primaries[1]),
            xyz(self.primaries[2]),
        );
        let s = m.inverse() * xyz(self.white);
        glam::DMat3::from_cols(m.x_axis * s.x, m.y_axis * s.y, m.z_axis * s.z)
    }

    /// A light's RGB in this space as linear sRGB: the same colour (XYZ), so that a light
    /// white in a space of another white, ACES's D60, is that white's colour in sRGB (pbrt-v4
    /// lights an RGB illuminant with the space's own white).
    pub fn illuminant_to_srgb(&self, rgb: [f32; 3]) -> [f32; 3] {
        if *self == SRGB {
            return rgb;
        }
        let m = SRGB.xyz_matrix().inverse() * self.xyz_matrix();
        (m * glam::DVec3::from(rgb.map(f64::from)))
            .to_array()
            .map(|c| c as f32)
    }

    /// A reflectance's (or index's) RGB in this space as linear sRGB: through XYZ, with the
    /// space's white adapted to D65 (Bradford), so that `(1, 1, 1)`, a surface reflecting
    /// everything, stays `(1, 1, 1)` as pbrt-v4's spectral reflectance of it does.
    pub fn reflectance_to_srgb(&self, rgb: [f32; 3]) -> [f32; 3] {
        if *self == SRGB {
            return rgb;
        }
        let bradford = glam::DMat3::from_cols_array(&[
            0.8951, -0.7502, 0.0389, 0.2664, 1.7135, -0.0685, -0.1614, 0.0367, 1.0296,
        ]);
        let xyz = |[x, y]: [f64; 2]| glam::DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
        let (from, to) = (bradford * xyz(self.white), bradford * xyz(SRGB.white));
        let scale = glam::DMat3::from_diagonal(to / from);
        let adapt = bradford.inverse() * scale * bradford;
        let m = SRGB.xyz_matrix().inverse() * adapt * self.xyz_matrix();
        (m * glam::DVec3::from(rgb.map(f64::from)))
            .to_array()
            .map(|c| c as f32)
    }
}

/// Planck's law: the spectral radiance of a black body at `t` kelvin, wavelength `l` nm (its
/// scale does not matter here: lights are normalised to luminance 1).
pub fn blackbody(l: f32, t: f32) -> f32 {
    let (c, h, kb) = (299_792_458.0f64, 6.626_070_15e-34f64, 1.380_649e-23f64);
    let l = l as f64 * 1e-9;
    let v = (2.0 * h * c * c) / (l.powi(5) * (((h * c) / (l * kb * t as f64)).exp() - 1.0));
    v as f32
}

/// The wavelengths integrated over, every nanometre.
fn wavelengths() -> impl Iterator<Item = f32> {
    (LAMBDA_MIN as u32..=LAMBDA_MAX as u32).map(|l| l as f32)
}

/// A light's colour: the spectrum `s` scaled to luminance 1, in linear sRGB (negative
/// components, outside sRGB's gamut, are clamped to zero). `None` when it has no luminance.
pub fn emission_rgb(s: impl Fn(f32) -> f32) -> Option<[f32; 3]> {
    let mut xyz = [0.0f64; 3];
    for l in wavelengths() {
        let v = s(l) as f64;
        let m = cie_xyz(l);
        for k in 0..3 {
            xyz[k] += v * m[k] as f64;
        }
    }
    if !(xyz[1] > 0.0) || !xyz[1].is_finite() {
        return None;
    }
    let n = xyz.map(|v| (v / xyz[1]) as f32);
    Some(xyz_to_srgb(n).map(|c| c.max(0.0)))
}

/// A reflectance's, an index's or an absorption's value per sRGB channel: its mean weighted by
/// each channel's matching function.
pub fn mean_rgb(s: impl Fn(f32) -> f32) -> [f32; 3] {
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    for l in wavelengths() {
        let w = xyz_to_srgb(cie_xyz(l));
        let v = s(l) as f64;
        for k in 0..3 {
            num[k] += v * w[k] as f64;
            den[k] += w[k] as f64;
        }
    }
    [0, 1, 2].map(|k| (num[k] / den[k]) as f32)
}

/// A spectrum given as wavelength-value pairs, linear between them and zero outside (pbrt-v4's
/// piecewise-linear spectrum). The pairs must be in increasing wavelength.
pub fn piecewise(pairs: &[(f32, f32)]) -> impl Fn(f32) -> f32 + '_ {
    move |l| {
        let i = pairs.partition_point(|p| p.0 < l);
        if i == 0 {
            return if pairs.first().is_some_and(|p| p.0 == l) {
                pairs[0].1
            } else {
                0.0
            };
        }
        if i >= pairs.len() {
            return 0.0;
        }
        let (a, b) = (pairs[i - 1], pairs[i]);
        let t = (l - a.0) / (b.0 - a.0);
        a.1 + (b.1 - a.1) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_spectrum_keeps_its_value_and_white_light_is_near_white() {
        let c = mean_rgb(|_| 0.37);
        for v in c {
            assert!((v - 0.37).abs() < 1e-5, "{c:?}");
        }
        // D65 is near a 6504 K black body: luminance 1, a little off sRGB white
        let d = emission_rgb(|l| blackbody(l, 6504.0)).unwrap();
        assert!(
            d.iter().all(|v| (v - 1.0).abs() < 0.12),
            "6504 K is near white: {d:?}"
        );
        let y = 0.2126 * d[0] + 0.7152 * d[1] + 0.0722 * d[2];
        assert!((y - 1.0).abs() < 0.02, "luminance 1: {y}");
        // a candle is red, a blue sky's temperature blue
        let warm = emission_rgb(|l| blackbody(l, 1900.0)).unwrap();
        let cold = emission_rgb(|l| blackbody(l, 15000.0)).unwrap();
        assert!(warm[0] > warm[1] && warm[1] > warm[2], "{warm:?}");
        assert!(cold[2] > cold[1] && cold[1] > cold[0], "{cold:?}");
        assert!(emission_rgb(|_| 0.0).is_none());
    }

    #[test]
    fn colour_spaces_keep_white_and_map_primaries_through_xyz() {
        // sRGB to itself is the identity
        let c = SRGB.reflectance_to_srgb([0.2, 0.5, 0.9]);
        assert!(
            c.iter()
                .zip([0.2, 0.5, 0.9])
                .all(|(a, b)| (a - b).abs() < 1e-5),
            "{c:?}"
        );
        // the to-XYZ matrix of sRGB is the standard one (IEC 61966-2-1): Y of red 0.2126
        let m = SRGB.xyz_matrix();
        assert!((m.x_axis.y - 0.2126).abs() < 1e-3 && (m.y_axis.y - 0.7152).abs() < 1e-3);
        for name in ["rec2020", "dci-p3", "aces2065-1"] {
            let cs = ColorSpace::named(name).unwrap();
            // a white surface stays white
            let w = cs.reflectance_to_srgb([1.0; 3]);
            assert!(w.iter().all(|v| (v - 1.0).abs() < 1e-4), "{name}: {w:?}");
            // a wide gamut's green is beyond sRGB's: negative red and blue
            let g = cs.illuminant_to_srgb([0.0, 1.0, 0.0]);
            assert!(g[1] > 1.0 && g[0] < 0.0, "{name}: {g:?}");
        }
        // ACES's white light is D60: warmer than sRGB's D65 white
        let d60 = ColorSpace::named("aces2065-1")
            .unwrap()
            .illuminant_to_srgb([1.0; 3]);
        assert!(d60[0] > d60[2], "{d60:?}");
        // Rec. 2020's red in sRGB (the published BT.2020-to-BT.709 matrix's first column)
        let r = ColorSpace::named("rec2020")
            .unwrap()
            .illuminant_to_srgb([1.0, 0.0, 0.0]);
        assert!(
            (r[0] - 1.6605).abs() < 2e-3 && (r[1] + 0.1246).abs() < 2e-3,
            "{r:?}"
        );
    }

    #[test]
    fn the_fit_matches_the_cie_table_at_its_peaks() {
        // CIE 1931 2-degree: y(555) = 1.0000, x(600) = 1.0622, z(445) = 1.7826 (table values)
        assert!((cie_xyz(555.0)[1] - 1.0).abs() < 0.02);
        assert!((cie_xyz(600.0)[0] - 1.0622).abs() < 0.03);
        assert!((cie_xyz(445.0)[2] - 1.7826).abs() < 0.05);
    }

    #[test]
    fn piecewise_spectra_interpolate_and_vanish_outside() {
        let p = [(400.0, 1.0), (500.0, 3.0), (600.0, 3.0)];
        let s = piecewise(&p);
        assert_eq!(s(400.0), 1.0);
        assert_eq!(s(450.0), 2.0);
        assert_eq!(s(600.0), 3.0);
        assert_eq!((s(399.0), s(601.0)), (0.0, 0.0));
        // a reflectance high in the red and low in the blue is red
        let red = [(360.0, 0.05), (560.0, 0.05), (600.0, 0.9), (830.0, 0.9)];
        let c = mean_rgb(piecewise(&red));
        assert!(c[0] > 0.6 && c[2] < 0.15, "{c:?}");
    }
}
