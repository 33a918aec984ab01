//! The watertight proxy of a dirty mesh (DESIGN 3.2): holes, cuts, soups, non-manifold
//! spots and loose parts replaced by one closed manifold surface of the same solid.
//!
//! 1. **Grid.** Cubic cells of side `h`, from `--proxy-resolution` (cells along the
//!    longest side) or, by default, from the surface area so that the proxy has about
//!    [`TARGET_FACES`] faces (clamped to [`MIN_CELLS`]–[`MAX_CELLS`] along the longest side).
//! 2. **Solid.** A ray along z through every column of cell centres meets the triangles at
//!    some heights, which cut the column (within the mesh's box) into runs of cells. The
//!    generalised winding number w (Jacobson et al. 2013, [`rig_geom::WindingNumber`]) is
//!    continuous along a run, so it is evaluated at a run's two end cells only: the run
//!    takes their verdict, and where they differ the change is found by bisection. A cell
//!    is solid where |w| ≥ ½ (so a flipped part counts as solid too). Holes, cuts and
//!    soups change w only near them; no parity, no flood fill that a hole could leak
//!    through. Cells the surface passes through are solid as well, so parts thinner than
//!    a cell keep a cell, and cavities the outside cannot reach are filled.
//! 3. **Well-composed.** Cells are added until no 2×2 square holds a diagonal pair and no
//!    2×2×2 block holds only an antipodal pair (of solid or of empty cells): then the
//!    boundary of the union of cells is a 2-manifold (Latecki 1997, "3D well-composed
//!    pictures", doi:10.1006/gmip.1997.0422).
//! 4. **Surface.** The faces between solid and empty cells (cuberille), their corners
//!    relaxed as in surface nets (each towards its neighbours' mean, kept within half a
//!    cell of its grid point, so no two meet), each quad split along its shorter diagonal.
//! 5. **Onto the mesh.** Every proxy vertex within 1.5 cells of the user's surface moves
//!    nine tenths of the way to its closest point there: the proxy follows the mesh, not
//!    the staircase, and is not half a cell fatter; across holes and gaps it keeps its
//!    relaxed shape.
//!
//! A sheet — too few cells inside by the winding number — is refused, unless it is flat
//! (within 1 % of the diagonal of an axis plane) with an outline that is not convex (a
//! cut-out with legs): then the outline is inflated into a pillow as thick as twice each
//! point's depth inside the outline (and step 5, which would flatten it again, skipped).
//!
//! The result goes through `mesh-graph` like any input; every welded vertex of the user's
//! mesh is then assigned its nearest proxy vertex.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rig_geom::{Aabb, FastMap, KdTree, Real, Vec3, WindingNumber};
use rig_ir::{MeshGraph, SourceMesh};

/// Faces the automatic resolution aims at (a proxy of about 12,000 vertices).
pub(crate) const TARGET_FACES: Real = 12_000.0;
pub(crate) const MIN_CELLS: u32 = 48;
pub(crate) const MAX_CELLS: u32 = 256;
/// Winding-number tree nodes visited to decide the solid, at most this many per run of
/// cells (each run costs two queries and a few for bisection), and never less than
/// [`MIN_WINDING_WORK`]: the dev meshes and their dirty variants need 270–340 per run (at
/// the default resolution and at 256 cells); a 30,000-gon cut into a strip of slivers
/// needs about 8,000 (every sliver is near every query), 200 million in all.
pub(crate) const MAX_WINDING_WORK_PER_RUN: u64 = 2_000;
pub(crate) const MIN_WINDING_WORK: u64 = 5_000_000;
/// A sheet whose extent along one axis is at most this (normalised: a fraction of the
/// diagonal) is flat, and is inflated rather than refused.
pub(crate) const FLAT: Real = 0.01;
/// A flat outline covering more than this fraction of its convex hull has no limbs
/// (simpleskin's strip: 1.0; the alligator: 0.69).
pub(crate) const MAX_SOLIDITY: Real = 0.85;
/// Cells of empty margin around the mesh.
const PAD: usize = 2;

/// The proxy and how it was made.
pub(crate) struct Watertight {
    pub graph: MeshGraph,
    /// For every welded vertex of the user's mesh, its nearest proxy vertex.
    pub vertex_of: Vec<u32>,
    /// Cells along the longest side.
    pub cells: u32,
    /// A flat cut-out inflated into a pillow.
    pub inflated: bool,
    pub build: Duration,
}

/// Why there is no watertight proxy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Refused {
    /// No triangle has area.
    NoArea,
    /// The surface encloses (almost) no volume.
    Sheet,
    /// `mesh-graph` could not make a graph of the proxy.
    Graph,
    /// Deciding the solid would take more than [`MAX_WINDING_WORK_PER_RUN`] tree visits
    /// per run of cells (a large, nearly flat region of slivers: a huge polygon cut into a
    /// strip).
    Costly,
}

/// Builds the watertight proxy of `g` (normalised coordinates throughout).
pub(crate) fn build(g: &MeshGraph, resolution: Option<u32>) -> Result<Watertight, Refused> {
    let start = Instant::now();
    let (v, tris) = (&g.welded.positions, &g.welded.triangles);
    let bbox = Aabb::of_points(v);
    if bbox.is_empty() || tris.is_empty() {
        return Err(Refused::NoArea);
    }
    let ext = rig_geom::sub(bbox.max, bbox.min);
    let longest = ext[0].max(ext[1]).max(ext[2]);
    if !(longest > 0.0) {
        return Err(Refused::NoArea);
    }
    let area: Real = tris
        .iter()
        .map(|t| rig_geom::triangle_area(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]))
        .sum();
    if !(area > 0.0) {
        return Err(Refused::NoArea);
    }
    // A cuberille surface has about 1.5× the faces of the smooth one at the same cell size.
    let cells = resolution.unwrap_or_else(|| {
        let h = (1.5 * area / TARGET_FACES).sqrt();
        ((longest / h).round() as u32).clamp(MIN_CELLS, MAX_CELLS)
    });
    let h = longest / cells as Real;
    let dims = ext.map(|e| (e / h).ceil() as usize + 1 + 2 * PAD);
    let origin = [0, 1, 2].map(|k| bbox.min[k] - PAD as Real * h);
    let mut grid = Grid { dims, solid: vec![false; dims[0] * dims[1] * dims[2]] };

    fill_by_winding(&mut grid, v, tris, origin, h)?;
    let by_winding = grid.solid.iter().filter(|&&s| s).count();
    mark_surface(&mut grid, v, tris, origin, h);
    fill_cavities(&mut grid);
    let with_surface = grid.solid.iter().filter(|&&s| s).count();
    // A sheet (a flat cut-out like `alligator`, a strip like `simpleskin`) encloses no
    // cell by the winding number; its proxy would be a slab one or two cells thick, which
    // contracts to its mid-plane and no further. Every closed dev mesh and its dirty
    // variants have 75–90 % of their cells by the winding number. A flat one (every
    // vertex within 1 % of the diagonal of one axis plane: a cut-out, a sprite) is
    // inflated instead: the deeper inside its outline, the thicker.
    let mut origin = origin;
    let mut inflated = false;
    if (by_winding as f64) < 0.25 * with_surface as f64 {
        let axis = (0..3).min_by(|&a, &b| ext[a].total_cmp(&ext[b])).unwrap_or(2);
        // A convex outline (a strip, a card) has nothing to rig that its own surface does
        // not show: it is contracted as it is. One with limbs is inflated.
        if ext[axis] > FLAT {
            return Err(Refused::Sheet);
        }
        let seen = outline(&grid, axis);
        if solidity(&seen) > MAX_SOLIDITY {
            return Err(Refused::Sheet);
        }
        let plane = 0.5 * (bbox.min[axis] + bbox.max[axis]);
        (grid, origin) = inflate(&seen, grid.dims, origin, h, axis, plane);
        inflated = true;
    }
    make_well_composed(&mut grid);
    let (mut positions, triangles) = surface(&grid, origin, h);
    if !inflated {
        project(&mut positions, v, tris, 1.5 * h);
    }

    let source = SourceMesh {
        name: "watertight proxy".into(),
        format: "proxy".into(),
        positions,
        triangles,
        ..Default::default()
    };
    let options = mesh_graph::Options { weld_tolerance: 0.0, ..Default::default() };
    let pg = mesh_graph::run(source, &options).map_err(|_| Refused::Graph)?;
    let pn = pg.normalization;
    let rest: Vec<Vec3> = pg.welded.positions.iter().map(|&p| pn.to_user(p)).collect();
    let tree = KdTree::new(&rest);
    let vertex_of = rig_geom::par::map(v.len(), &|i| tree.nearest(v[i]).map_or(0, |(q, _)| q));
    Ok(Watertight { graph: pg, vertex_of, cells, inflated, build: start.elapsed() })
}

struct Grid {
    dims: [usize; 3],
    solid: Vec<bool>,
}

impl Grid {
    #[inline]
    fn at(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }
}

/// Step 2: the solid by the winding number sampled between the hits of z-rays.
fn fill_by_winding(
    grid: &mut Grid,
    v: &[Vec3],
    tris: &[[u32; 3]],
    origin: Vec3,
    h: Real,
) -> Result<(), Refused> {
    let [nx, ny, nz] = grid.dims;
    let bbox = Aabb::of_points(v);
    let (bbox_lo_z, bbox_hi_z) = (bbox.min[2], bbox.max[2]);
    // Column centres are nudged off the cell centres by irrational fractions so that no ray
    // runs exactly through a vertex or an edge of a mesh built on a grid.
    let (ex, ey) = (0.5 + 1e-3 * std::f64::consts::SQRT_2, 0.5 + 1e-3 * std::f64::consts::E);
    let col_x = |i: usize| origin[0] + (i as Real + ex) * h;
    let col_y = |j: usize| origin[1] + (j as Real + ey) * h;
    let mut hits: Vec<(u32, Real)> = Vec::new();
    for t in tris {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let lo = |k: usize| a[k].min(b[k]).min(c[k]);
        let hi = |k: usize| a[k].max(b[k]).max(c[k]);
        let i0 = (((lo(0) - origin[0]) / h - ex).ceil().max(0.0)) as usize;
        let i1 = (((hi(0) - origin[0]) / h - ex).floor()) as isize;
        let j0 = (((lo(1) - origin[1]) / h - ey).ceil().max(0.0)) as usize;
        let j1 = (((hi(1) - origin[1]) / h - ey).floor()) as isize;
        if i1 < i0 as isize || j1 < j0 as isize {
            continue;
        }
        let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if det == 0.0 {
            continue;
        }
        for j in j0..=(j1 as usize).min(ny - 1) {
            let y = col_y(j);
            // The triangle's x-extent on this row (where the row's line meets its edges),
            // so that a sliver costs its rows, not its bounding box.
            let (mut x_lo, mut x_hi) = (Real::INFINITY, Real::NEG_INFINITY);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                if (p[1] <= y && y <= q[1]) || (q[1] <= y && y <= p[1]) {
                    let x = if q[1] == p[1] {
                        x_lo = x_lo.min(p[0].min(q[0]));
                        p[0].max(q[0])
                    } else {
                        p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1])
                    };
                    x_lo = x_lo.min(x);
                    x_hi = x_hi.max(x);
                }
            }
            if x_lo > x_hi {
                continue;
            }
            let r0 = (((x_lo - origin[0]) / h - ex).ceil().max(i0 as Real)) as usize;
            let r1 = (((x_hi - origin[0]) / h - ex).floor()).min(i1 as Real);
            if r1 < r0 as Real {
                continue;
            }
            for i in r0..=(r1 as usize).min(nx - 1) {
                let x = col_x(i);
                let u = ((b[0] - x) * (c[1] - y) - (c[0] - x) * (b[1] - y)) / det;
                let w = ((c[0] - x) * (a[1] - y) - (a[0] - x) * (c[1] - y)) / det;
                let s = 1.0 - u - w;
                if u >= 0.0 && w >= 0.0 && s >= 0.0 {
                    hits.push(((j * nx + i) as u32, u * a[2] + w * b[2] + s * c[2]));
                }
            }
        }
    }
    hits.sort_unstable_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    // Runs of columns, each with its sorted hit heights.
    let mut columns: Vec<(u32, usize, usize)> = Vec::new();
    let mut s = 0;
    while s < hits.len() {
        let mut e = s + 1;
        while e < hits.len() && hits[e].0 == hits[s].0 {
            e += 1;
        }
        columns.push((hits[s].0, s, e));
        s = e;
    }
    let wn = WindingNumber::new(v, tris);
    let runs = (hits.len() + columns.len()) as u64;
    let budget = (MAX_WINDING_WORK_PER_RUN * runs).max(MIN_WINDING_WORK);
    let done = AtomicU64::new(0);
    let work = &done;
    let cell_z = |k: usize| origin[2] + (k as Real + 0.5) * h;
    // The mesh's own box: beyond it a point is outside the convex hull, so |w| ≤ ½.
    let k_lo = ((bbox_lo_z - origin[2]) / h - 0.5).ceil().max(0.0) as usize;
    let k_hi = (((bbox_hi_z - origin[2]) / h - 0.5).floor() as usize).min(nz - 1);
    // For each column: the solid cells' k, computed over the cores.
    let per_column = rig_geom::par::map(columns.len(), &|c| {
        let (col, s, e) = columns[c];
        let (i, j) = (col as usize % nx, col as usize / nx);
        let (x, y) = (col_x(i), col_y(j));
        let mut stack = Vec::new();
        // Past the budget the rest is skipped: the partial sum only grows, so the
        // verdict is the same as if every column were done (deterministic).
        if done.load(Ordering::Relaxed) > budget {
            return Vec::new();
        }
        let mut work = 0;
        let mut inside = |k: usize| {
            let (w, visits) = wn.at_counting([x, y, cell_z(k)], &mut stack);
            work += visits;
            w.abs() >= 0.5
        };
        let mut solid = Vec::new();
        // Runs of cells between the box's ends and the hits: w is continuous along each
        // run (no surface crossed), so a run is filled by its ends' verdict, and where
        // they differ the change is found by bisection.
        let mut bounds = vec![k_lo];
        for &(_, z) in &hits[s..e] {
            let k = ((z - origin[2]) / h - 0.5).ceil().max(0.0) as usize;
            bounds.push(k.clamp(k_lo, k_hi + 1));
        }
        bounds.push(k_hi + 1);
        for pair in bounds.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if b <= a {
                continue;
            }
            let (wa, wb) = (inside(a), inside(b - 1));
            let split = if wa == wb {
                if wa {
                    a
                } else {
                    b
                }
            } else {
                // The first cell with wb's verdict: inside(lo) = wa, inside(hi) = wb.
                let (mut lo, mut hi) = (a, b - 1);
                while hi - lo > 1 {
                    let m = (lo + hi) / 2;
                    if inside(m) == wa {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                hi
            };
            // Cells [a, split) have wa's verdict, [split, b) wb's.
            if wa {
                solid.extend(a as u32..split as u32);
            }
            if wb {
                solid.extend(split.max(a) as u32..b as u32);
            }
        }
        done.fetch_add(work, Ordering::Relaxed);
        solid
    });
    if work.load(Ordering::Relaxed) > budget {
        return Err(Refused::Costly);
    }
    for ((col, _, _), ks) in columns.iter().zip(per_column) {
        let (i, j) = (*col as usize % nx, *col as usize / nx);
        for k in ks {
            let at = grid.at(i, j, k as usize);
            grid.solid[at] = true;
        }
    }
    Ok(())
}

/// A grid seen along `axis`: the sizes of the other two axes (`b = axis + 1`,
/// `c = axis + 2`, mod 3) and, per column `ic · nb + ib`, whether it holds a solid cell.
struct Outline {
    nb: usize,
    nc: usize,
    filled: Vec<bool>,
}

fn outline(grid: &Grid, axis: usize) -> Outline {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let (nb, nc, na) = (grid.dims[b], grid.dims[c], grid.dims[axis]);
    let mut filled = vec![false; nb * nc];
    for ic in 0..nc {
        for ib in 0..nb {
            filled[ic * nb + ib] = (0..na).any(|ia| {
                let mut i = [0; 3];
                (i[axis], i[b], i[c]) = (ia, ib, ic);
                grid.solid[grid.at(i[0], i[1], i[2])]
            });
        }
    }
    Outline { nb, nc, filled }
}

/// The area of a flat sheet's outline over its convex hull's (monotone chain over the
/// cells' corners).
fn solidity(seen: &Outline) -> Real {
    let mut cells = 0usize;
    let mut corners: Vec<(i64, i64)> = Vec::new();
    for ic in 0..seen.nc {
        for ib in 0..seen.nb {
            if seen.filled[ic * seen.nb + ib] {
                cells += 1;
                let (x, y) = (ib as i64, ic as i64);
                corners.extend([(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)]);
            }
        }
    }
    corners.sort_unstable();
    corners.dedup();
    if corners.len() < 3 {
        return 1.0;
    }
    let turn = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(i64, i64)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let points: Vec<(i64, i64)> =
            if pass == 0 { corners.clone() } else { corners.iter().rev().copied().collect() };
        for p in points {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    let twice: i64 = (0..hull.len())
        .map(|i| {
            let (p, q) = (hull[i], hull[(i + 1) % hull.len()]);
            p.0 * q.1 - q.0 * p.1
        })
        .sum();
    let hull_area = twice.abs() as Real / 2.0;
    if hull_area > 0.0 {
        cells as Real / hull_area
    } else {
        1.0
    }
}

/// A flat sheet (a layer or two of cells across `axis`, at `plane`; `seen` along `axis`,
/// `dims` its grid's) as a pillow: its outline in the other two axes, each column as
/// thick as twice its depth inside the outline (a chamfer distance transform, cells of 1
/// and √2). Contraction flattens it to an even two-sided sheet at once, whose collapse
/// finds the outline's limbs: the alligator's two legs get chains (a round profile,
/// 2 √(d (2R − d)) in a limb of half-width R, swallowed its front leg into the fatter
/// body). Returns the new grid (deeper along `axis`) and its origin.
fn inflate(
    seen: &Outline,
    dims: [usize; 3],
    origin: Vec3,
    h: Real,
    axis: usize,
    plane: Real,
) -> (Grid, Vec3) {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let (nb, nc) = (seen.nb, seen.nc);
    let mut depth: Vec<Real> =
        seen.filled.iter().map(|&f| if f { Real::INFINITY } else { 0.0 }).collect();
    let diagonal = std::f64::consts::SQRT_2;
    for pass in 0..2 {
        let order: Vec<usize> =
            if pass == 0 { (0..nb * nc).collect() } else { (0..nb * nc).rev().collect() };
        for k in order {
            if depth[k] == 0.0 {
                continue;
            }
            let (ib, ic) = ((k % nb) as isize, (k / nb) as isize);
            let s: isize = if pass == 0 { -1 } else { 1 };
            let mut best = depth[k];
            for (db, dc, w) in [(s, 0, 1.0), (0, s, 1.0), (s, s, diagonal), (-s, s, diagonal)] {
                let (jb, jc) = (ib + db, ic + dc);
                let d = if jb < 0 || jc < 0 || jb >= nb as isize || jc >= nc as isize {
                    0.0
                } else {
                    depth[jc as usize * nb + jb as usize]
                };
                best = best.min(d + w);
            }
            depth[k] = best;
        }
    }
    let deepest = depth.iter().copied().filter(|d| d.is_finite()).fold(0.0, Real::max);
    let half = deepest.ceil() as usize + 1 + PAD;
    let mut dims = dims;
    dims[axis] = 2 * half + 1;
    let mut new_origin = origin;
    new_origin[axis] = plane - (half as Real + 0.5) * h;
    let mut out = Grid { dims, solid: vec![false; dims[0] * dims[1] * dims[2]] };
    for ic in 0..nc {
        for ib in 0..nb {
            let d = depth[ic * nb + ib];
            if d == 0.0 {
                continue;
            }
            let reach = (d - 0.5).max(0.0);
            for ia in 0..dims[axis] {
                if (ia as Real - half as Real).abs() <= reach {
                    let mut i = [0; 3];
                    (i[axis], i[b], i[c]) = (ia, ib, ic);
                    let k = out.at(i[0], i[1], i[2]);
                    out.solid[k] = true;
                }
            }
        }
    }
    (out, new_origin)
}

/// Empty cells the grid's border cannot reach (6-connected) are cavities: filled.
fn fill_cavities(grid: &mut Grid) {
    let [nx, ny, nz] = grid.dims;
    let mut outside = vec![false; grid.solid.len()];
    let mut queue: Vec<usize> = Vec::new();
    // The border cells are empty (PAD): start from one corner.
    outside[0] = true;
    queue.push(0);
    while let Some(c) = queue.pop() {
        let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let mut visit = |n: usize| {
            if !grid.solid[n] && !outside[n] {
                outside[n] = true;
                queue.push(n);
            }
        };
        if i > 0 {
            visit(c - 1);
        }
        if i + 1 < nx {
            visit(c + 1);
        }
        if j > 0 {
            visit(c - nx);
        }
        if j + 1 < ny {
            visit(c + nx);
        }
        if k > 0 {
            visit(c - nx * ny);
        }
        if k + 1 < nz {
            visit(c + nx * ny);
        }
    }
    for (s, o) in grid.solid.iter_mut().zip(outside) {
        *s = !o;
    }
}

/// Cells the surface passes through become solid: each triangle is halved across its
/// longest edge until no edge is longer than half a cell, and the cells of the pieces'
/// corners and centres are marked (work in proportion to the cells a triangle meets, also
/// for long slivers).
fn mark_surface(grid: &mut Grid, v: &[Vec3], tris: &[[u32; 3]], origin: Vec3, h: Real) {
    let dims = grid.dims;
    let index = |p: Vec3| {
        let c = [0, 1, 2].map(|k| (((p[k] - origin[k]) / h).max(0.0) as usize).min(dims[k] - 1));
        (c[2] * dims[1] + c[1]) * dims[0] + c[0]
    };
    let limit = 0.25 * h * h;
    let mut stack: Vec<[Vec3; 3]> = Vec::new();
    for t in tris {
        stack.push(t.map(|i| v[i as usize]));
        while let Some([a, b, c]) = stack.pop() {
            let edges = [rig_geom::dist2(a, b), rig_geom::dist2(b, c), rig_geom::dist2(c, a)];
            let (k, &longest) =
                edges.iter().enumerate().max_by(|x, y| x.1.total_cmp(y.1)).unwrap_or((0, &0.0));
            if !(longest > limit) || !longest.is_finite() {
                let centre = [0, 1, 2].map(|i| (a[i] + b[i] + c[i]) / 3.0);
                for p in [a, b, c, centre] {
                    grid.solid[index(p)] = true;
                }
                continue;
            }
            let mid = |p: Vec3, q: Vec3| [0, 1, 2].map(|i| 0.5 * (p[i] + q[i]));
            match k {
                0 => {
                    let m = mid(a, b);
                    stack.extend([[a, m, c], [m, b, c]]);
                }
                1 => {
                    let m = mid(b, c);
                    stack.extend([[a, b, m], [a, m, c]]);
                }
                _ => {
                    let m = mid(c, a);
                    stack.extend([[a, b, m], [m, b, c]]);
                }
            }
        }
    }
}

/// Step 5: each proxy vertex moves onto the user's surface where that is within `reach`
/// (the closest point among the triangles at its 16 nearest vertices and triangle
/// centres), so the proxy follows the mesh instead of the cells' staircase and is not a
/// half cell fatter; across holes and gaps it keeps its relaxed position.
fn project(positions: &mut [Vec3], v: &[Vec3], tris: &[[u32; 3]], reach: Real) {
    // Points: the vertices, then the triangles' centres; each leads to triangles.
    let mut points: Vec<Vec3> = v.to_vec();
    points.extend(rig_geom::triangle_centroids(v, tris));
    let mut start = vec![0u32; v.len() + 1];
    for t in tris {
        for &i in t {
            start[i as usize + 1] += 1;
        }
    }
    for i in 0..v.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; start[v.len()] as usize];
    for (f, t) in tris.iter().enumerate() {
        for &i in t {
            around[fill[i as usize] as usize] = f as u32;
            fill[i as usize] += 1;
        }
    }
    let tree = KdTree::new(&points);
    let moved = rig_geom::par::map(positions.len(), &|i| {
        let p = positions[i];
        let mut near = Vec::with_capacity(16);
        tree.k_nearest(p, 16, &mut near);
        let mut best = (reach * reach, p);
        let mut consider = |f: u32| {
            let [a, b, c] = tris[f as usize].map(|k| v[k as usize]);
            let q = rig_geom::closest_on_triangle(p, a, b, c);
            let d2 = rig_geom::dist2(p, q);
            if d2 < best.0 {
                best = (d2, q);
            }
        };
        for &(k, _) in &near {
            let k = k as usize;
            if k < v.len() {
                for &f in &around[start[k] as usize..start[k + 1] as usize] {
                    consider(f);
                }
            } else {
                consider((k - v.len()) as u32);
            }
        }
        // A tenth of the way back keeps two vertices that project to one point (a
        // corner of the mesh) apart: the proxy stays a manifold for `mesh-graph`.
        let q = best.1;
        [0, 1, 2].map(|k| q[k] + 0.1 * (p[k] - q[k]))
    });
    positions.copy_from_slice(&moved);
}

/// Step 3: adds cells until no critical configuration is left.
fn make_well_composed(grid: &mut Grid) {
    let [nx, ny, nz] = grid.dims;
    loop {
        let mut changed = false;
        for k in 0..nz - 1 {
            for j in 0..ny - 1 {
                for i in 0..nx - 1 {
                    let idx = [0, 1, 2, 3, 4, 5, 6, 7]
                        .map(|c| grid.at(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)));
                    let s = idx.map(|x| grid.solid[x]);
                    // 2×2 squares in the three planes through this block's low corner, and
                    // the block itself: corners c and c ^ 7 are antipodal.
                    for (p, q, r, t) in [(0, 1, 2, 3), (0, 1, 4, 5), (0, 2, 4, 6)] {
                        // Square p q / r t with diagonals (p, t) and (q, r).
                        let diag =
                            (s[p] && s[t] && !s[q] && !s[r]) || (s[q] && s[r] && !s[p] && !s[t]);
                        if diag {
                            for x in [p, q, r, t] {
                                grid.solid[idx[x]] = true;
                            }
                            changed = true;
                        }
                    }
                    let s = idx.map(|x| grid.solid[x]);
                    let count = s.iter().filter(|&&b| b).count();
                    // Two solid cells touching at a point only, or two empty ones: fill.
                    let want = count == 2;
                    if (count == 2 || count == 6)
                        && (0..8).any(|c| s[c] == want && s[c ^ 7] == want)
                    {
                        for x in idx {
                            grid.solid[x] = true;
                        }
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// Step 4: the cuberille surface with surface-nets relaxation, as triangles outward.
fn surface(grid: &Grid, origin: Vec3, h: Real) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let [nx, ny, nz] = grid.dims;
    let mut id: FastMap<[u32; 3], u32> = FastMap::default();
    let mut corner: Vec<[u32; 3]> = Vec::new();
    let mut quads: Vec<[u32; 4]> = Vec::new();
    let mut vertex = |c: [usize; 3]| -> u32 {
        let key = c.map(|x| x as u32);
        *id.entry(key).or_insert_with(|| {
            corner.push(key);
            (corner.len() - 1) as u32
        })
    };
    for k in 1..nz - 1 {
        for j in 1..ny - 1 {
            for i in 1..nx - 1 {
                if !grid.solid[grid.at(i, j, k)] {
                    continue;
                }
                let c = [i, j, k];
                for a in 0..3 {
                    for up in [false, true] {
                        let mut n = c;
                        if up {
                            n[a] += 1;
                        } else {
                            n[a] -= 1;
                        }
                        if grid.solid[grid.at(n[0], n[1], n[2])] {
                            continue;
                        }
                        // The face between the cells, its corners counter-clockwise seen
                        // from the empty side: b × c = a for the cyclic axes b, c.
                        let (b, cc) = ((a + 1) % 3, (a + 2) % 3);
                        let at = |db: usize, dc: usize| {
                            let mut p = c;
                            p[a] += usize::from(up);
                            p[b] += db;
                            p[cc] += dc;
                            p
                        };
                        let mut q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut vertex);
                        if !up {
                            q.reverse();
                        }
                        quads.push(q);
                    }
                }
            }
        }
    }
    let grid_point = |c: [u32; 3]| [0, 1, 2].map(|k| origin[k] + c[k] as Real * h);
    let mut pos: Vec<Vec3> = corner.iter().map(|&c| grid_point(c)).collect();
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); pos.len()];
    for q in &quads {
        for e in 0..4 {
            let (a, b) = (q[e], q[(e + 1) % 4]);
            if !nbrs[a as usize].contains(&b) {
                nbrs[a as usize].push(b);
                nbrs[b as usize].push(a);
            }
        }
    }
    // 40 rounds flatten the staircase (10 leave steps whose tiny medial balls hold the
    // contraction back: wuson kept a sheet-like torso).
    for _ in 0..40 {
        let next: Vec<Vec3> = (0..pos.len())
            .map(|i| {
                let home = grid_point(corner[i]);
                let m = nbrs[i].len() as Real;
                [0, 1, 2].map(|k| {
                    let mean = nbrs[i].iter().map(|&n| pos[n as usize][k]).sum::<Real>() / m;
                    mean.clamp(home[k] - 0.49 * h, home[k] + 0.49 * h)
                })
            })
            .collect();
        pos = next;
    }
    let mut tris = Vec::with_capacity(2 * quads.len());
    for q in &quads {
        let d = |a: u32, b: u32| rig_geom::dist2(pos[a as usize], pos[b as usize]);
        if d(q[0], q[2]) <= d(q[1], q[3]) {
            tris.push([q[0], q[1], q[2]]);
            tris.push([q[0], q[2], q[3]]);
        } else {
            tris.push([q[0], q[1], q[3]]);
            tris.push([q[1], q[2], q[3]]);
        }
    }
    (pos, tris)
}
