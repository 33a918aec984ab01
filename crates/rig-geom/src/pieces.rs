//! Connected components of a triangle mesh, and its small separate pieces.
//!
//! A *small separate piece* (an eyeball, a tooth, a buckle, one strand of a tuft) is a
//! connected component of the triangles with less than [`PIECE_MAX_AREA`] of the mesh's
//! area and an extent under [`PIECE_MAX_EXTENT`] of its diagonal, and not the largest
//! component. `skeletonize` gives such pieces no joint of their own and `skinweights` binds
//! each rigidly to one bone.

use crate::{Aabb, Real, Vec3};

/// A piece is small below this fraction of the mesh's total area…
pub const PIECE_MAX_AREA: Real = 0.01;
/// …and this fraction of the mesh's bounding-box diagonal.
pub const PIECE_MAX_EXTENT: Real = 0.1;

/// Connected components of the triangles: for every vertex its component, and the number
/// of components (a vertex no triangle uses is a component of its own).
pub fn components(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut sets = crate::UnionFind::new(n);
    for t in triangles {
        sets.union(t[0], t[1]);
        sets.union(t[0], t[2]);
    }
    let mut label = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut comp = vec![0u32; n];
    for v in 0..n {
        let r = sets.find(v as u32) as usize;
        if label[r] == u32::MAX {
            label[r] = count;
            count += 1;
        }
        comp[v] = label[r];
    }
    (comp, count as usize)
}

/// The small separate pieces of the mesh, each as its sorted vertex list (see the module
/// docs), in order of their lowest vertex.
pub fn small_pieces(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let (comp, count) = components(positions.len(), triangles);
    if count < 2 {
        return Vec::new();
    }
    let mut area = vec![0.0; count];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        area[comp[t[0] as usize] as usize] += crate::triangle_area(a, b, c);
    }
    let total: Real = area.iter().sum();
    let diagonal = Aabb::of_points(positions).diagonal();
    let mut boxes = vec![Aabb::EMPTY; count];
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (v, &c) in comp.iter().enumerate() {
        boxes[c as usize].grow(positions[v]);
        members[c as usize].push(v as u32);
    }
    let largest = (0..count).max_by(|&x, &y| area[x].total_cmp(&area[y]).then(y.cmp(&x)));
    (0..count)
        .filter(|&c| Some(c) != largest)
        .filter(|&c| {
            area[c] > 0.0
                && area[c] < PIECE_MAX_AREA * total
                && boxes[c].diagonal() < PIECE_MAX_EXTENT * diagonal
        })
        .map(|c| std::mem::take(&mut members[c]))
        .collect()
}

/// Which of `n` vertices lie in one of `pieces` (as [`small_pieces`] gives them).
pub fn in_pieces(n: usize, pieces: &[Vec<u32>]) -> Vec<bool> {
    let mut in_piece = vec![false; n];
    for &v in pieces.iter().flatten() {
        in_piece[v as usize] = true;
    }
    in_piece
}

/// The triangles but those of the pieces marked in `in_piece` ([`in_pieces`]): the body.
/// (A triangle lies in one part, so its first corner says which.)
pub fn body_triangles(triangles: &[[u32; 3]], in_piece: &[bool]) -> Vec<[u32; 3]> {
    triangles.iter().filter(|t| !in_piece[t[0] as usize]).copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle whose first corner has the largest root: the old inline union joined
    /// its second corner and then re-pointed the first corner's stale root at the third,
    /// splitting it off again (camel_b's and alligator's raw OBJ triangles count 2 parts).
    #[test]
    fn a_triangle_is_one_component_whatever_its_corner_order() {
        let (comp, count) = components(4, &[[3, 1, 2]]);
        assert_eq!(count, 2);
        assert_eq!((comp[1], comp[2], comp[3]), (comp[1], comp[1], comp[1]));
        assert_ne!(comp[0], comp[1]);
    }

    /// A tetrahedron of size `s` at `o`, its vertices numbered from `base`.
    fn tetra(o: Vec3, s: Real, base: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![o, [o[0] + s, o[1], o[2]], [o[0], o[1] + s, o[2]], [o[0], o[1], o[2] + s]];
        let t = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        (p, t.iter().map(|f| f.map(|i| i + base)).collect())
    }

    #[test]
    fn a_tiny_separate_piece_is_small_and_the_body_is_not() {
        let (mut p, mut t) = tetra([0.0; 3], 1.0, 0);
        let (p2, t2) = tetra([0.2, 0.2, 0.2], 0.01, 4);
        p.extend(p2);
        t.extend(t2);
        // A large second part is not small.
        let (p3, t3) = tetra([2.0, 0.0, 0.0], 0.9, 8);
        p.extend(p3);
        t.extend(t3);
        let (comp, count) = components(p.len(), &t);
        assert_eq!(count, 3);
        assert_eq!(comp, [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2]);
        assert_eq!(small_pieces(&p, &t), vec![vec![4, 5, 6, 7]]);
    }
}
