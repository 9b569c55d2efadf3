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
