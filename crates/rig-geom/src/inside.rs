//! Point-in-closed-mesh test by ray parity.
//!
//! For each of the three axes, the triangles are projected onto the plane of the other
//! two and binned in a uniform grid; a query casts a ray along the positive axis and counts
//! the triangles it crosses. Rays are nudged off shared edges by a tiny offset; a ray that
//! still grazes an edge or vertex can miscount, so the answer is the majority of three axes.

use crate::{Real, Vec3};

#[derive(Debug, Clone)]
struct AxisGrid {
    axis: usize,
    u: usize,
    v: usize,
    min: [Real; 2],
    cell: [Real; 2],
    res: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

/// Answers "is this point inside the closed mesh?".
#[derive(Debug, Clone)]
pub struct InsideTester<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    grids: [AxisGrid; 3],
}

impl<'a> InsideTester<'a> {
    pub fn new(positions: &'a [Vec3], triangles: &'a [[u32; 3]]) -> InsideTester<'a> {
        // The three grids side by side on large meshes (each is a pass over the triangles).
        let grids = if triangles.len() >= 20_000 {
            std::thread::scope(|scope| {
                let other: Vec<_> = [1, 2]
                    .map(|axis| scope.spawn(move || AxisGrid::build(positions, triangles, axis)))
                    .into_iter()
                    .collect();
                let first = AxisGrid::build(positions, triangles, 0);
                let mut rest = other.into_iter().map(|h| h.join().expect("grid build panicked"));
                [first, rest.next().unwrap(), rest.next().unwrap()]
            })
        } else {
            [0, 1, 2].map(|axis| AxisGrid::build(positions, triangles, axis))
        };
        InsideTester { positions, triangles, grids }
    }

    /// Whether `p` is inside (majority of three ray-parity tests; the third ray is cast
    /// only when the first two disagree).
    pub fn contains(&self, p: Vec3) -> bool {
        let odd = |g: &AxisGrid| g.crossings(self.positions, self.triangles, p) % 2 == 1;
        let (a, b) = (odd(&self.grids[0]), odd(&self.grids[1]));
        if a == b {
            a
        } else {
            odd(&self.grids[2])
        }
    }
}

impl AxisGrid {
    fn build(positions: &[Vec3], triangles: &[[u32; 3]], axis: usize) -> AxisGrid {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut min = [Real::INFINITY; 2];
        let mut max = [Real::NEG_INFINITY; 2];
        for t in triangles {
            for &i in t {
                let p = positions[i as usize];
                min = [min[0].min(p[u]), min[1].min(p[v])];
                max = [max[0].max(p[u]), max[1].max(p[v])];
            }
        }
        let res = ((triangles.len() as f64).sqrt() as usize).clamp(1, 1024);
        let ext = [(max[0] - min[0]).max(1e-300), (max[1] - min[1]).max(1e-300)];
        let cell = [ext[0] / res as Real, ext[1] / res as Real];
        let mut grid = AxisGrid {
            axis,
            u,
            v,
            min,
            cell,
            res,
            start: vec![0; res * res + 1],
            items: Vec::new(),
        };
        // Two passes: count, then fill.
        for pass in 0..2 {
            let mut fill = grid.start.clone();
            for (f, t) in triangles.iter().enumerate() {
                let (c0, c1) = grid.cell_range(positions, t);
                for a in c0[0]..=c1[0] {
                    for b in c0[1]..=c1[1] {
                        let c = a * res + b;
                        if pass == 0 {
                            grid.start[c + 1] += 1;
                        } else {
                            grid.items[fill[c] as usize] = f as u32;
                            fill[c] += 1;
                        }
                    }
                }
            }
            if pass == 0 {
                for c in 0..res * res {
                    grid.start[c + 1] += grid.start[c];
                }
                grid.items = vec![0; grid.start[res * res] as usize];
            }
        }
        grid
    }

    fn cell_of(&self, x: Real, k: usize) -> usize {
        // Truncation is the floor for the non-negative values kept here (and cheaper than
        // libm's floor); a NaN becomes cell 0.
        (((x - self.min[k]) / self.cell[k]).max(0.0) as usize).min(self.res - 1)
    }

    fn cell_range(&self, positions: &[Vec3], t: &[u32; 3]) -> ([usize; 2], [usize; 2]) {
        let mut lo = [usize::MAX; 2];
        let mut hi = [0; 2];
        for &i in t {
            let p = positions[i as usize];
            let c = [self.cell_of(p[self.u], 0), self.cell_of(p[self.v], 1)];
            lo = [lo[0].min(c[0]), lo[1].min(c[1])];
            hi = [hi[0].max(c[0]), hi[1].max(c[1])];
        }
        (lo, hi)
    }

    fn crossings(&self, positions: &[Vec3], triangles: &[[u32; 3]], p: Vec3) -> usize {
        // Shift the ray off the lattice of shared edges and vertices by a tiny, irrational,
        // axis-specific offset, so a point on a triangulation diagonal is not counted twice.
        let k = 1e-9 * (self.axis + 1) as Real;
        let pu = p[self.u] + k * std::f64::consts::FRAC_1_SQRT_2 * self.cell[0] * self.res as Real;
        let pv = p[self.v] + k * 0.577_215_664_901_532_9 * self.cell[1] * self.res as Real;
        if pu < self.min[0] || pv < self.min[1] {
            return 0;
        }
        let c = self.cell_of(pu, 0) * self.res + self.cell_of(pv, 1);
        let mut n = 0;
        for &f in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
            let t = triangles[f as usize];
            let [a, b, cc] = t.map(|i| positions[i as usize]);
            let (a2, b2, c2) =
                ([a[self.u], a[self.v]], [b[self.u], b[self.v]], [cc[self.u], cc[self.v]]);
            let d = (b2[0] - a2[0]) * (c2[1] - a2[1]) - (c2[0] - a2[0]) * (b2[1] - a2[1]);
            if d == 0.0 {
                continue;
            }
            let w1 = ((pu - a2[0]) * (c2[1] - a2[1]) - (c2[0] - a2[0]) * (pv - a2[1])) / d;
            let w2 = ((b2[0] - a2[0]) * (pv - a2[1]) - (pu - a2[0]) * (b2[1] - a2[1])) / d;
            let w0 = 1.0 - w1 - w2;
            if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                continue;
            }
            let hit = w0 * a[self.axis] + w1 * b[self.axis] + w2 * cc[self.axis];
            if hit > p[self.axis] {
                n += 1;
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::unit_cube as cube;

    #[test]
    fn cube_inside_and_outside() {
        let (p, t) = cube();
        let s = InsideTester::new(&p, &t);
        assert!(s.contains([0.5, 0.5, 0.5]));
        assert!(s.contains([0.1, 0.9, 0.3]));
        // On the diagonal plane of the face triangulation: majority vote still right.
        assert!(s.contains([0.5, 0.5, 0.25]));
        assert!(!s.contains([1.5, 0.5, 0.5]));
        assert!(!s.contains([-0.5, 0.5, 0.5]));
        assert!(!s.contains([0.5, 0.5, 2.0]));
    }
}
