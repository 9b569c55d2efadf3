//! A hash grid of disks for the photon integrators' range searches: SPPM's visible points (each
//! with its pixel's radius), VCM's light vertices (one radius a pass).

use crate::math::Vec3;

/// Disks (a centre and a radius each), hashed by the grid cells their bounding boxes overlap, to
/// find those that may hold a point.
pub(super) struct Grid {
    lo: Vec3,
    inv_cell: f32,
    res: [i64; 3],
    /// For each bucket, its range in `items`.
    starts: Vec<u32>,
    /// The disks' indices, bucket after bucket.
    items: Vec<u32>,
}

impl Grid {
    fn bucket(&self, c: [i64; 3]) -> usize {
        let h = (c[0].wrapping_mul(73_856_093))
            ^ (c[1].wrapping_mul(19_349_663))
            ^ (c[2].wrapping_mul(83_492_791));
        (h as u64 % (self.starts.len() as u64 - 1)) as usize
    }

    fn cell(&self, p: Vec3) -> [i64; 3] {
        let q = (p - self.lo) * self.inv_cell;
        [q.x as i64, q.y as i64, q.z as i64]
    }

    /// The grid of the disks `disk(i)` for `i` below `n` (`None`: no disk): cells twice the
    /// largest radius wide (or a millionth of the disks' extent, if that is more), so that a disk overlaps at most two a side; each disk listed once in
    /// each bucket it reaches, in the order of `i` (so a search's order is a function of the
    /// disks alone). `None` when there is no disk of a radius above zero.
    pub(super) fn new(n: usize, disk: impl Fn(usize) -> Option<(Vec3, f32)>) -> Option<Grid> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut max_r = 0.0f32;
        let mut count = 0usize;
        for (p, r) in (0..n).filter_map(&disk) {
            lo = lo.min(p - Vec3::splat(r));
            hi = hi.max(p + Vec3::splat(r));
            max_r = max_r.max(r);
            count += 1;
        }
        if count == 0 || !(max_r > 0.0) || !lo.is_finite() || !hi.is_finite() {
            return None;
        }
        // (no finer than a millionth of the extent: f32 cell coordinates stay exact, and a disk
        // still reaches at most two cells a side)
        let cell = (2.0 * max_r).max((hi - lo).max_element() / (1 << 20) as f32);
        let ext = (hi - lo) / cell;
        let res = [ext.x, ext.y, ext.z].map(|e| (e as i64).saturating_add(1).max(1));
        let mut grid = Grid {
            lo,
            inv_cell: 1.0 / cell,
            res,
            starts: vec![0; count + 1],
            items: Vec::new(),
        };
        let buckets_of = |grid: &Grid, p: Vec3, r: f32, out: &mut Vec<usize>| {
            out.clear();
            let (a, b) = (grid.cell(p - Vec3::splat(r)), grid.cell(p + Vec3::splat(r)));
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        out.push(grid.bucket([x, y, z]));
                    }
                }
            }
            out.sort_unstable();
            out.dedup();
        };
        // counting sort by bucket, in the disks' order
        let mut counts = vec![0u32; count + 1];
        let mut tmp = Vec::new();
        for (p, r) in (0..n).filter_map(&disk) {
            buckets_of(&grid, p, r, &mut tmp);
            for &b in &tmp {
                counts[b] += 1;
            }
        }
        let mut acc = 0u32;
        for (s, c) in grid.starts.iter_mut().zip(&counts) {
            *s = acc;
            acc += c;
        }
        grid.starts[count] = acc;
        grid.items = vec![0; acc as usize];
        let mut fill = grid.starts.clone();
        for i in 0..n {
            if let Some((p, r)) = disk(i) {
                buckets_of(&grid, p, r, &mut tmp);
                for &b in &tmp {
                    grid.items[fill[b] as usize] = i as u32;
                    fill[b] += 1;
                }
            }
        }
        Some(grid)
    }

    /// The disks that may hold `p` (a superset: the caller checks the distance).
    pub(super) fn near(&self, p: Vec3) -> &[u32] {
        &self.items[self.near_range(p)]
    }

    /// Where in [`Grid::items`] the disks that may hold `p` are.
    pub(super) fn near_range(&self, p: Vec3) -> std::ops::Range<usize> {
        let c = self.cell(p);
        if (0..3).any(|k| c[k] < 0 || c[k] >= self.res[k]) || !p.is_finite() {
            return 0..0;
        }
        let b = self.bucket(c);
        self.starts[b] as usize..self.starts[b + 1] as usize
    }

    /// Every bucket's disks, bucket after bucket (to lay out what the disks stand for in the
    /// order a search reads it).
    pub(super) fn items(&self) -> &[u32] {
        &self.items
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disks_far_apart_and_tiny_neither_overflow_nor_hang_and_are_found() {
        // an extent of 1e30 in cells of 1e-30 (a radius a mutated scene can ask for): the cells
        // widen to a millionth of the extent, each disk is still found where it is
        let disks = [
            (Vec3::ZERO, 1e-30),
            (Vec3::new(1e30, -1e30, 3.0), 1e-30),
            (Vec3::new(5.0, 5.0, 5.0), 1e-30),
        ];
        let g = Grid::new(disks.len(), |i| Some(disks[i])).unwrap();
        for (i, (p, _)) in disks.iter().enumerate() {
            assert!(g.near(*p).contains(&(i as u32)), "disk {i}");
        }
        assert!(g.near(Vec3::splat(f32::NAN)).is_empty());
    }
}
