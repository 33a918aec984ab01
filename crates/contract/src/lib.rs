//! Stage 2 of meshrig: Laplacian mesh contraction.
//!
//! Iterates eq. (2) of Au et al. 2008 ("Skeleton extraction by mesh contraction",
//! ACM TOG 27(3), doi:10.1145/1360612.1360643) as its normal equations
//!
//! ```text
//! (W_L² LᵀL + W_H²) V' = W_H² V          V, V' : #W × 3, normalised units
//! ```
//!
//! with L the robust cotangent Laplacian of the current positions (module `laplacian`),
//! W_L a scalar and W_H a per-vertex diagonal. With `medial_weight = μ > 0` a third term
//! `W_M² |V' − M|²`, `W_M,i = μ·W_L·max(1, r_i/r̃⁰)` (r_i the row sum Σ_j ω_ij of the
//! current L, r̃⁰ the median row sum of the first iteration), attracts every vertex to its
//! medial point M on the original surface (module `medial`, shrinking balls), as
//! mean-curvature skeletons do
//! (Tagliasacchi, Alhashim, Olson, Zhang, SGP 2012, doi:10.1111/j.1467-8659.2012.03167.x):
//! the system becomes `(W_L² LᵀL + W_H² + W_M²) V' = W_H² V + W_M² M`. Without it the
//! contraction bridges concavities and, once W_L dominates, straightens the skeleton into
//! chords that swallow limbs; without the row scaling, coarse tubes and loops (bob) still
//! shorten, because their collapsed triangles make L strong (measured on the dev set; see
//! docs/method.md). After each step `W_L ← s_L·W_L` (capped)
//! and `W_H,i ← W_H⁰·√(A⁰_i / Aᵗ_i)` (capped), A_i the one-ring area. One sparse
//! Cholesky per iteration: the fill-reducing ordering and symbolic factorisation are
//! computed once, only the numeric factorisation repeats (faer, supernodal).
//!
//! Stops at the first of: volume ratio (area ratio for open meshes) below the target, a
//! mean step below `min_step` (the flow has come to rest), the iteration limit, or a bad step (non-finite, exploding, or not factorisable), in which
//! case the last good positions are kept.

mod laplacian;
mod medial;
mod proxy;
mod watertight;

use std::time::{Duration, Instant};

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{self as cholesky, SymmetricOrdering};
use faer::{Conj, Mat, Par, Side};
use rig_geom::{norm, Aabb, Real, Vec3};
use rig_ir::{
    ContractParams, Contracted, ContractionProxy, IterationStats, MeshGraph, Normalization,
    ProxyKind, StopReason,
};

/// Options of the `contract` stage; see `contract --help`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Initial contraction weight; `None`: `1 / (10·√Ā)`, Ā the mean face area of the
    /// normalised mesh.
    pub w_l0: Option<Real>,
    /// Initial attraction weight.
    pub w_h0: Real,
    /// Growth of W_L per iteration.
    pub s_l: Real,
    pub max_w_l: Real,
    pub max_w_h: Real,
    /// Stop when volume (area, for open meshes) falls below this fraction of the start.
    pub target_ratio: Real,
    pub max_iterations: u32,
    /// Medial attraction μ (`W_M = μ·W_L`); 0 is plain Au et al.
    pub medial_weight: Real,
    /// Stop once a step moves vertices less than this on average (normalised units).
    pub min_step: Real,
    /// Which proxy, if any, to contract instead of the mesh.
    pub proxy: ProxyMode,
    /// With [`ProxyMode::Auto`], clean meshes with more welded vertices than this are
    /// contracted on a vertex-clustering proxy of about `proxy_vertices` vertices, and the
    /// result is mapped back; 0 never does.
    pub proxy_above: usize,
    pub proxy_vertices: usize,
    /// Cells of the watertight proxy's voxel grid along the mesh's longest side; `None`:
    /// from the surface area (about 12,000 proxy vertices).
    pub proxy_resolution: Option<u32>,
    /// Keep every iteration's positions in the frame (debugging).
    pub keep_iterations: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            w_l0: None,
            w_h0: 1.0,
            s_l: 2.0,
            max_w_l: 2048.0,
            max_w_h: 1e4,
            target_ratio: 1e-5,
            max_iterations: 20,
            medial_weight: 0.5,
            min_step: 5e-4,
            proxy: ProxyMode::Auto,
            proxy_above: 100_000,
            proxy_vertices: 25_000,
            proxy_resolution: None,
            keep_iterations: false,
        }
    }
}

/// Which mesh `contract` works on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProxyMode {
    /// A watertight proxy for a dirty mesh (`mesh-graph` says why in its report), a
    /// clustering proxy for a clean one above `proxy_above` vertices, else the mesh.
    #[default]
    Auto,
    /// Always the watertight proxy.
    Watertight,
    /// The clustering proxy (at `proxy_vertices`) whenever the mesh is larger than that.
    Cluster,
    /// Always the mesh itself.
    None,
}

/// Why contraction could not run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("--{name} {value}: {why}")]
    BadOption { name: &'static str, value: Real, why: &'static str },
    #[error("every triangle of the mesh has (near) zero area: there is nothing to contract")]
    NoArea,
    #[error("vertex {vertex} has {degree} neighbours (a fan's hub): the contraction system would hold about {entries} entries (the pairs in its 2-ring); re-triangulate that fan or remesh the model")]
    Dense { vertex: u32, degree: usize, entries: u64 },
    #[error("the first contraction step failed ({0}); the mesh cannot be contracted")]
    FirstStep(String),
}

/// The set-up's phases (wall time; they add up to about [`Progress::setup`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct SetupPhases {
    /// Shrinking balls (Ma et al.: a few nearest-neighbour queries per vertex), over the
    /// cores.
    pub medial: Duration,
    /// Dropping medial points outside a closed surface (its inside test: build and
    /// queries).
    pub inside: Duration,
    /// The Laplacian's and the normal matrix's sparsity patterns, the fill-reducing
    /// ordering.
    pub pattern: Duration,
    /// The symbolic Cholesky factorisation, and the factor's allocation.
    pub symbolic: Duration,
    /// Entries of the Cholesky factor's lower triangle (the zeros that relaxed supernodes
    /// store included).
    pub factor_entries: usize,
    /// Floating-point operations of one numeric factorisation: Σⱼ cⱼ² over the factor's
    /// columns j with cⱼ entries (Davis, "Direct Methods for Sparse Linear Systems", §4.6),
    /// the work each iteration repeats.
    pub factor_flops: f64,
}

/// What a progress callback is told after each iteration.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub stats: &'a IterationStats,
    /// Since the stage started (set-up included).
    pub elapsed: Duration,
    /// The work before the first iteration: medial points (shrinking balls), the
    /// Laplacian's pattern, the symbolic analysis.
    pub setup: Duration,
    /// The set-up by phase.
    pub phases: SetupPhases,
    /// This iteration's numeric factorisation (without the solve).
    pub factorisation: Duration,
}

/// What [`run_reporting`] tells its callback.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// Contraction runs on a proxy of this kind, built in this time (kept out of the
    /// frame, so that frames are byte-identical run to run).
    Proxy(ProxyKind, Duration),
    /// The mesh was to get a watertight proxy, but it encloses no volume (a sheet, a
    /// flat cut-out): it is contracted as it is.
    NoSolid,
    /// The mesh was to get a watertight proxy, but deciding its solid would take too long
    /// (a huge polygon cut into slivers): it is contracted as it is.
    ProxyTooCostly,
    /// The fraction of vertices whose medial point (shrinking ball) is found.
    MedialPoints(f64),
    /// An accepted iteration.
    Iteration(Progress<'a>),
}

/// Runs stage 2 without progress reports.
pub fn run(graph: MeshGraph, options: &Options) -> Result<Contracted, Error> {
    run_with_progress(graph, options, &mut |_| {})
}

/// Runs stage 2, calling `progress` after every accepted iteration.
pub fn run_with_progress(
    graph: MeshGraph,
    options: &Options,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Contracted, Error> {
    run_reporting(graph, options, &mut |e| {
        if let Event::Iteration(p) = e {
            progress(p);
        }
    })
}

/// Runs stage 2, telling `events` how the medial points come along and after every
/// accepted iteration.
pub fn run_reporting(
    graph: MeshGraph,
    options: &Options,
    progress: &mut dyn FnMut(Event<'_>),
) -> Result<Contracted, Error> {
    check_options(options)?;
    let n = graph.welded.positions.len();
    let watertight = match options.proxy {
        ProxyMode::Watertight => Some("forced (--proxy watertight)".to_string()),
        ProxyMode::Auto => graph.report.dirty.clone(),
        ProxyMode::Cluster | ProxyMode::None => None,
    };
    if let Some(reason) = watertight {
        match watertight::build(&graph, options.proxy_resolution) {
            Ok(w) => {
                progress(Event::Proxy(ProxyKind::Watertight, w.build));
                let info = ProxyInfo {
                    kind: ProxyKind::Watertight,
                    reason: if w.inflated { format!("{reason}; flat: inflated") } else { reason },
                    cells: w.cells,
                    inflated: w.inflated,
                };
                return on_proxy(graph, w.graph, w.vertex_of, info, options, progress);
            }
            Err(watertight::Refused::Sheet) => progress(Event::NoSolid),
            Err(watertight::Refused::Costly) => progress(Event::ProxyTooCostly),
            Err(watertight::Refused::NoArea | watertight::Refused::Graph) => {}
        }
    }
    let cluster = match options.proxy {
        ProxyMode::Auto => options.proxy_above > 0 && n > options.proxy_above,
        ProxyMode::Cluster => true,
        ProxyMode::Watertight | ProxyMode::None => false,
    };
    if cluster && options.proxy_vertices < n {
        let start = Instant::now();
        if let Some((pg, vertex_of)) = proxy::build(&graph, options.proxy_vertices) {
            progress(Event::Proxy(ProxyKind::Cluster, start.elapsed()));
            let info = ProxyInfo {
                kind: ProxyKind::Cluster,
                reason: match options.proxy {
                    ProxyMode::Cluster => "forced (--proxy cluster)".to_string(),
                    _ => format!("more than {} vertices", options.proxy_above),
                },
                cells: 0,
                inflated: false,
            };
            return on_proxy(graph, pg, vertex_of, info, options, progress);
        }
    }
    let closed = graph.report.repaired.boundary_edges == 0;
    let core = contract_graph(&graph, options, closed, progress)?;
    Ok(Contracted {
        graph,
        positions: core.positions,
        params: core.params,
        iterations: core.iterations,
        stop: core.stop,
        kept_iterations: core.kept_iterations,
        proxy: None,
    })
}

/// What the caller knows of a proxy: the [`ContractionProxy`] fields of the same names.
struct ProxyInfo {
    kind: ProxyKind,
    reason: String,
    cells: u32,
    inflated: bool,
}

/// Contracts the proxy `pg` (built in `graph`'s normalised frame; `vertex_of` maps every
/// welded vertex to a proxy vertex) and maps the result back.
fn on_proxy(
    graph: MeshGraph,
    pg: MeshGraph,
    vertex_of: Vec<u32>,
    info: ProxyInfo,
    options: &Options,
    progress: &mut dyn FnMut(Event<'_>),
) -> Result<Contracted, Error> {
    // The watertight proxy is closed; a clustering proxy of a closed mesh may have holes
    // of its own but stands for a closed surface.
    let ProxyInfo { kind, reason, cells, inflated } = info;
    let closed = kind == ProxyKind::Watertight || graph.report.repaired.boundary_edges == 0;
    let core = contract_graph(&pg, options, closed, progress)?;
    let pn = pg.normalization;
    // `pn.to_user` is the original's normalised frame: the proxy was built there.
    let rest: Vec<Vec3> = pg.welded.positions.iter().map(|&p| pn.to_user(p)).collect();
    let back = |moved: &[Vec3]| {
        let moved: Vec<Vec3> = moved.iter().map(|&p| pn.to_user(p)).collect();
        proxy::map_back(&graph.welded.positions, &rest, &moved)
    };
    let positions = back(&core.positions);
    let kept_iterations = core.kept_iterations.iter().map(|k| back(k)).collect();
    let params = ContractParams { proxy_vertices: rest.len() as u64, ..core.params };
    let mut px = ContractionProxy {
        kind,
        reason,
        cells,
        inflated,
        vertex_of,
        contracted: core.positions.iter().map(|&p| pn.to_user(p)).collect(),
        rest,
        triangles: pg.welded.triangles.clone(),
        edges: pg.edges.iter().map(|e| [e.a, e.b]).collect(),
        graph: None,
    };
    if px.kind == ProxyKind::Watertight {
        // The proxy's own graph, in the user's units: its positions were in the original's
        // normalised frame, which `graph.normalization` maps to the user's.
        let n0 = graph.normalization;
        let mut own = pg;
        own.normalization =
            Normalization { center: n0.to_user(pn.center), scale: pn.scale * n0.scale };
        for p in &mut own.source.positions {
            *p = n0.to_user(*p);
        }
        own.source.name = format!("watertight proxy of {}", graph.source.name);
        own.source.up_axis = graph.source.up_axis;
        px.graph = Some(Box::new(own));
    }
    Ok(Contracted {
        graph,
        positions,
        params,
        iterations: core.iterations,
        stop: core.stop,
        kept_iterations,
        proxy: Some(px),
    })
}

/// What contracting one graph produced.
struct Core {
    positions: Vec<Vec3>,
    params: ContractParams,
    iterations: Vec<IterationStats>,
    stop: StopReason,
    kept_iterations: Vec<Vec<Vec3>>,
}

/// Contracts one graph; `closed` says whether the surface it stands for is closed (a proxy
/// of a closed mesh may have holes of its own).
fn contract_graph(
    graph: &MeshGraph,
    options: &Options,
    closed: bool,
    progress: &mut dyn FnMut(Event<'_>),
) -> Result<Core, Error> {
    let start = Instant::now();
    check_density(graph)?;
    let tris = &graph.welded.triangles;
    let v0 = graph.welded.positions.clone();
    let n = v0.len();

    let face_area = |v: &[Vec3], t: &[u32; 3]| {
        rig_geom::triangle_area(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize])
    };
    // The body: the triangles but those of small separate pieces, which contract on
    // their own (a stray triangle's boundary does not open the body, its vertices do not
    // stop the body's medial balls, it does not flip the body's inside test).
    let detached = laplacian::detached_vertices(graph);
    let pieces_apart = (!detached.is_empty()).then(|| rig_geom::body_triangles(tris, &detached));
    let body_tris: &[[u32; 3]] = pieces_apart.as_deref().unwrap_or(tris);
    let body_boundary = match pieces_apart {
        None => graph.report.repaired.boundary_edges,
        Some(_) => mesh_graph::topology_counts(n, body_tris).boundary_edges,
    };
    let area0: Real = body_tris.iter().map(|t| face_area(&v0, t)).sum();
    let mean_area = area0 / body_tris.len().max(1) as Real;
    let body_vertices = (n - detached.iter().filter(|&&d| d).count()).max(1);
    if !(mean_area > 0.0) || !mean_area.is_finite() {
        return Err(Error::NoArea);
    }
    let area_eps = 1e-10 * mean_area;
    // (Small pieces' boundary does not open the body.)
    let closed = closed || (!detached.is_empty() && body_boundary == 0);
    let signed_vol0 = volume(&v0, body_tris);
    let vol0 = signed_vol0.abs();
    let by_volume = body_boundary == 0 && vol0 > 1e-9;
    let ring0 = ring_areas(&v0, tris, n);

    let params = ContractParams {
        w_l0: options.w_l0.unwrap_or_else(|| default_w_l0(mean_area)),
        w_h0: options.w_h0,
        s_l: options.s_l,
        max_w_l: options.max_w_l,
        max_w_h: options.max_w_h,
        target_ratio: options.target_ratio,
        max_iterations: options.max_iterations,
        medial_weight: options.medial_weight,
        min_step: options.min_step,
        proxy_vertices: 0,
        by_volume,
    };

    let mut phases = SetupPhases::default();
    let medial = if params.medial_weight > 0.0 {
        // Normals point outward for a positively oriented closed mesh.
        let sign = if signed_vol0 < 0.0 { -1.0 } else { 1.0 };
        let t = Instant::now();
        let mut m = medial::medial_points(&v0, tris, &detached, sign, &mut |f| {
            progress(Event::MedialPoints(f))
        });
        phases.medial = t.elapsed();
        if closed {
            // A medial point outside a closed surface comes from a bad normal (folds,
            // non-manifold spots): such a vertex gets no medial target.
            let t = Instant::now();
            let tester = rig_geom::InsideTester::new(&v0, body_tris);
            let outside = rig_geom::par::map(m.len(), &|i| !tester.contains(m[i]));
            for ((mi, &p), out) in m.iter_mut().zip(&v0).zip(outside) {
                if out {
                    *mi = p;
                }
            }
            phases.inside = t.elapsed();
        }
        m
    } else {
        Vec::new()
    };
    let mut median_row0: Real = 1.0;
    let t = Instant::now();
    let mut sys = laplacian::System::new(graph, &detached);
    phases.pattern = t.elapsed();
    let t = Instant::now();
    let symbolic = cholesky::factorize_symbolic_cholesky(
        sys.matrix().symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        // Supernodal at every size: faer's own choice took the simplicial factorisation
        // for smpl_man (6.9k vertices), 12 ms a step against 5 ms supernodal.
        cholesky::CholeskySymbolicParams {
            supernodal_flop_ratio_threshold:
                faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        },
    )
    .map_err(|e| Error::FirstStep(format!("symbolic factorisation: {e:?}")))?;
    // The factor's values and the work space, allocated once: a fresh 55 MB factor per
    // iteration (koala_100k) cost about a fifth of each factorisation in page faults.
    let mut factor: Vec<Real> = Vec::new();
    factor
        .try_reserve_exact(symbolic.len_val())
        .map_err(|_| Error::FirstStep("cannot allocate the Cholesky factor".into()))?;
    factor.resize(symbolic.len_val(), 0.0);
    let scratch = StackReq::any_of(&[
        symbolic.factorize_numeric_llt_scratch::<Real>(Par::Seq, Default::default()),
        symbolic.solve_in_place_scratch::<Real>(3, Par::Seq),
    ]);
    let mut work = MemBuffer::try_new(scratch)
        .map_err(|_| Error::FirstStep("cannot allocate the Cholesky work space".into()))?;
    phases.symbolic = t.elapsed();
    (phases.factor_entries, phases.factor_flops) = factor_size(&symbolic);

    let mut v = v0.clone();
    let mut w_l = params.w_l0;
    let mut w_h = vec![params.w_h0; n];
    let mut stats = Vec::new();
    let mut kept = Vec::new();
    let mut stop = StopReason::MaxIterations;

    let setup = start.elapsed();
    for it in 0..params.max_iterations {
        let uniform_rows = sys.fill_laplacian(&v, tris, area_eps);
        // W_M,i = μ·W_L·max(1, r_i / r̃⁰): where L grows strong (collapsed, needle-like
        // triangles clamp their cotangents high) the medial pull grows with it.
        let rows = sys.row_sums();
        if it == 0 {
            let mut r = rows.clone();
            let mid = r.len() / 2;
            let med = *r.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
            median_row0 = if med > 0.0 { med } else { 1.0 };
        }
        let wm: Vec<Real> =
            rows.iter().map(|&r| params.medial_weight * w_l * (r / median_row0).max(1.0)).collect();
        let diag: Vec<Real> = if medial.is_empty() {
            w_h.clone()
        } else {
            w_h.iter().zip(&wm).map(|(h, m)| (h * h + m * m).sqrt()).collect()
        };
        sys.fill_normal_matrix(w_l, &diag);
        let t_fact = Instant::now();
        // (The supernodal factorisation clears the factor itself.)
        let llt = symbolic.factorize_numeric_llt(
            &mut factor,
            sys.matrix().as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut work),
            Default::default(),
        );
        let factorisation = t_fact.elapsed();
        let step = llt.map_err(|e| format!("numeric factorisation: {e}")).and_then(|llt| {
            let mut rhs = Mat::from_fn(n, 3, |i, c| {
                let m = if medial.is_empty() { 0.0 } else { wm[i] * wm[i] * medial[i][c] };
                w_h[i] * w_h[i] * v[i][c] + m
            });
            llt.solve_in_place_with_conj(
                Conj::No,
                rhs.as_mut(),
                Par::Seq,
                MemStack::new(&mut work),
            );
            let next: Vec<Vec3> = (0..n).map(|i| [rhs[(i, 0)], rhs[(i, 1)], rhs[(i, 2)]]).collect();
            check_step(&next).map(|()| next)
        });
        let next = match step {
            Ok(next) => next,
            Err(e) if it == 0 => return Err(Error::FirstStep(e)),
            Err(_) => {
                stop = StopReason::Reverted;
                break;
            }
        };
        let area: Real = body_tris.iter().map(|t| face_area(&next, t)).sum();
        let vol = volume(&next, body_tris).abs();
        let mean_step = (0..n)
            .filter(|&i| detached.is_empty() || !detached[i])
            .map(|i| rig_geom::dist(v[i], next[i]))
            .sum::<Real>()
            / body_vertices as Real;
        let lap = sys.apply_norms(&next);
        let laplacian_rms = (lap.iter().map(|x| x * x).sum::<Real>() / n as Real).sqrt();
        let s = IterationStats {
            iteration: it + 1,
            w_l,
            mean_w_h: w_h.iter().sum::<Real>() / n as Real,
            volume_ratio: if by_volume { vol / vol0 } else { 1.0 },
            area_ratio: area / area0,
            laplacian_rms,
            mean_step,
            uniform_rows,
        };
        v = next;
        if options.keep_iterations {
            kept.push(v.clone());
        }
        stats.push(s);
        progress(Event::Iteration(Progress {
            stats: &s,
            elapsed: start.elapsed(),
            setup,
            phases,
            factorisation,
        }));
        let ratio = if by_volume { s.volume_ratio } else { s.area_ratio };
        if ratio < params.target_ratio {
            stop = StopReason::Converged;
            break;
        }
        if s.mean_step < params.min_step {
            stop = StopReason::Stationary;
            break;
        }
        // Update the weights for the next step.
        w_l = (w_l * params.s_l).min(params.max_w_l);
        let ring = ring_areas(&v, tris, n);
        for i in 0..n {
            w_h[i] = if ring0[i] > 0.0 {
                let r = (ring0[i] / ring[i].max(0.0)).sqrt();
                (params.w_h0 * r).min(params.max_w_h)
            } else {
                params.w_h0
            };
        }
    }
    Ok(Core { positions: v, params, iterations: stats, stop, kept_iterations: kept })
}

/// The default W_L⁰ = 1/(10·√Ā), Ā the mean face area of the normalised mesh (DESIGN 3.2).
fn default_w_l0(mean_area: Real) -> Real {
    1.0 / (10.0 * mean_area.sqrt())
}

/// A step is bad if it is not finite or flies far outside the unit-diagonal start.
fn check_step(v: &[Vec3]) -> Result<(), String> {
    if let Some(i) = v.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(format!("vertex {i} became non-finite"));
    }
    let d = Aabb::of_points(v).diagonal();
    if d > 4.0 {
        return Err(format!("the mesh blew up to diagonal {d:.3}"));
    }
    Ok(())
}

/// Signed enclosed volume (divergence theorem).
fn volume(v: &[Vec3], tris: &[[u32; 3]]) -> Real {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            rig_geom::dot(a, rig_geom::cross(b, c))
        })
        .sum::<Real>()
        / 6.0
}

/// One-ring area per vertex: the area of its incident triangles.
fn ring_areas(v: &[Vec3], tris: &[[u32; 3]], n: usize) -> Vec<Real> {
    let mut a = vec![0.0; n];
    for t in tris {
        let [p, q, r] = t.map(|i| v[i as usize]);
        let ar = 0.5 * norm(rig_geom::triangle_normal(p, q, r));
        for &i in t {
            a[i as usize] += ar;
        }
    }
    a
}

/// The options' own checks (also run by [`run`]): binaries call it before reading input.
pub fn check_options(o: &Options) -> Result<(), Error> {
    let bad = |name, value, why| Err(Error::BadOption { name, value, why });
    let positive = |x: Real| x.is_finite() && x > 0.0;
    if let Some(w) = o.w_l0 {
        if !positive(w) {
            return bad("w-l0", w, "must be a positive number");
        }
    }
    if !positive(o.w_h0) {
        return bad("w-h0", o.w_h0, "must be a positive number");
    }
    if !(o.s_l.is_finite() && o.s_l >= 1.0) {
        return bad("s-l", o.s_l, "must be at least 1");
    }
    if !positive(o.max_w_l) {
        return bad("max-w-l", o.max_w_l, "must be a positive number");
    }
    if !(o.max_w_h.is_finite() && o.max_w_h >= o.w_h0) {
        return bad("max-w-h", o.max_w_h, "must be at least w-h0");
    }
    if !(o.target_ratio.is_finite() && o.target_ratio > 0.0 && o.target_ratio < 1.0) {
        return bad("target-ratio", o.target_ratio, "must be in (0, 1)");
    }
    if !(o.medial_weight.is_finite() && o.medial_weight >= 0.0) {
        return bad("medial-weight", o.medial_weight, "must be 0 or positive");
    }
    if !(o.min_step.is_finite() && o.min_step >= 0.0) {
        return bad("min-step", o.min_step, "must be 0 or positive");
    }
    if o.max_iterations == 0 {
        return bad("max-iterations", 0.0, "must be at least 1");
    }
    if let Some(r) = o.proxy_resolution.filter(|r| !(16..=512).contains(r)) {
        return bad("proxy-resolution", r as Real, "must be in 16..=512");
    }
    if o.proxy_above > 0 && o.proxy_vertices < 1000 {
        return bad("proxy-vertices", o.proxy_vertices as Real, "must be at least 1000");
    }
    Ok(())
}

/// The entries of the factor `symbolic` describes, Σⱼ cⱼ, and the work of one numeric
/// factorisation, Σⱼ cⱼ², over its columns j of cⱼ entries each: a column j of supernode s
/// (columns b..e, m rows below its diagonal block) holds `e − j + m`.
fn factor_size(symbolic: &cholesky::SymbolicCholesky<usize>) -> (usize, f64) {
    let counts: Vec<usize> = match symbolic.raw() {
        cholesky::SymbolicCholeskyRaw::Supernodal(sn) => {
            let (begin, end, rows) =
                (sn.supernode_begin(), sn.supernode_end(), sn.col_ptr_for_row_idx());
            (0..sn.n_supernodes())
                .flat_map(|s| (begin[s]..end[s]).map(move |j| end[s] - j + rows[s + 1] - rows[s]))
                .collect()
        }
        cholesky::SymbolicCholeskyRaw::Simplicial(sp) => {
            sp.col_ptr().windows(2).map(|w| w[1] - w[0]).collect()
        }
    };
    (counts.iter().sum(), counts.iter().map(|&c| (c as f64).powi(2)).sum())
}

/// Entries of `LᵀL` beyond which a graph is refused: Σ (degree + 1)² bounds them (each
/// vertex pairs its closed neighbourhood), 1 GiB and more of pattern and values before
/// any fill. Clean meshes have about 19 per vertex (koala_1600k: 31 million).
const MAX_PATTERN: u64 = 64_000_000;

/// Refuses a graph whose normal matrix would be dense around a hub vertex (a 30,000-gon
/// fanned into one vertex asks for 900 million entries).
fn check_density(graph: &MeshGraph) -> Result<(), Error> {
    let degree = mesh_graph::degrees(graph);
    let entries: u64 = degree.iter().map(|&d| ((d + 1) * (d + 1)) as u64).sum();
    if entries > MAX_PATTERN {
        let (vertex, &degree) =
            degree.iter().enumerate().max_by_key(|&(_, d)| d).unwrap_or((0, &0));
        return Err(Error::Dense { vertex: vertex as u32, degree, entries });
    }
    Ok(())
}

/// The normal matrix `A = W_L⁰² LᵀL + W_H⁰²` of the first iteration with default options,
/// lower triangle in CSC (`#W × #W`). For solver benchmarks: it is exactly what [`run`]
/// factorises first.
pub fn first_normal_matrix(graph: &MeshGraph) -> faer::sparse::SparseColMat<usize, Real> {
    let v = &graph.welded.positions;
    let tris = &graph.welded.triangles;
    let area: Real = tris
        .iter()
        .map(|t| rig_geom::triangle_area(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]))
        .sum();
    let mean_area = area / tris.len() as Real;
    let mut sys = laplacian::System::new(graph, &laplacian::detached_vertices(graph));
    sys.fill_laplacian(v, tris, 1e-10 * mean_area);
    let o = Options::default();
    let w_l0 = o.w_l0.unwrap_or_else(|| default_w_l0(mean_area));
    let diag = (o.w_h0 * o.w_h0 + (o.medial_weight * w_l0).powi(2)).sqrt();
    sys.fill_normal_matrix(w_l0, &vec![diag; v.len()]);
    sys.matrix().clone()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::SymbolicSparseColMat;

    /// The upper triangle of a pattern given as symmetric (row, column) pairs. (faer reads
    /// the given side only through a permutation: with the identity it takes the upper.)
    fn upper(n: usize, pairs: &[(usize, usize)]) -> SymbolicSparseColMat<usize> {
        let mut cols = vec![vec![]; n];
        for &(i, j) in pairs.iter().chain(&(0..n).map(|i| (i, i)).collect::<Vec<_>>()) {
            let (r, c) = (i.min(j), i.max(j));
            cols[c].push(r);
        }
        let mut col_ptr = vec![0];
        let mut row_idx = vec![];
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx)
    }

    fn symbolic(
        a: &SymbolicSparseColMat<usize>,
        threshold: SupernodalThreshold,
    ) -> cholesky::SymbolicCholesky<usize> {
        cholesky::factorize_symbolic_cholesky(
            a.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            cholesky::CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: threshold,
                ..Default::default()
            },
        )
        .unwrap()
    }

    /// Σⱼ cⱼ and Σⱼ cⱼ² by eliminating the pattern column by column (no ordering, no
    /// supernodes).
    fn eliminated(n: usize, pairs: &[(usize, usize)]) -> (usize, f64) {
        let mut below: Vec<std::collections::BTreeSet<usize>> = vec![Default::default(); n];
        for &(i, j) in pairs {
            if i != j {
                below[i.min(j)].insert(i.max(j));
            }
        }
        let (mut entries, mut flops) = (0, 0.0);
        for j in 0..n {
            let col = below[j].clone();
            entries += col.len() + 1;
            flops += ((col.len() + 1) as f64).powi(2);
            // Column j's rows fill in below the first of them (its parent).
            if let Some(&p) = col.iter().next() {
                below[p].extend(col.iter().copied().filter(|&r| r != p));
            }
        }
        (entries, flops)
    }

    #[test]
    fn factorisation_work_is_the_sum_of_squared_column_counts() {
        // A dense 6 × 6: columns of 6, 5, …, 1 entries.
        let dense: Vec<_> = (0..6).flat_map(|i| (0..i).map(move |j| (i, j))).collect();
        let s = symbolic(&upper(6, &dense), SupernodalThreshold::FORCE_SUPERNODAL);
        assert_eq!(factor_size(&s), (21, 91.0));
        // A 12 × 12 grid's second ring (the pattern of LᵀL), in its natural order: the
        // simplicial factor has exactly the eliminated fill; the supernodal one at least
        // that (relaxed supernodes store some zeros: 1.7 times the work here), not twice.
        let k: usize = 12;
        let mut pairs = vec![];
        for a in 0..k * k {
            for b in 0..a {
                let (dx, dy) = ((a % k).abs_diff(b % k), (a / k).abs_diff(b / k));
                if dx + dy <= 2 {
                    pairs.push((a, b));
                }
            }
        }
        let exact = eliminated(k * k, &pairs);
        let a = upper(k * k, &pairs);
        let simplicial = factor_size(&symbolic(&a, SupernodalThreshold::FORCE_SIMPLICIAL));
        let supernodal = factor_size(&symbolic(&a, SupernodalThreshold::FORCE_SUPERNODAL));
        assert_eq!(simplicial, exact);
        assert!(supernodal.0 >= exact.0 && supernodal.1 >= exact.1, "{supernodal:?} {exact:?}");
        assert!(supernodal.1 <= 2.0 * exact.1, "{supernodal:?} against {exact:?}");
    }
}
