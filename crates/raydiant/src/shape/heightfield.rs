//! A height field: a grid of heights over a rectangle, each cell two triangles (POV-Ray's
//! `height_field`, and the fractal terrains of Musgrave's landscapes), intersected exactly
//! through a min/max mip hierarchy over the cells.
//!
//! In grid coordinates a sample `(i, j)` sits at `x = i`, `z = j` with its height `y = h(i, j)`
//! in `[0, 1]`; the box scales that to the scene. Cell `(i, j)` is the triangles
//! `(i, j) (i+1, j) (i, j+1)` and `(i+1, j+1) (i, j+1) (i+1, j)` (POV-Ray's diagonal). Level 0
//! of the hierarchy is the cells (their corners' lowest and highest heights, read from the
//! samples); level `k` holds, for each `2^k x 2^k` block of cells, the least and greatest
//! height in it. A ray is followed down from the whole field: a block is entered only where the
//! ray's height over its rectangle reaches the block's height range, its children front to back
//! by where the ray enters them, and a block entered beyond the nearest hit so far is skipped. So
//! a ray passes over high ground in a few large steps, and the cost grows with the levels (the
//! logarithm of the size), not with the cells under it.

use super::{Candidate, LocalHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// Where a field's heights came from.
#[derive(Clone, Debug, PartialEq)]
pub enum HeightSource {
    /// A greyscale image.
    Image(std::path::PathBuf),
    /// Musgrave's noise: ridged or not, samples a side, the fractal, the lowest octave's
    /// frequency across the field, the seed.
    Noise {
        /// The ridged multifractal (else fBm).
        ridged: bool,
        /// Samples a side.
        resolution: usize,
        /// The fractal's parameters.
        fractal: crate::noise::Fractal,
        /// Features of the lowest octave across the field.
        frequency: f64,
        /// Which noise.
        seed: u32,
    },
}

impl HeightSource {
    /// The heights of a noise source, `resolution^2` of them row by row, scaled to `[0, 1]`
    /// (rows in parallel: the same numbers on any number of threads).
    pub fn noise_heights(&self) -> Option<Vec<f32>> {
        use rayon::prelude::*;
        let HeightSource::Noise {
            ridged,
            resolution: n,
            fractal,
            frequency,
            seed,
        } = self
        else {
            return None;
        };
        let noise = crate::noise::Perlin::new(*seed as u64);
        let step = frequency / (*n - 1) as f64;
        let mut h = vec![0.0f32; n * n];
        h.par_chunks_mut(*n).enumerate().for_each(|(j, row)| {
            for (i, v) in row.iter_mut().enumerate() {
                let (x, y) = (i as f64 * step, j as f64 * step);
                // (off the lattice, where every octave of noise is zero)
                let (x, y) = (x + 0.5123, y + 0.2871);
                *v = if *ridged {
                    fractal.ridged(&noise, x, y)
                } else {
                    fractal.fbm(&noise, x, y)
                } as f32;
            }
        });
        let (lo, hi) = h
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let span = if hi > lo { hi - lo } else { 1.0 };
        h.par_iter_mut()
            .for_each(|v| *v = ((*v - lo) / span).clamp(0.0, 1.0));
        Some(h)
    }
}

/// The most samples a side.
pub const MAX_SAMPLES: usize = 8193;

/// A height field over the box `min`..`max`.
#[derive(Clone, Debug, PartialEq)]
pub struct Heightfield {
    /// The lowest corner: sample `(0, 0)` is at `(min.x, ., min.z)`, height 0 at `min.y`.
    pub min: Vec3,
    /// The highest: sample `(nx - 1, nz - 1)` at `(max.x, ., max.z)`, height 1 at `max.y`.
    pub max: Vec3,
    /// Samples along x.
    pub nx: usize,
    /// Samples along z.
    pub nz: usize,
    /// Heights in `[0, 1]`, row by row (`z` major): `h(i, j) = heights[j nx + i]`.
    pub heights: Vec<f32>,
    /// Shade with normals interpolated from the samples' (central differences) rather than
    /// each triangle's own.
    pub smooth: bool,
    /// Where the heights came from, for writing the scene back out (`None`: given as numbers).
    pub source: Option<HeightSource>,
    /// Level `k >= 1` of the hierarchy: its width and height in blocks, and each block's
    /// `[lowest, highest]`.
    levels: Vec<(usize, usize, Vec<[f32; 2]>)>,
    /// The heights' range (the box's y span, in heights).
    range: [f32; 2],
}

impl Heightfield {
    /// The field of `heights` (`nx x nz` of them, each in `[0, 1]`, at least 2 a side) over the
    /// box, or what is wrong.
    pub fn new(
        heights: Vec<f32>,
        nx: usize,
        nz: usize,
        min: Vec3,
        max: Vec3,
        smooth: bool,
    ) -> Result<Heightfield, String> {
        if nx < 2 || nz < 2 || nx > MAX_SAMPLES || nz > MAX_SAMPLES {
            return Err(format!(
                "{nx} x {nz} samples: a height field takes 2 to {MAX_SAMPLES} a side"
            ));
        }
        if heights.len() != nx * nz {
            return Err(format!("{} heights for {nx} x {nz} samples", heights.len()));
        }
        if let Some(k) = heights.iter().position(|h| !(0.0..=1.0).contains(h)) {
            return Err(format!(
                "sample ({}, {}) has height {}: heights are 0 to 1",
                k % nx,
                k / nx,
                heights[k]
            ));
        }
        if !(max - min).cmpgt(Vec3::ZERO).all() {
            return Err(format!(
                "min {:?} and max {:?} give a box with no volume",
                min.to_array(),
                max.to_array()
            ));
        }
        let mut f = Heightfield {
            min,
            max,
            nx,
            nz,
            heights,
            smooth,
            source: None,
            levels: Vec::new(),
            range: [0.0, 1.0],
        };
        // level 1 from the samples (a block of 2 x 2 cells spans 3 x 3 samples), then each
        // level from the one below
        let (cx, cz) = (nx - 1, nz - 1);
        let (mut w, mut h) = (cx.div_ceil(2), cz.div_ceil(2));
        let mut first = vec![[f32::INFINITY, f32::NEG_INFINITY]; w * h];
        for (bj, row) in first.chunks_mut(w).enumerate() {
            for (bi, b) in row.iter_mut().enumerate() {
                for j in 2 * bj..=(2 * bj + 2).min(cz) {
                    for i in 2 * bi..=(2 * bi + 2).min(cx) {
                        let v = f.h(i, j);
                        b[0] = b[0].min(v);
                        b[1] = b[1].max(v);
                    }
                }
            }
        }
        f.levels.push((w, h, first));
        while w > 1 || h > 1 {
            let (pw, ph) = (w, h);
            (w, h) = (w.div_ceil(2), h.div_ceil(2));
            let below = &f.levels.last().expect("a level").2;
            let mut next = vec![[f32::INFINITY, f32::NEG_INFINITY]; w * h];
            for bj in 0..h {
                for bi in 0..w {
                    let b = &mut next[bj * w + bi];
                    for j in 2 * bj..(2 * bj + 2).min(ph) {
                        for i in 2 * bi..(2 * bi + 2).min(pw) {
                            let c = below[j * pw + i];
                            b[0] = b[0].min(c[0]);
                            b[1] = b[1].max(c[1]);
                        }
                    }
                }
            }
            f.levels.push((w, h, next));
        }
        f.range = f.levels.last().expect("a level").2[0];
        Ok(f)
    }

    /// The height of sample `(i, j)`.
    #[inline]
    fn h(&self, i: usize, j: usize) -> f32 {
        self.heights[j * self.nx + i]
    }

    /// Grid units per object unit along each axis, and the grid's origin in object space.
    fn scale(&self) -> Vec3 {
        let span = self.max - self.min;
        Vec3::new(
            (self.nx - 1) as f32 / span.x,
            1.0 / span.y,
            (self.nz - 1) as f32 / span.z,
        )
    }

    /// The nearest hit: the ray in grid coordinates, followed down the hierarchy.
    pub fn hit(&self, ray: &Ray, t_max: f32) -> Option<Candidate> {
        let s = self.scale();
        let o = (ray.o - self.min) * s;
        let d = ray.d * s;
        let (o, d) = (o.to_array().map(f64::from), d.to_array().map(f64::from));
        let (cx, cz) = ((self.nx - 1) as f64, (self.nz - 1) as f64);
        // the stretch of t over a rectangle of cells [x0, x1] x [z0, z1], within (0, best)
        let slab = |a: f64, b: f64, k: usize, lo: &mut f64, hi: &mut f64| {
            if d[k] == 0.0 {
                if o[k] < a || o[k] > b {
                    *hi = f64::NEG_INFINITY;
                }
            } else {
                let (ta, tb) = ((a - o[k]) / d[k], (b - o[k]) / d[k]);
                *lo = lo.max(ta.min(tb));
                *hi = hi.min(ta.max(tb));
            }
        };
        let mut best = t_max as f64;
        let mut found: Option<Candidate> = None;
        // does the ray over [lo, hi] reach heights [h0, h1]?
        let reaches = |lo: f64, hi: f64, r: [f32; 2]| {
            let (ya, yb) = (o[1] + d[1] * lo, o[1] + d[1] * hi);
            ya.min(yb) <= r[1] as f64 + 1e-9 && ya.max(yb) >= r[0] as f64 - 1e-9
        };
        // the stack of blocks (level, i, j, t where the ray enters), nearest on top
        // (each level down leaves at most three siblings behind: 3 a level, on the stack)
        let top = self.levels.len();
        let mut stack = [(0usize, 0usize, 0usize, 0.0f64); 3 * 16 + 4];
        let mut sp;
        {
            let (mut lo, mut hi) = (0.0f64, best);
            slab(0.0, cx, 0, &mut lo, &mut hi);
            slab(0.0, cz, 2, &mut lo, &mut hi);
            if !(lo <= hi) || !reaches(lo, hi, self.range) {
                return None;
            }
            stack[0] = (top, 0, 0, lo);
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let (level, bi, bj, t_in) = stack[sp];
            if t_in >= best {
                continue;
            }
            if level == 0 {
                if let Some(c) = self.cell_hit(bi, bj, o, d, best) {
                    best = c.t as f64;
                    found = Some(c);
                }
                continue;
            }
            // the children one level down, each entered where the ray meets it
            let mut kids: [(usize, usize, f64); 4] = [(0, 0, 0.0); 4];
            let mut n = 0;
            let size = (1usize << (level - 1)) as f64;
            let (w, h) = if level == 1 {
                (self.nx - 1, self.nz - 1)
            } else {
                let l = &self.levels[level - 2];
                (l.0, l.1)
            };
            for j in 2 * bj..(2 * bj + 2).min(h) {
                for i in 2 * bi..(2 * bi + 2).min(w) {
                    let (x0, z0) = (i as f64 * size, j as f64 * size);
                    let (mut lo, mut hi) = (0.0f64, best);
                    slab(x0, (x0 + size).min(cx), 0, &mut lo, &mut hi);
                    slab(z0, (z0 + size).min(cz), 2, &mut lo, &mut hi);
                    if !(lo <= hi) {
                        continue;
                    }
                    let r = if level == 1 {
                        let c = [
                            self.h(i, j),
                            self.h(i + 1, j),
                            self.h(i, j + 1),
                            self.h(i + 1, j + 1),
                        ];
                        [
                            c[0].min(c[1]).min(c[2]).min(c[3]),
                            c[0].max(c[1]).max(c[2]).max(c[3]),
                        ]
                    } else {
                        self.levels[level - 2].2[j * w + i]
                    };
                    if reaches(lo, hi, r) {
                        kids[n] = (i, j, lo);
                        n += 1;
                    }
                }
            }
            // farthest first onto the stack, so the nearest comes off next
            kids[..n].sort_by(|a, b| b.2.total_cmp(&a.2));
            for &(i, j, t) in &kids[..n] {
                stack[sp] = (level - 1, i, j, t);
                sp += 1;
            }
        }
        found
    }

    /// The nearer hit of cell `(i, j)`'s two triangles in `(0, best)`, in grid coordinates:
    /// the plane through a triangle's corners, `n . (p - corner) = 0` with
    /// `n = (h0 - h1, 1, h0 - h2)` (its normal, from the two edges along x and z), then
    /// whether the point is inside it (`s, t >= 0` and `s + t <= 1` from its corner).
    fn cell_hit(
        &self,
        i: usize,
        j: usize,
        o: [f64; 3],
        d: [f64; 3],
        best: f64,
    ) -> Option<Candidate> {
        let y = |a: usize, b: usize| self.h(a, b) as f64;
        let (y00, y10, y01, y11) = (y(i, j), y(i + 1, j), y(i, j + 1), y(i + 1, j + 1));
        let (ox, oz) = (o[0] - i as f64, o[2] - j as f64);
        let mut out: Option<Candidate> = None;
        let mut near = best;
        let eps = 1e-9;
        // the lower triangle from corner (0, 0), the upper from corner (1, 1)
        for (tri, n, corner) in [
            (0u32, [y00 - y10, 1.0, y00 - y01], [0.0, y00, 0.0]),
            (1u32, [y01 - y11, 1.0, y10 - y11], [1.0, y11, 1.0]),
        ] {
            let dn = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
            if dn == 0.0 {
                continue;
            }
            let t = (n[0] * (corner[0] - ox) + n[1] * (corner[1] - o[1]) + n[2] * (corner[2] - oz))
                / dn;
            if !(t > 0.0 && t < near) {
                continue;
            }
            let (s, u) = (ox + t * d[0], oz + t * d[2]);
            let inside = if tri == 0 {
                s >= -eps && u >= -eps && s + u <= 1.0 + eps
            } else {
                s <= 1.0 + eps && u <= 1.0 + eps && s + u >= 1.0 - eps
            };
            if inside {
                near = t;
                out = Some(Candidate {
                    t: t as f32,
                    u: s.clamp(0.0, 1.0) as f32,
                    v: u.clamp(0.0, 1.0) as f32,
                    part: ((j * (self.nx - 1) + i) as u32) << 1 | tri,
                });
            }
        }
        out.filter(|c| c.t > 0.0)
    }

    /// The normal: the triangle's, or (smooth) the samples' normals blended bilinearly; uv
    /// across the box, `dp/du` along x.
    pub fn surface(&self, ray: &Ray, c: &Candidate) -> LocalHit {
        let p = ray.at(c.t);
        let cell = (c.part >> 1) as usize;
        let (i, j) = (cell % (self.nx - 1), cell / (self.nx - 1));
        let y = |a: usize, b: usize| self.h(a, b);
        let s = self.scale();
        // a grid-space normal to object space: the inverse transpose of the grid's scale
        let to_object = |n: Vec3| (n * s).normalize_or(Vec3::Y);
        let flat = if c.part & 1 == 0 {
            Vec3::new(y(i, j) - y(i + 1, j), 1.0, y(i, j) - y(i, j + 1))
        } else {
            Vec3::new(
                y(i, j + 1) - y(i + 1, j + 1),
                1.0,
                y(i + 1, j) - y(i + 1, j + 1),
            )
        };
        let ng = to_object(flat);
        let ns = if self.smooth {
            let (a, b) = (c.u, c.v);
            let n = self.sample_normal(i, j) * ((1.0 - a) * (1.0 - b))
                + self.sample_normal(i + 1, j) * (a * (1.0 - b))
                + self.sample_normal(i, j + 1) * ((1.0 - a) * b)
                + self.sample_normal(i + 1, j + 1) * (a * b);
            to_object(n)
        } else {
            ng
        };
        let span = self.max - self.min;
        let uv = Vec2::new((p.x - self.min.x) / span.x, (p.z - self.min.z) / span.z);
        LocalHit {
            t: c.t,
            p,
            ng,
            ns,
            uv,
            dpdu: Vec3::new(span.x, 0.0, 0.0),
            dpdv: Vec3::new(0.0, 0.0, span.z),
        }
    }

    /// A sample's normal in grid space, from the central differences of its neighbours'
    /// heights (one-sided at the edges).
    fn sample_normal(&self, i: usize, j: usize) -> Vec3 {
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(self.nx - 1));
        let (j0, j1) = (j.saturating_sub(1), (j + 1).min(self.nz - 1));
        let dx = (self.h(i1, j) - self.h(i0, j)) / (i1 - i0) as f32;
        let dz = (self.h(i, j1) - self.h(i, j0)) / (j1 - j0) as f32;
        Vec3::new(-dx, 1.0, -dz)
    }

    /// The nearest hit with its surface details.
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<LocalHit> {
        self.hit(ray, t_max).map(|c| self.surface(ray, &c))
    }

    /// The box, its height cut to the heights there are.
    pub fn bounds(&self) -> Aabb {
        let span = self.max.y - self.min.y;
        let pad = 1e-5 * span;
        Aabb {
            min: Vec3::new(
                self.min.x,
                self.min.y + self.range[0] * span - pad,
                self.min.z,
            ),
            max: Vec3::new(
                self.max.x,
                self.min.y + self.range[1] * span + pad,
                self.max.z,
            ),
        }
    }

    /// Each cell's two triangles in object space, each wound with its normal up (for tests
    /// against brute force, and for an area light).
    pub fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        let span = self.max - self.min;
        let at = move |i: usize, j: usize| {
            self.min
                + Vec3::new(
                    span.x * i as f32 / (self.nx - 1) as f32,
                    span.y * self.h(i, j),
                    span.z * j as f32 / (self.nz - 1) as f32,
                )
        };
        (0..self.nz - 1).flat_map(move |j| {
            (0..self.nx - 1).flat_map(move |i| {
                // wound so that (b - a) x (c - a) points up, the surface's front
                [
                    [at(i, j), at(i, j + 1), at(i + 1, j)],
                    [at(i + 1, j + 1), at(i + 1, j), at(i, j + 1)],
                ]
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shape::test_util::uniform;
    use crate::shape::Triangle;

    fn field(nx: usize, nz: usize, seed: u64) -> Heightfield {
        let n = crate::noise::Perlin::new(seed);
        let hs: Vec<f32> = (0..nx * nz)
            .map(|k| {
                let (i, j) = ((k % nx) as f64, (k / nx) as f64);
                (0.5 + 0.45 * n.noise(i * 0.31, j * 0.27)) as f32
            })
            .collect();
        Heightfield::new(
            hs,
            nx,
            nz,
            Vec3::new(-2.0, -0.5, -1.5),
            Vec3::new(2.0, 0.5, 1.5),
            false,
        )
        .unwrap()
    }

    #[test]
    fn hits_are_the_nearest_of_every_triangle_by_brute_force() {
        // odd and even sizes (blocks cut at the edges), rays from above, the side and below
        for (nx, nz) in [(17, 9), (32, 33), (5, 64)] {
            let f = field(nx, nz, nx as u64);
            let tris: Vec<Triangle> = f
                .triangles()
                .map(|[a, b, c]| Triangle::new(a, b, c))
                .collect();
            let mut s = 0xfeed_5eed_0000_0001u64 ^ nx as u64;
            let mut hits = 0;
            for _ in 0..400 {
                let mut u = || uniform(&mut s);
                let o = Vec3::new(u() * 8.0 - 4.0, u() * 3.0 - 1.0, u() * 6.0 - 3.0);
                let to = Vec3::new(u() * 4.0 - 2.0, u() - 0.5, u() * 3.0 - 1.5);
                let r = Ray::new(o, (to - o).normalize());
                let want = tris
                    .iter()
                    .filter_map(|t| t.intersect(&r, f32::INFINITY))
                    .map(|h| h.t)
                    .fold(f32::INFINITY, f32::min);
                let got = f.intersect(&r, f32::INFINITY);
                match (want.is_finite(), got) {
                    (true, Some(h)) => {
                        assert!(
                            (h.t - want).abs() < 1e-4 * want.max(1.0),
                            "{nx}x{nz} {r:?}: {} vs {want}",
                            h.t
                        );
                        assert!((h.p - r.at(h.t)).length() < 1e-4);
                        assert!(h.ng.y > 0.0);
                        hits += 1;
                    }
                    (false, None) => {}
                    (_, got) => panic!("{nx}x{nz} {r:?}: {got:?} vs {want}"),
                }
            }
            assert!(hits > 100, "{nx}x{nz}: {hits}");
        }
    }

    #[test]
    fn the_hierarchy_bounds_every_block_and_flat_ground_is_a_plane() {
        let f = field(33, 20, 3);
        // each level-1 block holds the heights of its samples
        let (w, _, l1) = &f.levels[0];
        for j in 0..19 {
            for i in 0..32 {
                let b = l1[(j / 2) * w + i / 2];
                for (a, c) in [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)] {
                    assert!(b[0] <= f.h(a, c) && f.h(a, c) <= b[1]);
                }
            }
        }
        assert_eq!(f.levels.last().unwrap().0, 1);
        // the triangles face up, as the surface's normal does (an area light emits that way)
        assert!(f.triangles().all(|[a, b, c]| (b - a).cross(c - a).y > 0.0));
        // heights all 0.25 over [-1, 1]: the plane y = -0.5 + 0.25, normal up
        let flat = Heightfield::new(
            vec![0.25; 40],
            8,
            5,
            Vec3::new(-1.0, -0.5, -1.0),
            Vec3::new(1.0, 0.5, 1.0),
            true,
        )
        .unwrap();
        let r = Ray::new(
            Vec3::new(0.3, 2.0, 0.2),
            Vec3::new(0.1, -1.0, 0.05).normalize(),
        );
        let h = flat.intersect(&r, f32::INFINITY).unwrap();
        assert!(
            (h.p.y + 0.25).abs() < 1e-6 && (h.ng - Vec3::Y).length() < 1e-6,
            "{h:?}"
        );
        assert!((h.ns - Vec3::Y).length() < 1e-6);
        let e = Heightfield::new(vec![1.5; 4], 2, 2, Vec3::ZERO, Vec3::ONE, false).unwrap_err();
        assert!(e.contains("height 1.5"), "{e}");
    }
}
