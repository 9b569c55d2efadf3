//! pbrt's partial quadrics (a sphere cut by `zmin`, `zmax` and `phimax`, a disk or cylinder cut
//! by `phimax`) as fine triangle meshes with their exact vertex normals and pbrt's `(u, v)`:
//! `u = phi / phimax`, and `v` along the sphere's `theta`, the disk's radius, the cylinder's
//! height. raydiant's own sphere, disk and cylinder are whole (and param their surfaces their
//! own way); a mesh of this resolution departs from the true surface by less than
//! `r (1 - cos(pi / 128))`, about `3e-4 r` (a sphere is 128 x 64 quads), and its normals are the surface's own.

use crate::shape::MeshData;
use std::f64::consts::PI;

/// Segments around a whole turn (fewer for a part of one).
const AROUND: f64 = 128.0;

/// A grid of `(nu + 1) x (nv + 1)` vertices from `f(u, v)` (position, normal), in two
/// triangles per cell.
pub(crate) fn grid(nu: usize, nv: usize, f: impl Fn(f64, f64) -> ([f64; 3], [f64; 3])) -> MeshData {
    let mut d = MeshData::default();
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f64 / nu as f64, j as f64 / nv as f64);
            let (p, n) = f(u, v);
            d.positions.push(p.map(|x| x as f32));
            d.normals.push(n.map(|x| x as f32));
            d.uvs.push([u as f32, v as f32]);
        }
    }
    let at = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
    for j in 0..nv {
        for i in 0..nu {
            d.indices.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            d.indices.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    d
}

/// Segments for an angle `a` (radians) of a whole turn's [`AROUND`].
fn segments(a: f64) -> usize {
    ((AROUND * a / (2.0 * PI)).ceil() as usize).max(4)
}

/// The sphere of radius `r` about the origin between heights `zmin` and `zmax`, from `phi = 0`
/// to `phimax` (radians) around `+z`: pbrt's `theta` from `acos(zmin / r)` to `acos(zmax / r)`.
pub fn sphere(r: f64, zmin: f64, zmax: f64, phimax: f64) -> MeshData {
    let (z0, z1) = (zmin.min(zmax).clamp(-r, r), zmin.max(zmax).clamp(-r, r));
    let (t0, t1) = ((z0 / r).acos(), (z1 / r).acos());
    let nv = segments(2.0 * (t0 - t1).abs()).max(2);
    grid(segments(phimax), nv, |u, v| {
        let (phi, theta) = (u * phimax, t0 + (t1 - t0) * v);
        let n = [
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        ];
        (n.map(|c| c * r), n)
    })
}

/// The disk (annulus) of radii `ri` to `r` at height `h`, from `phi = 0` to `phimax`, facing
/// `+z`; pbrt's `v` runs from the outer edge (0) to the inner (1).
pub fn disk(r: f64, ri: f64, h: f64, phimax: f64) -> MeshData {
    let rings = (segments(2.0 * PI) / 8).max(2);
    grid(segments(phimax), rings, |u, v| {
        let (phi, rho) = (u * phimax, r + (ri - r) * v);
        ([rho * phi.cos(), rho * phi.sin(), h], [0.0, 0.0, 1.0])
    })
}

/// The open cylinder of radius `r` about `+z` from `zmin` to `zmax`, from `phi = 0` to `phimax`.
pub fn cylinder(r: f64, zmin: f64, zmax: f64, phimax: f64) -> MeshData {
    grid(segments(phimax), 1, |u, v| {
        let (phi, z) = (u * phimax, zmin + (zmax - zmin) * v);
        (
            [r * phi.cos(), r * phi.sin(), z],
            [phi.cos(), phi.sin(), 0.0],
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(d: &MeshData) -> f64 {
        d.indices
            .iter()
            .map(|t| {
                let [a, b, c] =
                    t.map(|i| glam::DVec3::from(d.positions[i as usize].map(f64::from)));
                (b - a).cross(c - a).length() * 0.5
            })
            .sum()
    }

    #[test]
    fn the_parts_have_the_parts_areas_and_lie_on_their_surfaces() {
        // a sphere's zone between two heights has area 2 pi r (z1 - z0) (Archimedes), a part of
        // it phimax / 2 pi of that
        let s = sphere(2.0, -1.0, 1.5, PI);
        let want = 2.0 * PI * 2.0 * 2.5 * 0.5;
        assert!(
            (area(&s) - want).abs() < 1e-3 * want,
            "{} vs {want}",
            area(&s)
        );
        for (p, n) in s.positions.iter().zip(&s.normals) {
            let p = glam::DVec3::from(p.map(f64::from));
            assert!((p.length() - 2.0).abs() < 1e-5 && p.z >= -1.0 - 1e-5 && p.z <= 1.5 + 1e-5);
            assert!(p.y >= -1e-6, "phi in [0, pi]: {p:?}");
            assert!((glam::DVec3::from(n.map(f64::from)) - p / 2.0).length() < 1e-5);
        }
        let d = disk(1.0, 0.5, 0.2, PI / 2.0);
        let want = PI * (1.0 - 0.25) / 4.0;
        assert!((area(&d) - want).abs() < 1e-3 * want);
        let c = cylinder(0.5, -1.0, 1.0, 1.5 * PI);
        let want = 2.0 * PI * 0.5 * 2.0 * 0.75;
        assert!((area(&c) - want).abs() < 1e-3 * want);
        // pbrt's uv: u along phi, v along theta (from zmin's side)
        assert_eq!(s.uvs[0], [0.0, 0.0]);
        assert!((s.positions[0][2] + 1.0).abs() < 1e-6);
    }
}
