//! Bone heat (Baran & Popović 2007, "Automatic rigging and animation of 3D characters",
//! ACM TOG 26(3), doi:10.1145/1276377.1276467, §4) — Blender's "automatic weights".
//!
//! Each joint's weights `w_j` (`#V`) are the equilibrium of heat diffusing over the surface
//! from the bones it drives:
//!
//! ```text
//! (−Δ + H) w_j = H p_j        ⇔        (L + M H) w_j = M H p_j
//! ```
//!
//! `L` (`#V × #V`) is the cotangent stiffness matrix, `L_ik = −½ (cot α_ik + cot β_ik)` on
//! each graph edge (cosines clamped to ±0.999 and each cotangent ≥ 0, so `L` is an M-matrix
//! and every weight stays in [0, 1]); joining edges (mesh-graph's links between separate
//! parts) weigh 1 so heat reaches parts that see no bone. `M` holds the barycentric vertex
//! areas, `Δ = −M⁻¹L`. `H_ii = c·k_i / d_i²`: `d_i` is the distance from vertex `i` to its
//! nearest bone, `k_i` the number of bones within `(1 + 10⁻⁴)·d_i` that are *visible* from
//! it (the segment to the bone's nearest point crosses no triangle), and `p_j(i)` the share
//! of those that joint `j` drives. A vertex whose nearest bone is hidden gets no source and
//! its weights from its neighbours. A mesh component from none of whose vertices any bone
//! is visible is heated regardless of visibility.
//!
//! `L` is positive semi-definite with the constants as kernel on a connected graph and
//! `M H ≥ 0` is diagonal, so the matrix is positive definite once one vertex is heated:
//! one sparse Cholesky factorisation (faer), then one solve per joint, the joints split
//! across threads. Because `Σ_j p_j = 1` wherever `H > 0`, the weights of every vertex sum
//! to 1 before they are cut to the strongest few.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use rig_geom::{norm, Real, TriangleBvh, Vec3};
use rig_ir::HeatReport;

use crate::pieces::{components, Bones};
use crate::Nearest;

/// Bones within this relative distance of the nearest one share its heat.
const TIE: Real = 1e-4;
/// Distances to a bone are clamped below to this (normalised units).
const MIN_DISTANCE: Real = 1e-4;
/// Cosines are clamped to this magnitude (|cot| ≤ 22.3).
const COS_CLAMP: Real = 0.999;
/// Every graph edge weighs at least this, so that the graph stays connected where all
/// cotangents of an edge vanish.
const MIN_EDGE_WEIGHT: Real = 1e-6;
/// Visibility segments ignore crossings this close (as a fraction of their length) to
/// either end.
const SEGMENT_MARGIN: Real = 1e-6;
/// Weights below this are dropped from the per-vertex lists.
const MIN_WEIGHT: Real = 1e-9;
/// Right-hand sides solved together.
const CHUNK: usize = 8;

/// The surface the heat equation runs on (normalised coordinates).
#[derive(Debug)]
pub(crate) struct Surface<'a> {
    pub positions: &'a [Vec3],
    pub triangles: &'a [[u32; 3]],
    /// Graph edges `a < b`, sorted, unique; `joining[e]` marks links between parts.
    pub edges: Vec<[u32; 2]>,
    pub joining: Vec<bool>,
}

/// Why bone heat could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum HeatError {
    #[error("no bone is visible from any vertex of the mesh and none is near it")]
    NoSource,
    #[error("the heat system could not be factorised ({0}); is the mesh degenerate?")]
    Factorisation(String),
}

/// Heat sources: `h[i] = M_i H_i`, and for every joint its `(vertex, M_i H_i p_j(i))`.
struct Sources {
    mh: Vec<Real>,
    of_joint: Vec<Vec<(u32, Real)>>,
    hidden: u64,
    blind_components: u64,
}

/// The `keep` strongest joints of every vertex (weights as negated keys of [`Nearest`]),
/// and what was done.
pub(crate) fn solve(
    surface: &Surface<'_>,
    bones: &Bones,
    joints: usize,
    strength: Real,
    keep: usize,
    threads: usize,
    progress: Option<&rig_ir::Progress>,
) -> Result<(Nearest, HeatReport), HeatError> {
    let n = surface.positions.len();
    let area = vertex_areas(surface.positions, surface.triangles);
    let sources = sources(surface, bones, joints, strength, &area, threads);
    if sources.of_joint.iter().all(Vec::is_empty) {
        return Err(HeatError::NoSource);
    }
    let matrix = assemble(surface, &sources.mh);
    let symbolic = SymbolicLlt::try_new(matrix.symbolic(), Side::Lower)
        .map_err(|e| HeatError::Factorisation(format!("{e:?}")))?;
    let llt = Llt::try_new_with_symbolic(symbolic, matrix.as_ref(), Side::Lower)
        .map_err(|e| HeatError::Factorisation(e.to_string()))?;
    drop(matrix);

    let work: Vec<usize> = (0..joints).filter(|&j| !sources.of_joint[j].is_empty()).collect();
    let chunks: Vec<&[usize]> = work.chunks(CHUNK).collect();
    let threads = threads.clamp(1, chunks.len().max(1));
    if let Some(p) = progress {
        p.start(work.len());
    }
    let parts: Vec<Nearest> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (chunks, llt, sources) = (&chunks, &llt, &sources);
                scope.spawn(move || {
                    let mut top = Nearest::new(n, keep);
                    for cols in chunks.iter().skip(t).step_by(threads) {
                        let mut x = Mat::<Real>::zeros(n, cols.len());
                        for (q, &j) in cols.iter().enumerate() {
                            for &(i, v) in &sources.of_joint[j] {
                                x[(i as usize, q)] = v;
                            }
                        }
                        llt.solve_in_place(x.as_mut());
                        if let Some(p) = progress {
                            p.add(cols.len());
                        }
                        for (q, &j) in cols.iter().enumerate() {
                            let col = x.col(q);
                            for i in 0..n {
                                let w = col[i];
                                if w > MIN_WEIGHT {
                                    top.insert(i, -w, j as u32);
                                }
                            }
                        }
                    }
                    top
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bone heat worker panicked")).collect()
    });
    let mut parts = parts.into_iter();
    let mut top = parts.next().unwrap_or_else(|| Nearest::new(n, keep));
    for p in parts {
        top.merge(&p);
    }
    let report = HeatReport {
        vertices: n as u64,
        on_proxy: false,
        hidden_vertices: sources.hidden,
        components_without_visible_bone: sources.blind_components,
        unweighted_vertices: 0,
        island_influences_removed: 0,
    };
    Ok((top, report))
}

/// Barycentric vertex areas: a third of every incident triangle's area.
fn vertex_areas(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Real> {
    let mut area = vec![0.0; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let third = rig_geom::triangle_area(a, b, c) / 3.0;
        for &i in t {
            area[i as usize] += third;
        }
    }
    area
}

/// `H`, `p` and visibility for every vertex (see the module docs), vertices split across
/// threads.
fn sources(
    surface: &Surface<'_>,
    bones: &Bones,
    joints: usize,
    strength: Real,
    area: &[Real],
    threads: usize,
) -> Sources {
    let positions = surface.positions;
    let triangles = surface.triangles;
    let n = positions.len();
    let bvh = TriangleBvh::new(positions, triangles);
    // Per vertex: (d², visible owners); computed in parallel blocks.
    let block = n.div_ceil(threads.max(1)).max(1);
    let per_vertex: Vec<(Real, Vec<u32>, Vec<u32>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..n)
            .step_by(block)
            .map(|start| {
                let bvh = &bvh;
                scope.spawn(move || {
                    let mut stack = Vec::new();
                    let mut out = Vec::with_capacity(block);
                    for i in start..(start + block).min(n) {
                        out.push(vertex_sources(i, positions, triangles, bones, bvh, &mut stack));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("bone heat visibility worker panicked"))
            .collect()
    });

    // Components none of whose vertices sees a bone are heated without visibility.
    let (comp, count) = components(n, triangles);
    let mut sees = vec![false; count];
    for (i, (_, visible, _)) in per_vertex.iter().enumerate() {
        if !visible.is_empty() {
            sees[comp[i] as usize] = true;
        }
    }
    let blind = |c: u32| !sees[c as usize];
    let blind_components = {
        let mut seen = vec![false; count];
        let mut k = 0;
        for (i, &c) in comp.iter().enumerate() {
            // Only components with surface count (isolated vertices carry no heat anyway).
            if blind(c) && area[i] > 0.0 && !seen[c as usize] {
                seen[c as usize] = true;
                k += 1;
            }
        }
        k
    };

    let mut mh = vec![0.0; n];
    let mut of_joint: Vec<Vec<(u32, Real)>> = vec![Vec::new(); joints];
    let mut hidden = 0;
    for (i, (d2, visible, nearest)) in per_vertex.iter().enumerate() {
        let owners = if !visible.is_empty() {
            visible
        } else if blind(comp[i]) {
            nearest
        } else {
            hidden += 1;
            continue;
        };
        let d = d2.sqrt().max(MIN_DISTANCE);
        let k = owners.len() as Real;
        let h = strength * k / (d * d);
        mh[i] = area[i] * h;
        if mh[i] == 0.0 {
            continue;
        }
        // Each owner's share p_j(i) = (its bones among the k) / k.
        for &o in owners {
            let v = mh[i] / k;
            match of_joint[o as usize].last_mut() {
                Some(last) if last.0 == i as u32 => last.1 += v,
                _ => of_joint[o as usize].push((i as u32, v)),
            }
        }
    }
    Sources { mh, of_joint, hidden, blind_components }
}

/// For vertex `i`: the squared distance to its nearest bone, the owners of the tied
/// nearest bones visible from it, and the owners of all tied nearest bones.
fn vertex_sources(
    i: usize,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    bones: &Bones,
    bvh: &TriangleBvh<'_>,
    stack: &mut Vec<u32>,
) -> (Real, Vec<u32>, Vec<u32>) {
    let p = positions[i];
    let mut best = Real::INFINITY;
    for k in 0..bones.len() {
        best = best.min(bones.nearest_point(k, p).0);
    }
    let limit = best * (1.0 + TIE) * (1.0 + TIE);
    let mut visible = Vec::new();
    let mut nearest = Vec::new();
    let v = i as u32;
    for k in 0..bones.len() {
        let (d2, q) = bones.nearest_point(k, p);
        if d2 > limit {
            continue;
        }
        nearest.push(bones.owner[k]);
        let skip = |f: u32| triangles[f as usize].contains(&v);
        if !bvh.segment_hits(p, q, SEGMENT_MARGIN, skip, stack) {
            visible.push(bones.owner[k]);
        }
    }
    visible.sort_unstable();
    nearest.sort_unstable();
    (best, visible, nearest)
}

/// The lower triangle of `L + M H` in CSC.
fn assemble(surface: &Surface<'_>, mh: &[Real]) -> SparseColMat<usize, Real> {
    let n = surface.positions.len();
    let edges = &surface.edges;
    // Column k of the lower triangle: the diagonal, then every edge (k, b), b > k.
    let mut col_ptr = vec![0usize; n + 1];
    for e in edges {
        col_ptr[e[0] as usize + 1] += 1;
    }
    for k in 0..n {
        col_ptr[k + 1] += col_ptr[k] + 1;
    }
    // Edge e sits at col_ptr[a] + 1 + (its rank among the edges of a).
    let mut slot = vec![0usize; edges.len()];
    let mut row_idx = vec![0usize; col_ptr[n]];
    {
        let mut fill: Vec<usize> = col_ptr[..n].iter().map(|&s| s + 1).collect();
        for k in 0..n {
            row_idx[col_ptr[k]] = k;
        }
        for (e, &[a, b]) in edges.iter().enumerate() {
            slot[e] = fill[a as usize];
            row_idx[slot[e]] = b as usize;
            fill[a as usize] += 1;
        }
    }
    let find = |a: u32, b: u32| -> Option<usize> {
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        edges.binary_search(&[a, b]).ok()
    };
    let mut w = vec![0.0; edges.len()];
    for t in surface.triangles {
        let p = t.map(|i| surface.positions[i as usize]);
        if !(norm(rig_geom::triangle_normal(p[0], p[1], p[2])) > 0.0) {
            continue;
        }
        for k in 0..3 {
            let cot = rig_geom::corner_cotangent(p, k, COS_CLAMP);
            if let Some(e) = find(t[(k + 1) % 3], t[(k + 2) % 3]) {
                w[e] += 0.5 * cot;
            }
        }
    }
    let mut values = vec![0.0; row_idx.len()];
    for (k, &x) in mh.iter().enumerate() {
        values[col_ptr[k]] = x;
    }
    for (e, &[a, b]) in edges.iter().enumerate() {
        let we = if surface.joining[e] { 1.0 } else { w[e].max(MIN_EDGE_WEIGHT) };
        values[slot[e]] = -we;
        values[col_ptr[a as usize]] += we;
        values[col_ptr[b as usize]] += we;
    }
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed tube along x (`rings` rings of `seg` vertices, capped), radius `r`.
    fn tube(rings: usize, seg: usize, len: Real, r: Real) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for a in 0..rings {
            let x = len * a as Real / (rings - 1) as Real;
            for s in 0..seg {
                let t = std::f64::consts::TAU * s as Real / seg as Real;
                p.push([x, r * t.cos(), r * t.sin()]);
            }
        }
        let mut t = Vec::new();
        let id = |a: usize, s: usize| (a * seg + s % seg) as u32;
        for a in 0..rings - 1 {
            for s in 0..seg {
                t.push([id(a, s), id(a + 1, s), id(a + 1, s + 1)]);
                t.push([id(a, s), id(a + 1, s + 1), id(a, s + 1)]);
            }
        }
        let (c0, c1) = (p.len() as u32, p.len() as u32 + 1);
        p.push([0.0, 0.0, 0.0]);
        p.push([len, 0.0, 0.0]);
        for s in 0..seg {
            t.push([c0, id(0, s + 1), id(0, s)]);
            t.push([c1, id(rings - 1, s), id(rings - 1, s + 1)]);
        }
        (p, t)
    }

    fn surface<'a>(p: &'a [Vec3], t: &'a [[u32; 3]]) -> Surface<'a> {
        let mut edges: Vec<[u32; 2]> = t
            .iter()
            .flat_map(|f| [[f[0], f[1]], [f[1], f[2]], [f[2], f[0]]])
            .map(|[a, b]| if a < b { [a, b] } else { [b, a] })
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let joining = vec![false; edges.len()];
        Surface { positions: p, triangles: t, edges, joining }
    }

    #[test]
    fn two_bones_of_a_tube_share_it_smoothly_and_sum_to_one() {
        let (p, t) = tube(21, 12, 1.0, 0.1);
        let s = surface(&p, &t);
        // Joints at x = 0.05, 0.5, 0.95: joint 0 drives the left half, joint 1 the right.
        let centre = [[0.05, 0.0, 0.0], [0.5, 0.0, 0.0], [0.95, 0.0, 0.0]];
        let bones = Bones::new(&centre, &[vec![1], vec![2], vec![]], &p);
        let (top, report) = solve(&s, &bones, 3, 1.0, 3, 2, None).unwrap();
        assert_eq!(report.hidden_vertices, 0);
        for i in 0..p.len() {
            let (d, j) = (&top.d[i * 3..i * 3 + 3], &top.j[i * 3..i * 3 + 3]);
            let sum: Real = d.iter().filter(|x| x.is_finite()).map(|x| -x).sum();
            assert!((sum - 1.0).abs() < 1e-9, "vertex {i}: {sum}");
            let x = p[i][0];
            // Far from the middle joint each half belongs to its own bone.
            if x < 0.3 {
                assert_eq!(j[0], 0, "vertex {i} at {x}");
                assert!(-d[0] > 0.9, "vertex {i} at {x}: {}", -d[0]);
            }
            if (0.7..0.9).contains(&x) {
                assert_eq!(j[0], 1, "vertex {i} at {x}");
            }
        }
        // Across the middle the weight of joint 0 falls monotonically.
        let w0 =
            |i: usize| (0..3).find(|&q| top.j[i * 3 + q] == 0).map_or(0.0, |q| -top.d[i * 3 + q]);
        let ring: Vec<Real> = (0..21).map(|a| w0(a * 12)).collect();
        assert!(ring.windows(2).all(|w| w[1] <= w[0] + 1e-9), "{ring:?}");
        assert!(ring[8] > 0.5 && ring[12] < 0.5, "{ring:?}");
    }

    #[test]
    fn a_bone_outside_a_closed_mesh_hidden_from_it_heats_nothing() {
        // Two tubes side by side; the bone runs inside the first only. Vertices of the
        // second look at it through the first's wall or their own, and are hidden.
        let (p, t) = tube(11, 8, 1.0, 0.1);
        let s = surface(&p, &t);
        let centre = [[0.1, 0.0, 0.0], [0.9, 0.0, 0.0]];
        let bones = Bones::new(&centre, &[vec![1], vec![]], &p);
        let (_, report) = solve(&s, &bones, 2, 1.0, 2, 1, None).unwrap();
        assert_eq!(report.hidden_vertices, 0, "a tube sees its own bone");
        let outside = [[0.1, 0.5, 0.0], [0.9, 0.5, 0.0]];
        let bones = Bones::new(&outside, &[vec![1], vec![]], &p);
        let (_, report) = solve(&s, &bones, 2, 1.0, 2, 1, None).unwrap();
        // The side facing away from the bone is hidden behind the side facing it, and the
        // one component still sees it, so nothing is heated without visibility.
        assert!(report.hidden_vertices > 20, "{report:?}");
        assert_eq!(report.components_without_visible_bone, 0);
    }
}
