//! Spurious edges: edges far longer than their neighbourhood.
//!
//! For a vertex `v`, `m(v)` is the median length of its incident edges. Edge `(a, b)` of
//! length `l` is spurious when `l > local_ratio · max(m(a), m(b))` and
//! `l > global_ratio · median(all edge lengths)`: it must stand out both locally (so a
//! coarse region of an adaptive mesh is not hit) and globally (so a tiny detail is not).

use rig_geom::{dist, Real, Vec3};

use crate::Options;

#[derive(Debug)]
pub(crate) struct Spurious {
    pub removed: Vec<[u32; 2]>,
    pub median_length: Real,
    pub global_threshold: Real,
}

impl Spurious {
    pub(crate) fn none(positions: &[Vec3], edges: &[[u32; 2]]) -> Spurious {
        let lengths = lengths(positions, edges);
        Spurious {
            removed: Vec::new(),
            median_length: median(lengths),
            global_threshold: Real::INFINITY,
        }
    }
}

fn lengths(positions: &[Vec3], edges: &[[u32; 2]]) -> Vec<Real> {
    edges.iter().map(|&[a, b]| dist(positions[a as usize], positions[b as usize])).collect()
}

fn median(mut v: Vec<Real>) -> Real {
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

pub(crate) fn find(positions: &[Vec3], edges: &[[u32; 2]], options: &Options) -> Spurious {
    let len = lengths(positions, edges);
    let global = median(len.clone());
    let global_threshold = options.spurious_global_ratio * global;
    let removed = if len.iter().any(|&l| l > global_threshold) {
        let local = vertex_medians(positions.len(), edges, &len);
        edges
            .iter()
            .zip(&len)
            .filter(|&(&[a, b], &l)| {
                l > global_threshold
                    && l > options.spurious_local_ratio * local[a as usize].max(local[b as usize])
            })
            .map(|(e, _)| *e)
            .collect()
    } else {
        Vec::new()
    };
    Spurious { removed, median_length: global, global_threshold }
}

/// Median incident edge length per vertex (0 for isolated vertices).
fn vertex_medians(n: usize, edges: &[[u32; 2]], len: &[Real]) -> Vec<Real> {
    let (start, mut inc) = crate::topology::bucketed(n, || {
        edges.iter().zip(len).flat_map(|(&[a, b], &l)| [(a, l), (b, l)])
    });
    (0..n)
        .map(|v| {
            let s = &mut inc[start[v] as usize..start[v + 1] as usize];
            if s.is_empty() {
                0.0
            } else {
                let mid = s.len() / 2;
                *s.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_edge_between_two_fans_is_found() {
        // Two small fans of unit-ish edges, 100 apart, joined by one edge.
        let mut p = Vec::new();
        let mut e = Vec::new();
        for base in [0.0, 100.0] {
            let c = p.len() as u32;
            p.push([base, 0.0, 0.0]);
            for k in 0..6 {
                let t = k as f64;
                p.push([base + t.cos(), t.sin(), 0.0]);
                e.push([c, c + 1 + k]);
            }
        }
        e.push([0, 7]);
        let s = find(&p, &e, &Options::default());
        assert_eq!(s.removed, vec![[0, 7]]);
    }
}
