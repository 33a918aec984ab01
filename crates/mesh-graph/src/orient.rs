//! Consistent orientation: exports often flip some faces (a mirrored part, a patch
//! modelled inside out, a soup's triangles each wound its own way). The contraction's
//! medial balls follow the vertex normals, so a flipped patch sends them out of the
//! surface, and a hole's fill follows its rim's winding. Within each patch of triangles
//! joined by manifold edges, the triangles that cross an edge in the same direction as
//! their neighbour are flipped, the way most of the patch's triangles face winning.

use rig_geom::{cross, dot, Real, Vec3};

use crate::topology::bucketed;

/// Flips triangles of `triangles` (over `positions`) so that the two triangles of every
/// manifold edge cross it in opposite directions: each edge-connected patch faces out if
/// it is closed (positive enclosed volume), else the way most of its triangles face (on a
/// tie, its first triangle's way). Returns how many were flipped. A consistently oriented
/// mesh is left alone after one linear check, inward or not (`contract` reads the
/// orientation from the volume's sign); a non-orientable patch keeps the first
/// orientation the walk gives each triangle.
pub(crate) fn orient_consistently(positions: &[Vec3], triangles: &mut [[u32; 3]]) -> u64 {
    let n = positions.len();
    if consistent(n, triangles) {
        return 0;
    }
    // Half-edges by their lower vertex: (higher vertex, triangle, runs low → high).
    let (start, mut bucket) = bucketed(n, || {
        triangles.iter().enumerate().flat_map(|(f, &t)| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a != b).then(|| (a.min(b), (a.max(b), f as u32, a < b)))
            })
        })
    });
    // Each triangle's neighbours across manifold edges, with whether they run the same
    // way there (then one of the two must flip).
    let m = triangles.len();
    let mut links: Vec<(u32, u32, bool)> = Vec::new();
    for w in start.windows(2) {
        let b = &mut bucket[w[0] as usize..w[1] as usize];
        b.sort_unstable();
        for run in b.chunk_by(|x, y| x.0 == y.0) {
            if let [x, y] = run {
                if x.1 != y.1 {
                    links.push((x.1, y.1, x.2 == y.2));
                    links.push((y.1, x.1, x.2 == y.2));
                }
            }
        }
    }
    drop(bucket);
    let (lstart, adj) = bucketed(m, || links.iter().map(|&(f, g, same)| (f, (g, same))));
    drop(links);
    let mut side = vec![u8::MAX; m];
    let mut flipped = 0;
    let mut patch = Vec::new();
    for seed in 0..m {
        if side[seed] != u8::MAX {
            continue;
        }
        side[seed] = 0;
        patch.clear();
        patch.push(seed as u32);
        let mut k = 0;
        while k < patch.len() {
            let f = patch[k] as usize;
            k += 1;
            for &(g, same) in &adj[lstart[f] as usize..lstart[f + 1] as usize] {
                if side[g as usize] == u8::MAX {
                    side[g as usize] = side[f] ^ u8::from(same);
                    patch.push(g);
                }
            }
        }
        let closed = patch.iter().all(|&f| lstart[f as usize + 1] - lstart[f as usize] == 3);
        let flip = if closed {
            // Six times the volume the patch encloses as side 0 faces.
            let volume: Real = patch
                .iter()
                .map(|&f| {
                    let [a, b, c] = triangles[f as usize].map(|v| positions[v as usize]);
                    let v = dot(a, cross(b, c));
                    if side[f as usize] == 0 {
                        v
                    } else {
                        -v
                    }
                })
                .sum();
            if volume < 0.0 {
                0
            } else {
                1
            }
        } else {
            let other = patch.iter().filter(|&&f| side[f as usize] == 1).count();
            if 2 * other > patch.len() {
                0
            } else {
                1
            }
        };
        for &f in &patch {
            if side[f as usize] == flip {
                triangles[f as usize].swap(1, 2);
                flipped += 1;
            }
        }
    }
    flipped
}

/// Whether no two triangles cross an edge in the same direction: every directed
/// half-edge is unique.
fn consistent(n: usize, triangles: &[[u32; 3]]) -> bool {
    let (start, mut bucket) = bucketed(n, || {
        triangles
            .iter()
            .flat_map(|&t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])).filter(|(a, b)| a != b))
    });
    start.windows(2).all(|w| {
        let b = &mut bucket[w[0] as usize..w[1] as usize];
        b.sort_unstable();
        b.windows(2).all(|p| p[0] != p[1])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An octahedron with some faces flipped comes back as it was, facing out even when
    /// most faces were flipped; a consistent one is left alone, inward or not; an open
    /// patch faces the way most of its triangles do.
    #[test]
    fn flipped_faces_are_turned_back() {
        let (v, t0) = test_data::shapes::octahedron();
        let mut t = t0.clone();
        assert_eq!(orient_consistently(&v, &mut t), 0);
        assert_eq!(t, t0);
        let inward: Vec<[u32; 3]> = t0.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let mut t = inward.clone();
        assert_eq!(orient_consistently(&v, &mut t), 0);
        assert_eq!(t, inward);
        let mut t = t0.clone();
        for f in [1, 4, 6] {
            t[f].swap(0, 1);
        }
        assert_eq!(orient_consistently(&v, &mut t), 3);
        // The same cycles as before (a flip swaps the last two corners, a rotation of it
        // is the same triangle).
        for (a, b) in t.iter().zip(&t0) {
            let rotations = [*b, [b[1], b[2], b[0]], [b[2], b[0], b[1]]];
            assert!(rotations.contains(a), "{a:?} against {b:?}");
        }
        // Most faces flipped: closed, so it faces out again.
        let mut t = inward.clone();
        t[0] = t0[0];
        assert_eq!(orient_consistently(&v, &mut t), 7);
        assert_eq!(t, t0);
        // Open (the -z cap removed), most faces flipped: the majority wins.
        let mut t: Vec<[u32; 3]> = inward[..4].to_vec();
        t[0] = t0[0];
        assert_eq!(orient_consistently(&v, &mut t), 1);
        assert_eq!(t, inward[..4].to_vec());
    }
}
