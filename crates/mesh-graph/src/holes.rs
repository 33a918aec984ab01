//! Closing cracks and filling small holes: what a torn export or a scan with dropouts
//! needs before it can be contracted as it is (DESIGN 3.1).
//!
//! - A **crack** is a pair of boundary vertices closer than a small fraction of the
//!   shortest edge at either of them: the two sides of a seam that a float round trip or
//!   a cut into pieces left apart (the tolerance weld works in fractions of the whole
//!   model; a crack is judged against its own triangles). They are welded.
//! - A **hole** is a boundary loop whose perimeter is at most a fraction of the diagonal.
//!   It is triangulated from its own vertices (no new vertex, so every welded vertex
//!   stays one of the user's): greedy ear clipping in the plane of the loop's normal,
//!   smallest angle first, no ear whose new edge already exists. Longer loops — a hand's
//!   open wrist, an open flat cut-out — stay open.

use rig_geom::{cross, dot, sub, FastSet, Real, Vec3};

use crate::topology::bucketed;

/// Boundary half-edges `[a, b]` (in their triangle's order) of `triangles` over `n`
/// vertices: the edges exactly one triangle uses.
pub(crate) fn boundary_half_edges(n: usize, triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let (start, mut bucket) = bucketed(n, || {
        triangles.iter().flat_map(|&t| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a != b).then(|| (a.min(b), (a.max(b), a < b)))
            })
        })
    });
    let mut out = Vec::new();
    for (lo, w) in start.windows(2).enumerate() {
        let b = &mut bucket[w[0] as usize..w[1] as usize];
        b.sort_unstable();
        for run in b.chunk_by(|x, y| x.0 == y.0) {
            if let [(hi, forward)] = run {
                let lo = lo as u32;
                out.push(if *forward { [lo, *hi] } else { [*hi, lo] });
            }
        }
    }
    out
}

/// Pairs of boundary vertices (of `boundary`'s half-edges) to weld: at most `ratio` of
/// the shortest triangle edge at either of them apart.
pub(crate) fn crack_pairs(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    boundary: &[[u32; 2]],
    ratio: Real,
) -> Vec<(u32, u32)> {
    if ratio <= 0.0 || boundary.is_empty() {
        return Vec::new();
    }
    let n = positions.len();
    let mut on_boundary = vec![false; n];
    for &[a, b] in boundary {
        on_boundary[a as usize] = true;
        on_boundary[b as usize] = true;
    }
    let mut shortest = vec![Real::INFINITY; n];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if on_boundary[a] || on_boundary[b] {
                let d = rig_geom::dist(positions[a], positions[b]);
                shortest[a] = shortest[a].min(d);
                shortest[b] = shortest[b].min(d);
            }
        }
    }
    let ids: Vec<u32> = (0..n as u32).filter(|&v| on_boundary[v as usize]).collect();
    // One search radius for all (the cell sweep takes one): the 90th percentile of the
    // boundary vertices' own radii, so one huge triangle cannot make every cell hold
    // every point. A vertex whose own radius is larger is welded only within this one.
    let mut radii: Vec<Real> =
        ids.iter().map(|&v| shortest[v as usize]).filter(|s| s.is_finite() && *s > 0.0).collect();
    if radii.is_empty() {
        return Vec::new();
    }
    let k = (radii.len() * 9 / 10).min(radii.len() - 1);
    let tol = ratio * *radii.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1;
    let points: Vec<Vec3> = ids.iter().map(|&v| positions[v as usize]).collect();
    let Some(close) = crate::weld::close_pairs(&points, tol) else { return Vec::new() };
    close
        .into_iter()
        .map(|(i, j)| (ids[i as usize], ids[j as usize]))
        .filter(|&(a, b)| {
            let own = ratio * shortest[a as usize].min(shortest[b as usize]);
            rig_geom::dist(positions[a as usize], positions[b as usize]) <= own
        })
        .collect()
}

/// What [`fill_holes`] did.
#[derive(Debug, Default)]
pub(crate) struct Filled {
    /// New triangles, oriented as the triangles around each hole.
    pub triangles: Vec<[u32; 3]>,
    pub holes_filled: u64,
    /// Boundary loops left open (too long, or no valid triangulation).
    pub holes_open: u64,
    /// The longest perimeter of a loop left open (0 if none), in the positions' units.
    pub largest_open: Real,
}

/// Loops longer than this many edges stay open (ear clipping is quadratic in it).
const MAX_HOLE_EDGES: usize = 2000;

/// Fills every boundary loop (of `boundary`'s half-edges) with a perimeter of at most
/// `max_perimeter`.
pub(crate) fn fill_holes(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    boundary: &[[u32; 2]],
    max_perimeter: Real,
) -> Filled {
    let mut out = Filled::default();
    let loops = boundary_loops(positions.len(), boundary);
    let n = positions.len();
    let mut on_loop = vec![false; n];
    for l in &loops {
        for &v in l {
            on_loop[v as usize] = true;
        }
    }
    // Edges between loop vertices: a diagonal must not be one of them already.
    let mut edges: FastSet<[u32; 2]> = FastSet::default();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if on_loop[a as usize] && on_loop[b as usize] {
                edges.insert([a.min(b), a.max(b)]);
            }
        }
    }
    // Each vertex's part and each part's area: a loop that bounds most of its part (a
    // loose triangle, a flat card) is the part's outline, not a hole in it — filling it
    // would make a flat double layer.
    let (part, parts) = rig_geom::components(n, triangles);
    let mut part_area = vec![0.0; parts];
    for t in triangles {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        part_area[part[t[0] as usize] as usize] += rig_geom::triangle_area(a, b, c);
    }
    for l in &loops {
        let perimeter: Real = (0..l.len())
            .map(|i| {
                rig_geom::dist(positions[l[i] as usize], positions[l[(i + 1) % l.len()] as usize])
            })
            .sum();
        let area = part_area[part[l[0] as usize] as usize];
        let filled = (perimeter <= max_perimeter && l.len() <= MAX_HOLE_EDGES)
            .then(|| clip_ears(positions, l, 0.5 * area, &mut edges))
            .flatten();
        match filled {
            Some(tris) => {
                out.triangles.extend(tris);
                out.holes_filled += 1;
            }
            None => {
                out.holes_open += 1;
                out.largest_open = out.largest_open.max(perimeter);
            }
        }
    }
    out
}

/// The boundary as simple loops of vertices, each in the order a triangle filling it
/// would run (against its neighbours' half-edges). A vertex where several holes touch
/// splits them into separate loops; a walk that gets stuck (inconsistently oriented
/// neighbours) gives no loop.
pub(crate) fn boundary_loops(n: usize, boundary: &[[u32; 2]]) -> Vec<Vec<u32>> {
    // The fill runs b → a along each boundary half-edge a → b.
    let (start, targets) = bucketed(n, || boundary.iter().map(|&[a, b]| (b, a)));
    let mut cursor: Vec<u32> = start[..n].to_vec();
    let mut next_out = |v: u32| -> Option<u32> {
        let v = v as usize;
        (cursor[v] < start[v + 1]).then(|| {
            cursor[v] += 1;
            targets[cursor[v] as usize - 1]
        })
    };
    let mut loops = Vec::new();
    let mut at: Vec<u32> = vec![u32::MAX; n];
    let mut firsts: Vec<u32> = boundary.iter().map(|e| e[1]).collect();
    firsts.sort_unstable();
    firsts.dedup();
    for first in firsts {
        let mut path: Vec<u32> = vec![first];
        at[first as usize] = 0;
        while let Some(&cur) = path.last() {
            let Some(next) = next_out(cur) else { break };
            let k = at[next as usize];
            if k != u32::MAX {
                // Closed a loop: path[k..] (next is path[k]).
                let l: Vec<u32> = path.drain(k as usize + 1..).collect();
                let mut lp = vec![next];
                lp.extend(l);
                for &v in &lp[1..] {
                    at[v as usize] = u32::MAX;
                }
                if lp.len() >= 3 {
                    loops.push(lp);
                }
            } else {
                at[next as usize] = path.len() as u32;
                path.push(next);
            }
        }
        for &v in &path {
            at[v as usize] = u32::MAX;
        }
    }
    loops
}

/// Triangulates the loop `l` (fill order) by ears, smallest angle first; `None` if some
/// step finds no ear whose new edge is not in `edges` already, or if the fill's area
/// reaches `max_area`. The new edges of a fill go into `edges`.
fn clip_ears(
    positions: &[Vec3],
    l: &[u32],
    max_area: Real,
    edges: &mut FastSet<[u32; 2]>,
) -> Option<Vec<[u32; 3]>> {
    let p = |v: u32| positions[v as usize];
    // Newell's normal: the loop's area vector, along which the fill faces.
    let mut normal = [0.0; 3];
    for i in 0..l.len() {
        let (a, b) = (p(l[i]), p(l[(i + 1) % l.len()]));
        normal[0] += (a[1] - b[1]) * (a[2] + b[2]);
        normal[1] += (a[2] - b[2]) * (a[0] + b[0]);
        normal[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    let mut poly: Vec<u32> = l.to_vec();
    let mut added: Vec<[u32; 2]> = Vec::new();
    let mut tris = Vec::with_capacity(l.len() - 2);
    let fail = |edges: &mut FastSet<[u32; 2]>, added: &[[u32; 2]]| {
        for e in added {
            edges.remove(e);
        }
        None
    };
    while poly.len() > 3 {
        let m = poly.len();
        // (convex, angle, index) of every ear whose diagonal is new.
        let mut ears: Vec<(bool, Real, usize)> = Vec::with_capacity(m);
        for i in 0..m {
            let (a, b, c) = (poly[(i + m - 1) % m], poly[i], poly[(i + 1) % m]);
            if a == c || edges.contains(&[a.min(c), a.max(c)]) {
                continue;
            }
            let (u, w) = (sub(p(a), p(b)), sub(p(c), p(b)));
            let (lu, lw) = (dot(u, u).sqrt(), dot(w, w).sqrt());
            let angle = if lu > 0.0 && lw > 0.0 {
                (dot(u, w) / (lu * lw)).clamp(-1.0, 1.0).acos()
            } else {
                0.0
            };
            let convex = dot(cross(sub(p(b), p(a)), sub(p(c), p(a))), normal) > 0.0;
            ears.push((convex, angle, i));
        }
        // Convex ears first, smallest angle first; a convex ear must hold no other loop
        // vertex (seen along the normal).
        ears.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.total_cmp(&y.1)).then(x.2.cmp(&y.2)));
        let chosen = ears.iter().find(|&&(convex, _, i)| {
            !convex || {
                let (a, b, c) = (poly[(i + m - 1) % m], poly[i], poly[(i + 1) % m]);
                !poly.iter().any(|&v| {
                    v != a && v != b && v != c && inside(p(v), [p(a), p(b), p(c)], normal)
                })
            }
        });
        let Some(&(_, _, i)) = chosen else { return fail(edges, &added) };
        let (a, b, c) = (poly[(i + m - 1) % m], poly[i], poly[(i + 1) % m]);
        tris.push([a, b, c]);
        let e = [a.min(c), a.max(c)];
        edges.insert(e);
        added.push(e);
        poly.remove(i);
    }
    tris.push([poly[0], poly[1], poly[2]]);
    let area: Real = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(p);
            rig_geom::triangle_area(a, b, c)
        })
        .sum();
    if area >= max_area {
        return fail(edges, &added);
    }
    Some(tris)
}

/// Whether `x` lies inside the triangle `t` as seen along `normal` (on its edges counts).
fn inside(x: Vec3, t: [Vec3; 3], normal: Vec3) -> bool {
    (0..3).all(|k| {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        dot(cross(sub(b, a), sub(x, a)), normal) >= 0.0
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::topology_counts;

    /// A closed double cone of 2 × `k` triangles around the z axis, its lower apex
    /// `depth` below the wavy rim.
    fn bicone(k: usize, depth: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut v = vec![[0.0, 0.0, 1.0], [0.0, 0.0, -depth]];
        for i in 0..k {
            let a = std::f64::consts::TAU * i as f64 / k as f64;
            v.push([a.cos(), a.sin(), 0.3 * (3.0 * a).sin()]);
        }
        let mut t = Vec::new();
        for i in 0..k as u32 {
            let (a, b) = (2 + i, 2 + (i + 1) % k as u32);
            t.push([0, a, b]);
            t.push([1, b, a]);
        }
        (v, t)
    }

    #[test]
    fn a_removed_cap_is_filled_closed_and_consistently_oriented() {
        let (v, t) = bicone(12, 5.0);
        // Remove the top cap: a wavy 12-gon hole, far smaller than the rest.
        let open: Vec<[u32; 3]> = t.iter().copied().filter(|t| t[0] != 0).collect();
        let boundary = boundary_half_edges(v.len(), &open);
        assert_eq!(boundary.len(), 12);
        let f = fill_holes(&v, &open, &boundary, 100.0);
        assert_eq!((f.holes_filled, f.holes_open, f.triangles.len()), (1, 0, 10));
        let mut all = open.clone();
        all.extend(&f.triangles);
        let c = topology_counts(v.len(), &all);
        assert_eq!((c.boundary_edges, c.nonmanifold_edges), (0, 0));
        // Consistent orientation: every edge is used once in each direction.
        let mut directed: Vec<[u32; 2]> =
            all.iter().flat_map(|t| (0..3).map(move |k| [t[k], t[(k + 1) % 3]])).collect();
        directed.sort_unstable();
        let n = directed.len();
        directed.dedup();
        assert_eq!(directed.len(), n, "an edge runs twice the same way");
        // Too long a loop stays open.
        let f = fill_holes(&v, &open, &boundary, 1.0);
        assert_eq!((f.holes_filled, f.holes_open), (0, 1));
        assert!(f.largest_open > 5.0);
        // A cap larger than half of what is left is the part's opening (a bowl), not a hole.
        let (v, t) = bicone(12, 0.5);
        let open: Vec<[u32; 3]> = t.iter().copied().filter(|t| t[0] != 0).collect();
        let f = fill_holes(&v, &open, &boundary_half_edges(v.len(), &open), 100.0);
        assert_eq!((f.holes_filled, f.holes_open), (0, 1));
    }

    #[test]
    fn a_loose_triangle_or_card_is_an_outline_not_a_hole() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        for t in [vec![[0, 1, 2]], vec![[0, 1, 2], [0, 2, 3]]] {
            let boundary = boundary_half_edges(v.len(), &t);
            let f = fill_holes(&v, &t, &boundary, 100.0);
            assert_eq!((f.holes_filled, f.holes_open, f.triangles.len()), (0, 1, 0));
        }
    }

    #[test]
    fn holes_touching_at_a_vertex_are_separate_loops() {
        // Two triangles' holes sharing vertex 0 in a fan of six around it.
        let mut v = vec![[0.0, 0.0, 0.0]];
        for i in 0..6 {
            let a = std::f64::consts::TAU * i as f64 / 6.0;
            v.push([a.cos(), a.sin(), 0.0]);
        }
        let fan: Vec<[u32; 3]> = (0..6u32).map(|i| [0, 1 + i, 1 + (i + 1) % 6]).collect();
        let open: Vec<[u32; 3]> = [0, 2, 3, 5].iter().map(|&i| fan[i]).collect();
        let boundary = boundary_half_edges(v.len(), &open);
        let loops = boundary_loops(v.len(), &boundary);
        // The outer rim with the two notches runs through vertex 0 twice: split in two.
        assert!(loops.iter().all(|l| {
            let mut s = l.clone();
            s.sort_unstable();
            s.windows(2).all(|w| w[0] != w[1])
        }));
        let total: usize = loops.iter().map(Vec::len).sum();
        assert_eq!(total, boundary.len());
    }

    #[test]
    fn crack_pairs_weld_a_seam_and_nothing_else() {
        let (v, t) = bicone(10, 1.0);
        // Split along the rim: the lower half gets its own copies, 1e-7 off.
        let mut pos = v.clone();
        let copy: Vec<u32> = (0..v.len() as u32)
            .map(|i| {
                if i >= 2 {
                    pos.push([v[i as usize][0] + 1e-7, v[i as usize][1], v[i as usize][2]]);
                    (pos.len() - 1) as u32
                } else {
                    i
                }
            })
            .collect();
        let split: Vec<[u32; 3]> =
            t.iter().map(|t| if t[0] == 1 { t.map(|x| copy[x as usize]) } else { *t }).collect();
        let boundary = boundary_half_edges(pos.len(), &split);
        assert_eq!(boundary.len(), 20);
        let mut pairs = crack_pairs(&pos, &split, &boundary, 0.05);
        pairs.sort_unstable();
        let expected: Vec<(u32, u32)> = (2..12).map(|i| (i, copy[i as usize])).collect();
        assert_eq!(pairs, expected);
        assert!(crack_pairs(&pos, &split, &boundary, 0.0).is_empty());
    }
}
