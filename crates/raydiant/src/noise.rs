//! Procedural noise for terrain: Perlin's gradient noise and Musgrave's fractal sums of it
//! (fractional Brownian motion and the ridged multifractal, as in *Texturing and Modeling: A
//! Procedural Approach*, ch. 16), in two dimensions, seeded.

/// Ken Perlin's improved gradient noise (2002) in the plane: a pseudo-random gradient at each
/// integer lattice point (one of eight directions, chosen by a permutation of 0..255), each
/// corner's `g . (p - corner)` blended by the quintic `6t^5 - 15t^4 + 10t^3`, whose first and
/// second derivatives vanish at the lattice (no creases). Zero at every lattice point, roughly
/// in `[-1, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Perlin {
    perm: [u8; 512],
}

impl Perlin {
    /// The noise of `seed`: the permutation shuffled by a generator seeded with it.
    pub fn new(seed: u64) -> Perlin {
        let mut p: [u8; 256] = std::array::from_fn(|i| i as u8);
        let mut s = seed ^ 0x9e37_79b9_7f4a_7c15;
        for i in (1..256).rev() {
            // xorshift64*, then a draw in 0..=i
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let r = s.wrapping_mul(0x2545_f491_4f6c_dd1d);
            p.swap(i, (r >> 33) as usize % (i + 1));
        }
        let mut perm = [0u8; 512];
        for i in 0..512 {
            perm[i] = p[i & 255];
        }
        Perlin { perm }
    }

    /// The noise at `(x, y)`.
    #[inline]
    pub fn noise(&self, x: f64, y: f64) -> f64 {
        let (fx, fy) = (x.floor(), y.floor());
        let (xf, yf) = (x - fx, y - fy);
        let (xi, yi) = ((fx as i64 & 255) as usize, (fy as i64 & 255) as usize);
        let p = &self.perm;
        let (a, b) = (p[xi] as usize + yi, p[xi + 1] as usize + yi);
        let (u, v) = (fade(xf), fade(yf));
        let lerp = |t: f64, a: f64, b: f64| a + t * (b - a);
        lerp(
            v,
            lerp(u, grad(p[a], xf, yf), grad(p[b], xf - 1.0, yf)),
            lerp(
                u,
                grad(p[a + 1], xf, yf - 1.0),
                grad(p[b + 1], xf - 1.0, yf - 1.0),
            ),
        )
    }
}

/// `6t^5 - 15t^4 + 10t^3`.
#[inline]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// The dot product of one of eight gradients (the axes and diagonals) with `(x, y)`.
#[inline]
fn grad(h: u8, x: f64, y: f64) -> f64 {
    match h & 7 {
        0 => x + y,
        1 => -x + y,
        2 => x - y,
        3 => -x - y,
        4 => x,
        5 => -x,
        6 => y,
        _ => -y,
    }
}

/// Musgrave's parameters of a fractal sum of noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fractal {
    /// How many octaves (frequencies) are summed: at least 1.
    pub octaves: u32,
    /// Each octave's frequency over the previous one's: above 1 (2 doubles it).
    pub lacunarity: f64,
    /// The fractal increment `H`: octave `i` is weighted by `lacunarity^(-H i)`, so the spectrum
    /// falls as `f^-H` (1: smooth hills, 0: as rough as white noise).
    pub h: f64,
    /// The ridged multifractal's offset (the height of a ridge, before squaring).
    pub offset: f64,
    /// The ridged multifractal's gain (how strongly a high octave's ridge feeds the next).
    pub gain: f64,
}

impl Fractal {
    /// What is out of range, by the parameter's name: octaves below 1 or above 24, a
    /// lacunarity not above 1, `H` not in `[0, 2]`, a gain not above 0.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(1..=24).contains(&self.octaves) {
            return Err((
                "octaves",
                format!("octaves {}: must be 1 to 24", self.octaves),
            ));
        }
        if !(self.lacunarity > 1.0 && self.lacunarity <= 16.0) {
            return Err((
                "lacunarity",
                format!(
                "lacunarity {}: must be above 1 (each octave finer than the last) and at most 16",
                self.lacunarity
            ),
            ));
        }
        if !(0.0..=2.0).contains(&self.h) {
            return Err(("h", format!("h {}: must be 0 to 2", self.h)));
        }
        if !(self.gain > 0.0 && self.gain.is_finite() && self.offset.is_finite()) {
            return Err((
                "gain",
                format!(
                    "gain {} and offset {}: the gain must be above 0",
                    self.gain, self.offset
                ),
            ));
        }
        Ok(())
    }

    /// Fractional Brownian motion: `sum_i noise(p lacunarity^i) lacunarity^(-H i)`, Musgrave's
    /// `fBm`, homogeneous (as rough in the valleys as on the peaks).
    pub fn fbm(&self, n: &Perlin, x: f64, y: f64) -> f64 {
        let (mut x, mut y) = (x, y);
        let (mut sum, mut w) = (0.0, 1.0);
        let fall = self.lacunarity.powf(-self.h);
        for _ in 0..self.octaves {
            sum += n.noise(x, y) * w;
            w *= fall;
            x *= self.lacunarity;
            y *= self.lacunarity;
        }
        sum
    }

    /// Musgrave's ridged multifractal: each octave's `(offset - |noise|)^2` (sharp ridges where
    /// the noise crosses zero), weighted by the previous octave's signal times `gain` (clamped
    /// to `[0, 1]`), so detail gathers on the ridges and the valleys stay smooth, as real
    /// mountains erode.
    pub fn ridged(&self, n: &Perlin, x: f64, y: f64) -> f64 {
        let (mut x, mut y) = (x, y);
        let ridge = |v: f64| {
            let s = self.offset - v.abs();
            s * s
        };
        let mut signal = ridge(n.noise(x, y));
        let mut sum = signal;
        let (mut w, fall) = (1.0, self.lacunarity.powf(-self.h));
        for _ in 1..self.octaves {
            x *= self.lacunarity;
            y *= self.lacunarity;
            w *= fall;
            let weight = (signal * self.gain).clamp(0.0, 1.0);
            signal = ridge(n.noise(x, y)) * weight;
            sum += signal * w;
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perlin_noise_is_zero_on_the_lattice_smooth_and_bounded() {
        let n = Perlin::new(7);
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in -20..20 {
            for j in -20..20 {
                assert!(n.noise(i as f64, j as f64).abs() < 1e-12);
                for k in 0..4 {
                    let (x, y) = (i as f64 + 0.1 + 0.2 * k as f64, j as f64 + 0.37);
                    let v = n.noise(x, y);
                    lo = lo.min(v);
                    hi = hi.max(v);
                    // continuous: a small step changes it by at most the gradient's bound
                    let dv = (n.noise(x + 1e-6, y) - v).abs();
                    assert!(dv < 1e-5, "{dv}");
                }
            }
        }
        assert!(lo > -1.0 && hi < 1.0 && hi - lo > 0.8, "{lo} {hi}");
        // another seed, another field; the same seed, the same one
        assert_ne!(Perlin::new(8).noise(0.5, 0.5), n.noise(0.5, 0.5));
        assert_eq!(Perlin::new(7).noise(3.3, -1.7), n.noise(3.3, -1.7));
    }

    #[test]
    fn fractal_sums_follow_their_spectrum_and_bad_parameters_are_named() {
        let n = Perlin::new(1);
        let f = Fractal {
            octaves: 1,
            lacunarity: 2.0,
            h: 1.0,
            offset: 1.0,
            gain: 2.0,
        };
        // one octave of fBm is the noise itself
        assert_eq!(f.fbm(&n, 0.3, 0.6), n.noise(0.3, 0.6));
        // the second octave adds noise(2p) / 2 (lacunarity^-H)
        let two = Fractal { octaves: 2, ..f };
        let want = n.noise(0.3, 0.6) + n.noise(0.6, 1.2) * 0.5;
        assert!((two.fbm(&n, 0.3, 0.6) - want).abs() < 1e-12);
        // a ridge where the noise is zero: (offset - 0)^2
        assert!((f.ridged(&n, 2.0, 3.0) - 1.0).abs() < 1e-12);
        for (bad, what) in [
            (Fractal { octaves: 0, ..f }, "octaves 0"),
            (
                Fractal {
                    lacunarity: 1.0,
                    ..f
                },
                "lacunarity 1",
            ),
            (Fractal { h: -1.0, ..f }, "h -1"),
        ] {
            let (_, e) = bad.check().unwrap_err();
            assert!(e.contains(what), "{e}");
        }
    }
}
