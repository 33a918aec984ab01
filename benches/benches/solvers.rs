//! Sparse Cholesky of the contraction normal matrix: faer (supernodal, AMD, symbolic
//! analysis reused — what `contract` does every iteration) against nalgebra-sparse's
//! CscCholesky (AMD ordering applied by hand, `refactor` reusing its symbolic analysis)
//! and sprs-ldl (its own fill-reducing ordering, `update` reusing the analysis).
//!
//! Each solver is timed on the *numeric* refactorisation, the cost paid every iteration;
//! the one-time analysis is timed apart. Meshes: cat (7.9k vertices), armadillo (14.6k),
//! koala (50k) when `../shared/data` is present.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMatRef};
use faer::Side;

fn meshes() -> Vec<(String, PathBuf)> {
    let mut v = vec![("cat 7.9k".to_string(), test_data::fixture("cat_lowres.obj"))];
    let data = test_data::shared_data().unwrap_or_default();
    for (n, m) in [("armadillo 14.6k", "armadillo_29k.obj"), ("koala 50k", "koala_100k.obj")] {
        let p = data.join("meshes").join(m);
        if p.is_file() {
            v.push((n.to_string(), p));
        }
    }
    v
}

/// Lower-triangle CSC → full symmetric CSC with rows/cols permuted by `perm_inv`
/// (new index of old i is `perm_inv[i]`).
fn full_permuted(
    a: &SparseColMat<usize, f64>,
    perm_inv: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let n = a.nrows();
    let (sym, val) = a.parts();
    let mut trip = Vec::with_capacity(2 * val.len());
    for c in 0..n {
        for k in sym.col_ptr()[c]..sym.col_ptr()[c + 1] {
            let r = sym.row_idx()[k];
            let (pr, pc) = (perm_inv[r], perm_inv[c]);
            trip.push((pc, pr, val[k]));
            if r != c {
                trip.push((pr, pc, val[k]));
            }
        }
    }
    trip.sort_unstable_by_key(|t| (t.0, t.1));
    let mut col_ptr = vec![0usize; n + 1];
    let mut rows = Vec::with_capacity(trip.len());
    let mut vals = Vec::with_capacity(trip.len());
    for (c, r, v) in trip {
        col_ptr[c + 1] += 1;
        rows.push(r);
        vals.push(v);
    }
    for c in 0..n {
        col_ptr[c + 1] += col_ptr[c];
    }
    (col_ptr, rows, vals)
}

/// AMD ordering from faer, on the upper triangle's pattern.
fn amd_perm_inv(a: &SparseColMat<usize, f64>) -> Vec<usize> {
    let n = a.nrows();
    let ident: Vec<usize> = (0..n).collect();
    let (cp, ri, _) = full_permuted(a, &ident);
    // Upper triangle: rows ≤ col in each column.
    let mut ucp = vec![0usize; n + 1];
    let mut uri = Vec::new();
    for c in 0..n {
        for k in cp[c]..cp[c + 1] {
            if ri[k] <= c {
                uri.push(ri[k]);
            }
        }
        ucp[c + 1] = uri.len();
    }
    let upper = SymbolicSparseColMatRef::new_checked(n, n, &ucp, None, &uri);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut mem = MemBuffer::new(faer::sparse::linalg::amd::order_scratch::<usize>(n, uri.len()));
    faer::sparse::linalg::amd::order(
        &mut perm,
        &mut perm_inv,
        upper,
        Default::default(),
        MemStack::new(&mut mem),
    )
    .unwrap();
    perm_inv
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("cholesky");
    g.sample_size(10);
    for (name, path) in meshes() {
        let source = mesh_io::load_path(&path, None).unwrap();
        let graph = mesh_graph::run(source, &Default::default()).unwrap();
        let a = contract::first_normal_matrix(&graph);
        let n = a.nrows();

        // faer: symbolic once, numeric per iteration.
        g.bench_function(BenchmarkId::new("faer symbolic (once)", &name), |b| {
            b.iter(|| SymbolicLlt::try_new(a.symbolic(), Side::Lower).unwrap())
        });
        let symbolic = SymbolicLlt::try_new(a.symbolic(), Side::Lower).unwrap();
        g.bench_function(BenchmarkId::new("faer numeric", &name), |b| {
            b.iter(|| {
                Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower).unwrap()
            })
        });

        // nalgebra-sparse: AMD-permuted full matrix, refactor with the same pattern.
        let perm_inv = amd_perm_inv(&a);
        let (cp, ri, vals) = full_permuted(&a, &perm_inv);
        let m = nalgebra_sparse::CscMatrix::try_from_csc_data(
            n,
            n,
            cp.clone(),
            ri.clone(),
            vals.clone(),
        )
        .unwrap();
        let mut chol = nalgebra_sparse::factorization::CscCholesky::factor(&m).unwrap();
        g.bench_function(BenchmarkId::new("nalgebra-sparse numeric (AMD)", &name), |b| {
            b.iter(|| chol.refactor(&vals).unwrap())
        });

        // sprs-ldl: its own ordering, numeric update with the same pattern.
        let ident: Vec<usize> = (0..n).collect();
        let (cp, ri, vals) = full_permuted(&a, &ident);
        let sm = sprs::CsMat::new_csc((n, n), cp, ri, vals);
        let mut ldl = sprs_ldl::Ldl::new()
            .fill_in_reduction(sprs::FillInReduction::ReverseCuthillMcKee)
            .check_symmetry(sprs::SymmetryCheck::DontCheckSymmetry)
            .numeric(sm.view())
            .unwrap();
        g.bench_function(BenchmarkId::new("sprs-ldl numeric (RCM)", &name), |b| {
            b.iter(|| ldl.update(sm.view()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
