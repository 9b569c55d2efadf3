//! Real roots of a polynomial in an interval: what a ray meets on a surface whose equation,
//! with the ray `S + c t` put in for `(x, y, z)`, is a polynomial in `t` (the torus is a
//! quartic, a blob's field a polynomial of degree `2k`). The lecture's "now it's just root
//! finding", for any degree.
//!
//! The method is root isolation by the derivative: between two neighbouring real roots of
//! `p'` the polynomial `p` is monotonic, so it has at most one root there, which exists exactly
//! when `p` changes sign between them; and the roots of `p'` come from the same method one
//! degree down, ending at a quadratic, solved in closed form. Each bracketed root is found by
//! Newton's method kept inside its bracket (bisection where a step would leave it), to the
//! precision of `f64`. Unlike Ferrari's closed form for the quartic, which loses most of its
//! digits near a double root (a ray grazing a torus's tube), this never loses a root that
//! changes sign, and never reports a farther root before a nearer one.

/// The value of `p(t) = sum c[i] t^i` (Horner's rule).
#[inline]
pub fn eval(c: &[f64], t: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * t + k)
}

/// The highest degree [`roots_in`] takes.
pub const MAX_DEGREE: usize = 8;

/// Up to [`MAX_DEGREE`] roots, in increasing order (on the stack: a ray's intersection makes no
/// allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roots {
    len: usize,
    t: [f64; MAX_DEGREE],
}

impl Roots {
    const EMPTY: Roots = Roots {
        len: 0,
        t: [0.0; MAX_DEGREE],
    };

    /// The roots found.
    pub fn as_slice(&self) -> &[f64] {
        &self.t[..self.len]
    }

    fn push(&mut self, t: f64) {
        if self.len < MAX_DEGREE && (self.len == 0 || self.t[self.len - 1] != t) {
            self.t[self.len] = t;
            self.len += 1;
        }
    }
}

/// The real roots of `p(t) = sum c[i] t^i` in `[lo, hi]`, in increasing order (roots where `p`
/// touches zero without changing sign, double roots, are found only where `p` is exactly zero
/// there). A polynomial that is zero everywhere has none. Coefficients past [`MAX_DEGREE`]
/// must be zero.
pub fn roots_in(c: &[f64], lo: f64, hi: f64) -> Roots {
    let mut out = Roots::EMPTY;
    // the true degree: leading coefficients that are zero do not count
    let Some(n) = c.iter().rposition(|&k| k != 0.0) else {
        return out;
    };
    assert!(n <= MAX_DEGREE, "degree {n} above {MAX_DEGREE}");
    if !(lo <= hi) {
        return out;
    }
    let c = &c[..=n];
    match n {
        0 => {}
        1 => {
            let t = -c[0] / c[1];
            if (lo..=hi).contains(&t) {
                out.push(t);
            }
        }
        2 => quadratic(c[2], c[1], c[0], lo, hi, &mut out),
        _ => {
            // the derivative's roots cut [lo, hi] into pieces on which p is monotonic
            let mut d = [0.0f64; MAX_DEGREE];
            for i in 1..=n {
                d[i - 1] = i as f64 * c[i];
            }
            let d = &d[..n];
            let crit = roots_in(d, lo, hi);
            let mut a = lo;
            let mut pa = eval(c, a);
            for &b in crit.as_slice().iter().chain([hi].iter()) {
                let pb = eval(c, b);
                if pa == 0.0 {
                    out.push(a);
                } else if pa.signum() != pb.signum() && pb != 0.0 {
                    out.push(bracketed(c, d, a, b, pa));
                }
                (a, pa) = (b, pb);
            }
            if pa == 0.0 {
                out.push(a);
            }
        }
    }
    out
}

/// The roots of `a t^2 + b t + c` in `[lo, hi]`, in order, computed without cancellation: the
/// root of larger magnitude from `q = -(b + sign(b) sqrt(b^2 - 4ac)) / 2` as `q / a`, the other
/// as `c / q` (their product is `c / a`).
fn quadratic(a: f64, b: f64, c: f64, lo: f64, hi: f64, out: &mut Roots) {
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return;
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    for t in [t0, t1] {
        if (lo..=hi).contains(&t) {
            out.push(t);
        }
    }
}

/// The one root of `p` in `(a, b)`, where `p` is monotonic and `p(a) = pa` and `p(b)` differ
/// in sign: Newton's steps from the bracket's middle, a bisection wherever a step would leave
/// the bracket or fail to halve it.
fn bracketed(c: &[f64], d: &[f64], mut a: f64, mut b: f64, pa: f64) -> f64 {
    let rising = pa < 0.0;
    let mut t = 0.5 * (a + b);
    for _ in 0..100 {
        let p = eval(c, t);
        if p == 0.0 {
            return t;
        }
        // keep the bracket about the root
        if (p < 0.0) == rising {
            a = t;
        } else {
            b = t;
        }
        let slope = eval(d, t);
        let next = t - p / slope;
        let width = b - a;
        t = if next > a && next < b && slope != 0.0 && (next - t).abs() < 0.5 * width {
            next
        } else {
            0.5 * (a + b)
        };
        if width <= f64::EPSILON * t.abs().max(f64::MIN_POSITIVE) * 4.0 || t == a || t == b {
            break;
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coefficients of `prod (t - r_i)` times `k`.
    fn from_roots(roots: &[f64], k: f64) -> Vec<f64> {
        let mut c = vec![k];
        for &r in roots {
            let mut next = vec![0.0; c.len() + 1];
            for (i, &v) in c.iter().enumerate() {
                next[i + 1] += v;
                next[i] -= r * v;
            }
            c = next;
        }
        c
    }

    /// A small deterministic generator (xorshift), numbers in [0, 1).
    fn rng(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn every_simple_root_of_random_polynomials_is_found_in_order() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..20_000 {
            let n = 1 + case % 6;
            let mut roots: Vec<f64> = (0..n).map(|_| rng(&mut s) * 20.0 - 10.0).collect();
            roots.sort_by(f64::total_cmp);
            // (roots closer than 1e-6 are a near double root: not this test's)
            if roots.windows(2).any(|w| w[1] - w[0] < 1e-6) {
                continue;
            }
            // times a quadratic with no real root, so the degree is n + 2
            let (re, im) = (rng(&mut s) * 10.0 - 5.0, 0.1 + rng(&mut s) * 3.0);
            let mut c = from_roots(&roots, 0.5 + rng(&mut s) * 4.0);
            let q = [re * re + im * im, -2.0 * re, 1.0];
            let mut full = vec![0.0; c.len() + 2];
            for (i, &a) in c.iter().enumerate() {
                for (j, &b) in q.iter().enumerate() {
                    full[i + j] += a * b;
                }
            }
            c = full;
            let got = roots_in(&c, -11.0, 11.0);
            let got = got.as_slice();
            assert_eq!(got.len(), roots.len(), "{c:?}: {got:?} against {roots:?}");
            for (g, r) in got.iter().zip(&roots) {
                assert!(
                    (g - r).abs() < 1e-7 * r.abs().max(1.0),
                    "{g} vs {r} in {c:?}"
                );
            }
        }
    }

    #[test]
    fn only_the_roots_in_the_interval_and_near_roots_apart() {
        // roots 1, 1 + 1e-5 (a nearly double root: a ray grazing a torus's tube), 3
        let c = from_roots(&[1.0, 1.0 + 1e-5, 3.0, -2.0], 1.0);
        let got = roots_in(&c, 0.0, 2.0);
        let got = got.as_slice();
        assert_eq!(got.len(), 2, "{got:?}");
        assert!((got[0] - 1.0).abs() < 1e-9 && (got[1] - 1.00001).abs() < 1e-9);
        let got = roots_in(&c, 2.0, 10.0);
        let got = got.as_slice();
        assert!(got.len() == 1 && (got[0] - 3.0).abs() < 1e-12, "{got:?}");
        // a leading zero lowers the degree; zero everywhere has no root
        assert_eq!(
            roots_in(&[-2.0, 1.0, 0.0, 0.0], -5.0, 5.0).as_slice(),
            &[2.0]
        );
        assert!(roots_in(&[0.0, 0.0], -5.0, 5.0).as_slice().is_empty());
    }
}
