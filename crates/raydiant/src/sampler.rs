//! Deterministic sampling: every sample is a pure function of (seed, pixel, sample index,
//! dimension), so an image does not depend on the number of threads or the order of tiles.

/// A 64-bit mix with full avalanche (the finaliser of SplitMix64).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` for one dimension of one sample of one pixel.
#[inline]
pub fn uniform(seed: u64, x: u32, y: u32, index: u32, dim: u32) -> f32 {
    let h = mix(seed ^ mix(((x as u64) << 32 | y as u64) ^ mix((index as u64) << 32 | dim as u64)));
    // 24 random bits give every float in [0, 1) with spacing 2^-24
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// The position of sample `index` of `spp` inside a pixel, in `[0, 1)^2`. One sample sits at the
/// centre (so a one-sample image is the lecture's ray through each pixel centre); more are
/// stratified: the pixel is cut into `k x k` cells, `k = ceil(sqrt(spp))`, sample `i` jittered in cell `i`.
#[inline]
pub fn pixel_sample(seed: u64, x: u32, y: u32, index: u32, spp: u32) -> (f32, f32) {
    if spp <= 1 {
        return (0.5, 0.5);
    }
    let k = (spp as f32).sqrt().ceil() as u32;
    let (cx, cy) = (index % k, (index / k) % k);
    let jx = uniform(seed, x, y, index, 0);
    let jy = uniform(seed, x, y, index, 1);
    ((cx as f32 + jx) / k as f32, (cy as f32 + jy) / k as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stratified_samples_fall_one_per_stratum() {
        let spp = 16;
        let mut seen = [false; 16];
        for i in 0..spp {
            let (u, v) = pixel_sample(7, 3, 4, i, spp);
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            let cell = (v * 4.0) as usize * 4 + (u * 4.0) as usize;
            assert!(!seen[cell], "two samples in cell {cell}");
            seen[cell] = true;
        }
    }

    #[test]
    fn pure_function_of_its_arguments() {
        assert_eq!(uniform(1, 2, 3, 4, 5), uniform(1, 2, 3, 4, 5));
        assert_ne!(uniform(1, 2, 3, 4, 5), uniform(2, 2, 3, 4, 5));
        assert_ne!(uniform(1, 2, 3, 4, 5), uniform(1, 3, 2, 4, 5));
    }

    #[test]
    fn uniform_mean_and_variance() {
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|i| uniform(9, i, 0, 0, 0) as f64).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // standard error of the mean is sqrt(1/12 / n) ~ 0.0009
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "{var}");
    }
}
