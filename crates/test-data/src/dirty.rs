//! Dirty variants of a clean mesh, made in tests (no data files): what scans, exports and
//! kit-bashing do to real models. Every variant keeps the triangles' orientation and is
//! deterministic (a fixed-seed generator).

type Vec3 = [f64; 3];

/// A small deterministic generator (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.unit() * n as f64) as usize % n.max(1)
    }
}

fn diagonal(v: &[Vec3]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Moves `p` by up to `amount` along each axis: copies of one position that should stay
/// apart (weld tolerance 0) are not bit-identical.
fn jitter(p: Vec3, amount: f64, rng: &mut Rng) -> Vec3 {
    p.map(|c| c + (2.0 * rng.unit() - 1.0) * amount)
}

/// A triangle soup: every triangle with its own three vertices, each moved by up to 1e-6
/// of the diagonal (as a float round trip through an exporter leaves them).
pub fn soup(v: &[Vec3], t: &[[u32; 3]], seed: u64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let eps = 1e-6 * diagonal(v);
    let mut pos = Vec::with_capacity(3 * t.len());
    let mut tris = Vec::with_capacity(t.len());
    for tri in t {
        let base = pos.len() as u32;
        for &i in tri {
            pos.push(jitter(v[i as usize], eps, &mut rng));
        }
        tris.push([base, base + 1, base + 2]);
    }
    (pos, tris)
}

/// `fraction` of the triangles removed in small random holes: patches of one to seven
/// triangles grown across shared vertices from random seeds.
pub fn holes(v: &[Vec3], t: &[[u32; 3]], fraction: f64, seed: u64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); v.len()];
    for (f, tri) in t.iter().enumerate() {
        for &i in tri {
            around[i as usize].push(f);
        }
    }
    let target = (fraction * t.len() as f64) as usize;
    let mut removed = vec![false; t.len()];
    let mut count = 0;
    while count < target {
        let mut f = rng.below(t.len());
        for _ in 0..1 + rng.below(7) {
            if !removed[f] {
                removed[f] = true;
                count += 1;
            }
            let corner = t[f][rng.below(3)] as usize;
            f = around[corner][rng.below(around[corner].len())];
        }
    }
    let tris = t.iter().zip(&removed).filter(|(_, &r)| !r).map(|(t, _)| *t).collect();
    (v.to_vec(), tris)
}

/// The mesh cut along random planes through its middle third until it falls into at
/// least `pieces` parts: each triangle goes to the part of its centroid, and each part
/// gets its own copies of its vertices (moved by up to 1e-6 of the diagonal).
pub fn cut(v: &[Vec3], t: &[[u32; 3]], pieces: usize, seed: u64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut rng = Rng::new(seed);
    let eps = 1e-6 * diagonal(v);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centroid = |tri: &[u32; 3]| {
        [0, 1, 2].map(|k| tri.iter().map(|&i| v[i as usize][k]).sum::<f64>() / 3.0)
    };
    let mut planes: Vec<(Vec3, Vec3)> = Vec::new();
    let part_of = |planes: &[(Vec3, Vec3)], c: Vec3| -> u64 {
        planes.iter().enumerate().fold(0, |acc, (b, (n, p))| {
            let side = (0..3).map(|k| n[k] * (c[k] - p[k])).sum::<f64>() > 0.0;
            acc | (u64::from(side) << b)
        })
    };
    loop {
        let n = [0; 3].map(|_| 2.0 * rng.unit() - 1.0);
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-9);
        let p = [0, 1, 2].map(|k| lo[k] + (1.0 + rng.unit()) / 3.0 * (hi[k] - lo[k]));
        planes.push((n.map(|x| x / len), p));
        let mut parts: Vec<u64> = t.iter().map(|tri| part_of(&planes, centroid(tri))).collect();
        parts.sort_unstable();
        parts.dedup();
        if parts.len() >= pieces || planes.len() >= 60 {
            break;
        }
    }
    let mut copy: std::collections::HashMap<(u64, u32), u32> = Default::default();
    let mut pos = Vec::new();
    let tris = t
        .iter()
        .map(|tri| {
            let part = part_of(&planes, centroid(tri));
            tri.map(|i| {
                *copy.entry((part, i)).or_insert_with(|| {
                    pos.push(jitter(v[i as usize], eps, &mut rng));
                    (pos.len() - 1) as u32
                })
            })
        })
        .collect();
    (pos, tris)
}

/// The genus raised by one: two triangles a few rings apart near `near` (the closest pair
/// at 2–4 % of the diagonal from each other, sharing no vertex) are removed and their
/// boundaries joined by a short tube of six triangles.
pub fn handle(v: &[Vec3], t: &[[u32; 3]], near: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let d = diagonal(v);
    let centroid = |tri: &[u32; 3]| {
        [0, 1, 2].map(|k| tri.iter().map(|&i| v[i as usize][k]).sum::<f64>() / 3.0)
    };
    let dist = |a: Vec3, b: Vec3| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
    let by_nearness = |c: Vec3| {
        let mut order: Vec<usize> = (0..t.len()).collect();
        order.sort_by(|&a, &b| dist(centroid(&t[a]), c).total_cmp(&dist(centroid(&t[b]), c)));
        order
    };
    let first = by_nearness(near)[0];
    let c1 = centroid(&t[first]);
    let second = by_nearness(c1)
        .into_iter()
        .find(|&f| {
            let r = dist(centroid(&t[f]), c1) / d;
            (0.02..=0.04).contains(&r) && !t[f].iter().any(|i| t[first].contains(i))
        })
        .expect("a second triangle near the first");
    let (a, b) = (t[first], t[second]);
    let mut tris: Vec<[u32; 3]> =
        t.iter().enumerate().filter(|&(f, _)| f != first && f != second).map(|(_, t)| *t).collect();
    // The tube uses each hole's edges the way the removed triangle did (its neighbours
    // use them the other way): a_k → a_k+1 on one side, b's reversed on the other.
    let rb = [b[0], b[2], b[1]];
    for k in 0..3 {
        let (p, q) = (a[k], a[(k + 1) % 3]);
        let (r, s) = (rb[k], rb[(k + 1) % 3]);
        tris.push([p, q, s]);
        tris.push([p, s, r]);
    }
    (v.to_vec(), tris)
}

/// Every triangle split into four at its edges' midpoints (the shape unchanged, four
/// times the triangles): the same model as a finer export or a remesh samples it.
pub fn subdivide(v: &[Vec3], t: &[[u32; 3]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut pos = v.to_vec();
    let mut mid = std::collections::HashMap::new();
    let mut midpoint = |a: u32, b: u32, pos: &mut Vec<Vec3>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (pos[a as usize], pos[b as usize]);
            pos.push([0, 1, 2].map(|k| 0.5 * (p[k] + q[k])));
            (pos.len() - 1) as u32
        })
    };
    let mut tris = Vec::with_capacity(4 * t.len());
    for &[a, b, c] in t {
        let (ab, bc, ca) =
            (midpoint(a, b, &mut pos), midpoint(b, c, &mut pos), midpoint(c, a, &mut pos));
        tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    (pos, tris)
}
