//! pbrt's `curve` shape as a tube: each cubic (or quadratic) Bézier segment of the curve, or
//! each segment of a uniform B-spline turned into its Bézier form, sampled at `2^splitdepth`
//! points, a ring of [`SIDES`] vertices around each at half the curve's width (which runs
//! linearly from `width0` to `width1` along the whole curve, as pbrt's does), the rings joined
//! into triangles. The rings' frames are carried along the curve by parallel transport
//! (rotation-minimising), so the tube does not twist. Normals point out of the tube; `u` runs
//! along the curve from 0 to 1, `v` around it.

use crate::shape::MeshData;
use glam::DVec3;

/// Vertices around the tube.
pub const SIDES: usize = 8;

/// The curve's Bézier segments from its control points: `degree` 2 or 3, `bspline` for a
/// uniform B-spline (every `degree + 1` consecutive points make a segment) instead of Bézier
/// (consecutive segments share their end points). `Err` names what is wrong with the count.
pub fn segments(p: &[DVec3], degree: usize, bspline: bool) -> Result<Vec<[DVec3; 4]>, String> {
    let n = p.len();
    let lift = |q: [DVec3; 3]| {
        // a quadratic's cubic form: the same curve, degree raised
        [
            q[0],
            q[0] + (q[1] - q[0]) * (2.0 / 3.0),
            q[2] + (q[1] - q[2]) * (2.0 / 3.0),
            q[2],
        ]
    };
    if !bspline {
        if n < degree + 1 || !(n - 1).is_multiple_of(degree) {
            return Err(format!(
                "a degree-{degree} Bézier curve takes {degree} k + 1 control points, found {n}"
            ));
        }
        return Ok((0..(n - 1) / degree)
            .map(|i| {
                let s = &p[i * degree..=i * degree + degree];
                if degree == 3 {
                    [s[0], s[1], s[2], s[3]]
                } else {
                    lift([s[0], s[1], s[2]])
                }
            })
            .collect());
    }
    if n < degree + 1 {
        return Err(format!(
            "a degree-{degree} B-spline needs at least {} control points, found {n}",
            degree + 1
        ));
    }
    Ok((0..n - degree)
        .map(|i| {
            let s = &p[i..=i + degree];
            if degree == 3 {
                // the uniform cubic B-spline segment's Bézier points
                [
                    (s[0] + s[1] * 4.0 + s[2]) / 6.0,
                    (s[1] * 2.0 + s[2]) / 3.0,
                    (s[1] + s[2] * 2.0) / 3.0,
                    (s[1] + s[2] * 4.0 + s[3]) / 6.0,
                ]
            } else {
                lift([(s[0] + s[1]) * 0.5, s[1], (s[1] + s[2]) * 0.5])
            }
        })
        .collect())
}

/// A cubic Bézier segment at `t` and its derivative there.
fn bezier(b: &[DVec3; 4], t: f64) -> (DVec3, DVec3) {
    let s = 1.0 - t;
    let p = b[0] * (s * s * s)
        + b[1] * (3.0 * s * s * t)
        + b[2] * (3.0 * s * t * t)
        + b[3] * (t * t * t);
    let d = (b[1] - b[0]) * (3.0 * s * s)
        + (b[2] - b[1]) * (6.0 * s * t)
        + (b[3] - b[2]) * (3.0 * t * t);
    (p, d)
}

/// The tube around the segments, `steps` samples each, of width `w0` at the start to `w1` at
/// the end.
pub fn tube(segs: &[[DVec3; 4]], steps: usize, w0: f64, w1: f64) -> MeshData {
    let mut d = MeshData::default();
    let rings = segs.len() * steps + 1;
    let mut normal: Option<DVec3> = None;
    for k in 0..rings {
        let (s, t) = if k == rings - 1 {
            (segs.len() - 1, 1.0)
        } else {
            (k / steps, (k % steps) as f64 / steps as f64)
        };
        let (p, dp) = bezier(&segs[s], t);
        let tan = dp.try_normalize().unwrap_or(DVec3::Z);
        // parallel transport: the last ring's normal, made perpendicular to the new tangent
        let n = normal
            .map(|n| n - tan * n.dot(tan))
            .and_then(|n| n.try_normalize())
            .unwrap_or_else(|| tan.any_orthonormal_vector());
        normal = Some(n);
        let b = tan.cross(n);
        let u = k as f64 / (rings - 1) as f64;
        let r = 0.5 * (w0 + (w1 - w0) * u);
        for j in 0..=SIDES {
            let a = j as f64 / SIDES as f64 * std::f64::consts::TAU;
            let out = n * a.cos() + b * a.sin();
            d.positions.push((p + out * r).to_array().map(|c| c as f32));
            d.normals.push(out.to_array().map(|c| c as f32));
            d.uvs.push([u as f32, (j as f64 / SIDES as f64) as f32]);
        }
    }
    let at = |k: usize, j: usize| (k * (SIDES + 1) + j) as u32;
    for k in 0..rings - 1 {
        for j in 0..SIDES {
            d.indices.push([at(k, j), at(k + 1, j), at(k + 1, j + 1)]);
            d.indices.push([at(k, j), at(k + 1, j + 1), at(k, j + 1)]);
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_curve_is_a_tube_of_its_width() {
        let p: Vec<DVec3> = (0..4).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let segs = segments(&p, 3, false).unwrap();
        let m = tube(&segs, 8, 0.2, 0.2);
        for (v, n) in m.positions.iter().zip(&m.normals) {
            let (v, n) = (DVec3::from(v.map(f64::from)), DVec3::from(n.map(f64::from)));
            assert!(((v.y * v.y + v.z * v.z).sqrt() - 0.1).abs() < 1e-6, "{v:?}");
            assert!((n - DVec3::new(0.0, v.y, v.z) / 0.1).length() < 1e-5);
            assert!((-1e-9..=3.0 + 1e-9).contains(&v.x));
        }
        // a B-spline of collinear, evenly spaced points is the same line, from the second
        // point's neighbourhood: (p0 + 4 p1 + p2) / 6 = p1
        let b = segments(&p, 3, true).unwrap();
        assert_eq!(b.len(), 1);
        assert!(
            (b[0][0] - DVec3::X).length() < 1e-12 && (b[0][3] - DVec3::X * 2.0).length() < 1e-12
        );
        // the counts pbrt allows
        assert!(segments(&p[..3], 3, false).is_err());
        assert_eq!(segments(&p[..3], 2, false).unwrap().len(), 1);
        let seven: Vec<DVec3> = (0..7).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(segments(&seven, 3, false).unwrap().len(), 2);
        assert_eq!(segments(&seven, 3, true).unwrap().len(), 4);
    }

    #[test]
    fn a_bent_curve_does_not_twist_and_tapers() {
        // a quarter circle-ish arc; the width goes from 0.4 to 0.1
        let b = [[
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.55, 0.0),
            DVec3::new(0.55, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ]];
        let m = tube(&b, 16, 0.4, 0.1);
        let rings = m.positions.len() / (SIDES + 1);
        let centre = |k: usize| {
            (0..SIDES)
                .map(|j| DVec3::from(m.positions[k * (SIDES + 1) + j].map(f64::from)))
                .sum::<DVec3>()
                / SIDES as f64
        };
        let radius = |k: usize| {
            (DVec3::from(m.positions[k * (SIDES + 1)].map(f64::from)) - centre(k)).length()
        };
        assert!((radius(0) - 0.2).abs() < 1e-5 && (radius(rings - 1) - 0.05).abs() < 1e-5);
        // consecutive rings' first vertices stay on the same side (no twist between them)
        for k in 1..rings {
            let a = DVec3::from(m.normals[(k - 1) * (SIDES + 1)].map(f64::from));
            let c = DVec3::from(m.normals[k * (SIDES + 1)].map(f64::from));
            assert!(a.dot(c) > 0.95, "ring {k}");
        }
    }
}
