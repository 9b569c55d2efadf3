//! What the image targets share: an image as an environment light, checked.

use raydiant::math::Vec3;
use std::path::Path;

/// Clamps `img` as a scene would, builds the environment, and checks a few lookups and samples.
pub fn environment(mut img: raydiant::Image, path: &Path) {
    if raydiant::image_io::clamp_radiance(&mut img, path).is_err() {
        return;
    }
    let env = raydiant::light::Environment::new(img, 1.0, 30.0);
    for d in [Vec3::X, Vec3::Y, -Vec3::Z, Vec3::new(0.3, -0.8, 0.5).normalize()] {
        let c = env.eval(d);
        assert!(c.is_finite() && c.min_element() >= 0.0, "{c:?}");
    }
    for (u, v) in [(0.1, 0.2), (0.5, 0.5), (0.999, 0.001)] {
        let (wi, pdf) = env.sample((u, v));
        assert!(wi.is_finite() && pdf.is_finite() && pdf >= 0.0, "{wi:?} {pdf}");
    }
}
