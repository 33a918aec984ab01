//! The contraction Laplacian L and the normal matrix `A = W_L² LᵀL + W_H²`.
//!
//! L (`#W × #W`) has, in row i, `L_ij = ω_ij` for every graph neighbour j and
//! `L_ii = −Σ_j ω_ij`, with `ω_ij = cot α_ij + cot β_ij` (the angles opposite edge ij),
//! assembled per face with the robustness rules of DESIGN 3.2: cosines clamped to ±0.999,
//! each cotangent ≥ 0, faces of (near) zero area skipped, and a row whose weights are not
//! finite or vanish falls back to uniform weights. Joining edges always weigh 1, so
//! separate parts contract together — but small separate pieces, whose joining edges are
//! left out ([`detached_vertices`]); spurious edges removed by `mesh-graph` weigh 0.
//! Because of fallback rows L need not be symmetric; `A` is symmetric positive definite
//! whenever every `W_H,i > 0`.
//!
//! Both patterns are built once: per iteration only values are refilled, through a
//! precomputed scatter map from each row's pairs `(j, k)` into the lower triangle of `A`.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rig_geom::{norm, sub, Real, Vec3};
use rig_ir::{EdgeKind, MeshGraph};

/// Cosines are clamped to this magnitude (|cot| ≤ 22.3).
const COS_CLAMP: Real = 0.999;

#[derive(Debug)]
pub(crate) struct System {
    n: usize,
    /// Row i of L: neighbours at `nbr[start[i]..start[i + 1]]`, sorted.
    start: Vec<u32>,
    nbr: Vec<u32>,
    joining: Vec<bool>,
    /// Off-diagonal weights of L, parallel to `nbr`.
    pub w: Vec<Real>,
    /// Per face, the entries of `w` for its three edges in both directions (edge k is
    /// opposite corner k; u32::MAX if the edge is not in the graph).
    face_entries: Vec<[u32; 6]>,
    /// Lower triangle of A in CSC, and where each row pair of L scatters.
    a: SparseColMat<usize, Real>,
    diag: Vec<u32>,
    scatter: Vec<u32>,
    scatter_start: Vec<u32>,
}

impl System {
    /// The system of `g`, whose `detached` vertices ([`detached_vertices`]) are joined to
    /// nothing.
    pub(crate) fn new(g: &MeshGraph, detached: &[bool]) -> System {
        let n = g.welded.positions.len();
        let edges = attached_edges(g, detached);
        let mut start = vec![0u32; n + 1];
        for e in &edges {
            start[e.a as usize + 1] += 1;
            start[e.b as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut nbr = vec![0u32; start[n] as usize];
        let mut joining = vec![false; nbr.len()];
        // Each edge goes into both rows; rows are sorted afterwards.
        for e in &edges {
            let k = fill[e.a as usize] as usize;
            nbr[k] = e.b;
            joining[k] = e.kind == EdgeKind::Joining;
            fill[e.a as usize] += 1;
        }
        for e in &edges {
            let k = fill[e.b as usize] as usize;
            nbr[k] = e.a;
            joining[k] = e.kind == EdgeKind::Joining;
            fill[e.b as usize] += 1;
        }
        for i in 0..n {
            let (s, t) = (start[i] as usize, start[i + 1] as usize);
            let mut pairs: Vec<(u32, bool)> =
                nbr[s..t].iter().copied().zip(joining[s..t].iter().copied()).collect();
            pairs.sort_unstable();
            for (k, (j, jn)) in pairs.into_iter().enumerate() {
                nbr[s + k] = j;
                joining[s + k] = jn;
            }
        }
        let find = |i: u32, j: u32| -> u32 {
            let (s, t) = (start[i as usize] as usize, start[i as usize + 1] as usize);
            match nbr[s..t].binary_search(&j) {
                Ok(k) => (s + k) as u32,
                Err(_) => u32::MAX,
            }
        };
        let face_entries = g
            .welded
            .triangles
            .iter()
            .map(|t| {
                let mut e = [u32::MAX; 6];
                for k in 0..3 {
                    let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                    e[2 * k] = find(i, j);
                    e[2 * k + 1] = find(j, i);
                }
                e
            })
            .collect();

        // Pattern of A's lower triangle: (row j, col k), j ≥ k, for j, k in one row's support.
        let support = |r: usize| -> Vec<u32> {
            let (s, t) = (start[r] as usize, start[r + 1] as usize);
            let mut v: Vec<u32> = nbr[s..t].to_vec();
            let pos = v.partition_point(|&x| (x as usize) < r);
            v.insert(pos, r as u32);
            v
        };
        let mut keys: Vec<u64> = Vec::new();
        for r in 0..n {
            let s = support(r);
            for (p, &j) in s.iter().enumerate() {
                for &k in &s[..=p] {
                    keys.push(((k as u64) << 32) | j as u64);
                }
            }
        }
        keys.sort_unstable();
        keys.dedup();
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(keys.len());
        for &key in &keys {
            col_ptr[(key >> 32) as usize + 1] += 1;
            row_idx.push((key & 0xffff_ffff) as usize);
        }
        drop(keys);
        for k in 0..n {
            col_ptr[k + 1] += col_ptr[k];
        }
        let lookup = |j: u32, k: u32| -> u32 {
            let (s, t) = (col_ptr[k as usize], col_ptr[k as usize + 1]);
            (s + row_idx[s..t].binary_search(&(j as usize)).unwrap()) as u32
        };
        let mut scatter = Vec::new();
        let mut scatter_start = vec![0u32; n + 1];
        for r in 0..n {
            let s = support(r);
            for (p, &j) in s.iter().enumerate() {
                for &k in &s[..=p] {
                    scatter.push(lookup(j, k));
                }
            }
            scatter_start[r + 1] = scatter.len() as u32;
        }
        let diag = (0..n as u32).map(|k| lookup(k, k)).collect();
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let a = SparseColMat::new(symbolic, vec![0.0; nnz]);
        let w = vec![0.0; nbr.len()];
        System { n, start, nbr, joining, w, face_entries, a, diag, scatter, scatter_start }
    }

    pub(crate) fn matrix(&self) -> &SparseColMat<usize, Real> {
        &self.a
    }

    /// Recomputes L's weights at positions `v`; returns how many rows fell back to uniform.
    pub(crate) fn fill_laplacian(
        &mut self,
        v: &[Vec3],
        triangles: &[[u32; 3]],
        area_eps: Real,
    ) -> u64 {
        self.w.fill(0.0);
        for (t, fe) in triangles.iter().zip(&self.face_entries) {
            let p = t.map(|i| v[i as usize]);
            let area2 = norm(rig_geom::triangle_normal(p[0], p[1], p[2]));
            if !(area2 > 2.0 * area_eps) {
                continue;
            }
            for k in 0..3 {
                let cot = rig_geom::corner_cotangent(p, k, COS_CLAMP);
                for e in [fe[2 * k], fe[2 * k + 1]] {
                    if e != u32::MAX {
                        self.w[e as usize] += cot;
                    }
                }
            }
        }
        let mut uniform = 0;
        for i in 0..self.n {
            let (s, t) = (self.start[i] as usize, self.start[i + 1] as usize);
            for k in s..t {
                if self.joining[k] {
                    self.w[k] = 1.0;
                }
            }
            let sum: Real = self.w[s..t].iter().sum();
            if t > s && !(sum.is_finite() && sum > 1e-12) {
                self.w[s..t].fill(1.0);
                uniform += 1;
            }
        }
        uniform
    }

    /// Refills A = w_l² LᵀL + diag(w_h²) from the current weights.
    pub(crate) fn fill_normal_matrix(&mut self, w_l: Real, w_h: &[Real]) {
        let wl2 = w_l * w_l;
        let (start, nbr, w, scatter, scatter_start, diag) =
            (&self.start, &self.nbr, &self.w, &self.scatter, &self.scatter_start, &self.diag);
        let val = self.a.val_mut();
        val.fill(0.0);
        let mut row: Vec<Real> = Vec::with_capacity(64);
        for r in 0..self.n {
            let (s, t) = (start[r] as usize, start[r + 1] as usize);
            // Row r of L over its support (sorted, diagonal in place).
            row.clear();
            let mut sum = 0.0;
            let pos = nbr[s..t].partition_point(|&x| (x as usize) < r);
            for k in s..t {
                sum += w[k];
            }
            for k in 0..(t - s) {
                if k == pos {
                    row.push(-sum);
                }
                row.push(w[s + k]);
            }
            if pos == t - s {
                row.push(-sum);
            }
            let mut m = scatter_start[r] as usize;
            for p in 0..row.len() {
                let lp = wl2 * row[p];
                for q in 0..=p {
                    val[scatter[m] as usize] += lp * row[q];
                    m += 1;
                }
            }
        }
        for (k, &d) in diag.iter().enumerate() {
            val[d as usize] += w_h[k] * w_h[k];
        }
    }

    /// Σ_j ω_ij per row (the magnitude of L at each vertex).
    pub(crate) fn row_sums(&self) -> Vec<Real> {
        (0..self.n)
            .map(|i| self.w[self.start[i] as usize..self.start[i + 1] as usize].iter().sum())
            .collect()
    }

    /// `|L v|` per vertex (with the current weights).
    pub(crate) fn apply_norms(&self, v: &[Vec3]) -> Vec<Real> {
        (0..self.n)
            .map(|i| {
                let (s, t) = (self.start[i] as usize, self.start[i + 1] as usize);
                let mut acc = [0.0; 3];
                for k in s..t {
                    let d = sub(v[self.nbr[k] as usize], v[i]);
                    for c in 0..3 {
                        acc[c] += self.w[k] * d[c];
                    }
                }
                norm(acc)
            })
            .collect()
    }
}

/// Which welded vertices belong to small separate pieces (a stray triangle, an eye, a
/// button: `rig_geom::small_pieces`); empty when there are none. Such a piece contracts
/// on its own, apart from the body: no joining edge, no part in the body's medial balls,
/// inside test or volume; the skeleton gives it no joint (it follows the body joint
/// nearest it).
pub(crate) fn detached_vertices(g: &MeshGraph) -> Vec<bool> {
    if g.report.repaired.components < 2 {
        return Vec::new();
    }
    let pieces = rig_geom::small_pieces(&g.welded.positions, &g.welded.triangles);
    if pieces.is_empty() {
        return Vec::new();
    }
    rig_geom::in_pieces(g.welded.positions.len(), &pieces)
}

/// The graph's edges but the joining edges of small separate pieces: joined, a piece
/// pulled the body vertex it hung from out towards it, and that spike became a limb
/// (smpl_man with one stray triangle in front of its chest got a pair of them, made
/// mirror images).
fn attached_edges(g: &MeshGraph, detached: &[bool]) -> Vec<rig_ir::GraphEdge> {
    if detached.is_empty() {
        return g.edges.clone();
    }
    g.edges
        .iter()
        .filter(|e| {
            e.kind != EdgeKind::Joining || !(detached[e.a as usize] || detached[e.b as usize])
        })
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rig_ir::{GraphEdge, GraphReport, Normalization, SourceMesh, WeldedMesh};

    /// An octahedron with one vertex pulled out, and a far vertex joined by a joining edge.
    fn graph() -> MeshGraph {
        let (mut positions, triangles) = test_data::shapes::octahedron();
        positions[2][1] = 1.3;
        positions[5] = [0.2, 0.1, -1.0];
        positions.push([3.0, 0.0, 0.0]);
        let mut edges: Vec<GraphEdge> = Vec::new();
        for t in &triangles {
            for k in 0..3 {
                let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                edges.push(GraphEdge { a, b, kind: EdgeKind::Mesh });
            }
        }
        edges.push(GraphEdge { a: 0, b: 6, kind: EdgeKind::Joining });
        edges.sort_by_key(|e| (e.a, e.b));
        edges.dedup_by_key(|e| (e.a, e.b));
        MeshGraph {
            source: SourceMesh::default(),
            welded: WeldedMesh { positions, triangles, vertex_of_source: vec![] },
            normalization: Normalization::IDENTITY,
            edges,
            removed_edges: vec![],
            report: GraphReport::default(),
        }
    }

    fn cot_at(a: Vec3, b: Vec3, c: Vec3) -> Real {
        // cot of the angle at a, straight from the definition: cos / sin.
        let (u, v) = (sub(b, a), sub(c, a));
        rig_geom::dot(u, v) / norm(rig_geom::cross(u, v))
    }

    #[test]
    fn normal_matrix_matches_dense_assembly() {
        let g = graph();
        let n = g.welded.positions.len();
        let v = &g.welded.positions;
        let mut sys = System::new(&g, &[]);
        let uniform = sys.fill_laplacian(v, &g.welded.triangles, 1e-12);
        assert_eq!(uniform, 0);
        // Dense L: cot weights opposite each edge, joining edge weight 1.
        let mut l = vec![vec![0.0; n]; n];
        for t in &g.welded.triangles {
            for k in 0..3 {
                let (a, i, j) = (t[k] as usize, t[(k + 1) % 3] as usize, t[(k + 2) % 3] as usize);
                let c = cot_at(v[a], v[i], v[j]).max(0.0);
                l[i][j] += c;
                l[j][i] += c;
            }
        }
        l[0][6] = 1.0;
        l[6][0] = 1.0;
        for i in 0..n {
            let s: Real = (0..n).filter(|&j| j != i).map(|j| l[i][j]).sum();
            l[i][i] = -s;
        }
        let (wl, wh) = (3.0, [1.0, 2.0, 0.5, 1.5, 1.0, 1.0, 4.0]);
        sys.fill_normal_matrix(wl, &wh);
        let a = sys.matrix();
        let (sym, val) = a.parts();
        let mut got = vec![vec![0.0; n]; n];
        for col in 0..n {
            for k in sym.col_ptr()[col]..sym.col_ptr()[col + 1] {
                got[sym.row_idx()[k]][col] = val[k];
            }
        }
        for r in 0..n {
            for c in 0..=r {
                let mut want: Real = (0..n).map(|k| l[k][r] * l[k][c]).sum::<Real>() * wl * wl;
                if r == c {
                    want += wh[r] * wh[r];
                }
                assert!(
                    (got[r][c] - want).abs() < 1e-9 * (1.0 + want.abs()),
                    "A[{r}][{c}] = {} want {want}",
                    got[r][c]
                );
            }
        }
        // L·1 = 0 and |L v| agrees with the dense product.
        let norms = sys.apply_norms(v);
        for i in 0..n {
            let lv: Vec<Real> = (0..3).map(|c| (0..n).map(|j| l[i][j] * v[j][c]).sum()).collect();
            assert!(
                (norms[i] - (lv[0] * lv[0] + lv[1] * lv[1] + lv[2] * lv[2]).sqrt()).abs() < 1e-9
            );
            assert!(l[i].iter().sum::<Real>().abs() < 1e-12);
        }
    }
}
