//! Convex polygon: the lecture's recipe "plug the ray into the plane, solve for t, then check that
//! the point falls within the polygon".

use super::{plane_t, Candidate, LocalHit};
use crate::math::{orthonormal_basis, Aabb, Ray, Vec2, Vec3};

/// A convex polygon in one plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Its corners, counter-clockwise seen from the front.
    pub vertices: Vec<Vec3>,
    /// Unit normal, toward the front.
    pub normal: Vec3,
    tangent: Vec3,
    bitangent: Vec3,
}

/// Why a list of points is not a convex planar polygon.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PolygonError {
    TooFewVertices,
    Degenerate,
    NotPlanar,
    NotConvex,
}

impl std::error::Error for PolygonError {}

impl std::fmt::Display for PolygonError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PolygonError::TooFewVertices => "a polygon needs at least 3 vertices",
            PolygonError::Degenerate => "the polygon has no area",
            PolygonError::NotPlanar => "the polygon's vertices do not lie in one plane",
            PolygonError::NotConvex => {
                "the polygon is not convex (or its vertices are not in order)"
            }
        })
    }
}

impl Polygon {
    /// The normal follows the vertex order (counter-clockwise seen from the front). Newell's method
    /// gives it robustly as the sum of the edges' cross products.
    pub fn new(vertices: Vec<Vec3>) -> Result<Polygon, PolygonError> {
        if vertices.len() < 3 {
            return Err(PolygonError::TooFewVertices);
        }
        let n = vertices.len();
        let mut newell = Vec3::ZERO;
        for i in 0..n {
            newell += vertices[i].cross(vertices[(i + 1) % n]);
        }
        let normal = newell.normalize_or_zero();
        if normal == Vec3::ZERO || !normal.is_finite() {
            return Err(PolygonError::Degenerate);
        }
        let size = Aabb::from_points(vertices.iter().copied());
        let scale = (size.max - size.min).max_element();
        for v in &vertices {
            if (v - vertices[0]).dot(normal).abs() > 1e-4 * scale {
                return Err(PolygonError::NotPlanar);
            }
        }
        for i in 0..n {
            let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
            if (b - a).cross(c - b).dot(normal) < -1e-6 * scale * scale {
                return Err(PolygonError::NotConvex);
            }
        }
        let (tangent, bitangent) = orthonormal_basis(normal);
        Ok(Polygon {
            vertices,
            normal,
            tangent,
            bitangent,
        })
    }

    /// Inside a convex polygon the point is on the left of every edge (seen along the normal):
    /// `((V_{i+1} - V_i) x (P - V_i)) . n >= 0` for all `i`.
    #[inline]
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let v0 = self.vertices[0];
        let t = plane_t(ray, self.normal, self.normal.dot(v0), t_max)?;
        let p = ray.at(t);
        let n = self.vertices.len();
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            if (b - a).cross(p - a).dot(self.normal) < 0.0 {
                return None;
            }
        }
        Some(Candidate::at(t))
    }

    /// The surface at a hit: the polygon's normal, uv along two axes in its plane.
    #[inline]
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let q = p - self.vertices[0];
        let uv = Vec2::new(q.dot(self.tangent), q.dot(self.bitangent));
        LocalHit::flat(c.t, p, self.normal, uv)
    }

    /// The nearest hit with its surface details.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// A box around the corners.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.vertices.iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::*;

    fn hexagon() -> Polygon {
        let v = (0..6)
            .map(|k| {
                let a = k as f32 * std::f32::consts::PI / 3.0;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        Polygon::new(v).unwrap()
    }

    #[test]
    fn hit_and_miss() {
        let h = hexagon();
        assert!(close(h.normal, Vec3::Z, 1e-6));
        let r = ray([0.8, 0.0, 1.0], [0.0, 0.0, -1.0]);
        let hit = h.intersect(&r, f32::INFINITY).unwrap();
        check_hit(&r, &hit);
        // (0.0, 0.9) is inside the unit circle but outside the hexagon (apothem 0.866)
        assert!(h
            .intersect(&ray([0.0, 0.9, 1.0], [0.0, 0.0, -1.0]), f32::INFINITY)
            .is_none());
        assert!(h
            .intersect(&ray([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_none());
        assert!(h
            .intersect(&ray([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]), f32::INFINITY)
            .is_some());
    }

    #[test]
    fn rejects_bad_polygons() {
        let p = |v: &[[f32; 3]]| Polygon::new(v.iter().map(|a| Vec3::from(*a)).collect());
        assert_eq!(
            p(&[[0.0; 3], [1.0, 0.0, 0.0]]),
            Err(PolygonError::TooFewVertices)
        );
        assert_eq!(
            p(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]),
            Err(PolygonError::Degenerate)
        );
        assert_eq!(
            p(&[[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 0.0]]),
            Err(PolygonError::NotPlanar)
        );
        assert_eq!(
            p(&[
                [0.0; 3],
                [2.0, 0.0, 0.0],
                [1.0, 0.5, 0.0],
                [2.0, 2.0, 0.0],
                [0.0, 2.0, 0.0]
            ]),
            Err(PolygonError::NotConvex)
        );
    }
}
