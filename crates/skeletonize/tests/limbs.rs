//! Limbs found: every limb tip of a mesh gets a leaf joint near it. The tips are found
//! independently of the skeleton, from the mesh alone: for the hand, the local maxima of
//! the geodesic distance from the wrist (its open boundary) over geodesic balls; for the horse, its four
//! hooves (connected pieces of the surface's lowest tenth) and the two ends of its length
//! (nose and tail).

use std::collections::BinaryHeap;

use rig_geom::{dist, Real, Vec3};
use rig_ir::Skeleton;

fn skeleton_of(path: &std::path::Path) -> Skeleton {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, &Default::default()).unwrap()
}

fn adjacency(s: &Skeleton) -> Vec<Vec<(usize, Real)>> {
    let g = &s.contracted.graph;
    let p = &g.welded.positions;
    let mut adj = vec![Vec::new(); p.len()];
    for e in &g.edges {
        let (a, b) = (e.a as usize, e.b as usize);
        let l = dist(p[a], p[b]);
        adj[a].push((b, l));
        adj[b].push((a, l));
    }
    adj
}

fn geodesic_from(adj: &[Vec<(usize, Real)>], sources: &[usize]) -> Vec<Real> {
    #[derive(PartialEq)]
    struct E(Real, usize);
    impl Eq for E {}
    impl PartialOrd for E {
        fn partial_cmp(&self, o: &E) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for E {
        fn cmp(&self, o: &E) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0)
        }
    }
    let mut d = vec![Real::INFINITY; adj.len()];
    let mut h = BinaryHeap::new();
    for &s in sources {
        d[s] = 0.0;
        h.push(E(0.0, s));
    }
    while let Some(E(dv, v)) = h.pop() {
        if dv > d[v] {
            continue;
        }
        for &(w, l) in &adj[v] {
            if dv + l < d[w] {
                d[w] = dv + l;
                h.push(E(dv + l, w));
            }
        }
    }
    d
}

/// Leaf joints, in normalised coordinates.
fn leaves(s: &Skeleton) -> Vec<Vec3> {
    let n = s.contracted.graph.normalization;
    (0..s.joints.len())
        .filter(|&j| !s.joints.iter().any(|x| x.parent == Some(j as u32)))
        .map(|j| n.to_normalized(s.joints[j].position))
        .collect()
}

/// Matches every tip to a distinct leaf within `radius` (greedy by distance), or panics
/// naming the tip that has none; returns which leaves were used.
fn assert_each_tip_has_its_own_leaf(
    what: &str,
    tips: &[(String, Vec3)],
    leaves: &[Vec3],
    radius: Real,
) -> Vec<bool> {
    let mut pairs: Vec<(Real, usize, usize)> = Vec::new();
    for (t, (_, p)) in tips.iter().enumerate() {
        for (l, q) in leaves.iter().enumerate() {
            pairs.push((dist(*p, *q), t, l));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut tip_leaf = vec![None; tips.len()];
    let mut used = vec![false; leaves.len()];
    for (d, t, l) in pairs {
        if d <= radius && tip_leaf[t].is_none() && !used[l] {
            tip_leaf[t] = Some(d);
            used[l] = true;
        }
    }
    for (t, (name, _)) in tips.iter().enumerate() {
        eprintln!("{what}: {name}: leaf at {:?}", tip_leaf[t]);
        assert!(tip_leaf[t].is_some(), "{what}: no leaf joint within {radius} of the {name}");
    }
    used
}

#[test]
fn hand_lowres_has_a_leaf_at_each_fingertip() {
    let s = skeleton_of(&test_data::fixture("hand_lowres.obj"));
    let adj = adjacency(&s);
    let g = &s.contracted.graph;
    let p = &g.welded.positions;
    // The wrist: the vertices of the open boundary.
    let mut count = std::collections::HashMap::new();
    for t in &g.welded.triangles {
        for k in 0..3 {
            let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            *count.entry((a, b)).or_insert(0) += 1;
        }
    }
    let wrist: Vec<usize> = count
        .iter()
        .filter(|(_, &c)| c == 1)
        .flat_map(|(&(a, b), _)| [a as usize, b as usize])
        .collect();
    assert!(!wrist.is_empty(), "hand_lowres is open at the wrist");
    let d = geodesic_from(&adj, &wrist);
    // Tips: vertices farther from the wrist than every vertex within a geodesic 0.1 of
    // them, and more than a third of the farthest distance away (no bumps on the palm).
    let far = d.iter().copied().fold(0.0, Real::max);
    let mut tips: Vec<(String, Vec3)> = Vec::new();
    for v in 0..p.len() {
        if d[v] < far / 3.0 {
            continue;
        }
        let around = geodesic_from(&adj, &[v]);
        let is_max = (0..p.len())
            .all(|w| w == v || around[w] > 0.1 || d[w] < d[v] || (d[w] == d[v] && w > v));
        if is_max {
            tips.push((format!("fingertip {}", tips.len() + 1), p[v]));
        }
    }
    assert_eq!(tips.len(), 5, "the mesh test should find five fingertips: {tips:?}");
    assert_each_tip_has_its_own_leaf("hand_lowres", &tips, &leaves(&s), 0.1);
    assert_eq!(leaves(&s).len(), 5, "one leaf per finger, no spurs");
}

#[test]
fn horse_has_a_leaf_at_each_hoof_the_nose_and_the_tail() {
    let Some(path) = test_data::shared_mesh("horse_v1987.off") else { return };
    let s = skeleton_of(&path);
    let adj = adjacency(&s);
    let p = &s.contracted.graph.welded.positions;
    let b = rig_geom::Aabb::of_points(p);
    let ext = rig_geom::sub(b.max, b.min);
    // The horse stands on z (the file's up); its length is the longer horizontal axis.
    let up = 2;
    let long = if ext[0] > ext[1] { 0 } else { 1 };
    let low: Vec<bool> = p.iter().map(|q| q[up] < b.min[up] + 0.1 * ext[up]).collect();
    // Hooves: connected pieces of the low vertices.
    let hooves = pieces(&adj, &low);
    assert_eq!(hooves.len(), 4, "the mesh test should find four hooves");
    let tips: Vec<(String, Vec3)> =
        hooves.iter().enumerate().map(|(k, m)| (format!("hoof {}", k + 1), mean(p, m))).collect();
    let leaves = leaves(&s);
    let used = assert_each_tip_has_its_own_leaf("horse_v1987", &tips, &leaves, 0.12);
    // Head and tail: a further leaf in the last 15 % of the length at each end, above the
    // legs (this horse's tail is a stub at the top of the rump).
    for (name, sign) in [("one end", 1.0), ("the other end", -1.0)] {
        let reach = sign * if sign > 0.0 { b.max[long] } else { b.min[long] };
        let found = leaves.iter().enumerate().any(|(l, q)| {
            !used[l]
                && sign * q[long] >= reach - 0.15 * ext[long]
                && q[up] > b.min[up] + 0.3 * ext[up]
        });
        eprintln!("horse_v1987: {name}: leaf {found}");
        assert!(found, "horse_v1987: no leaf (head or tail) at {name} of its length");
    }
}

/// Large meshes are skeletonized on the proxy `contract` ran on. Forced here on koala_100k
/// (50k vertices) with the default 25k-vertex proxy: the four legs and the head of the
/// direct skeleton keep a leaf nearby (measured: the direct skeleton's second head leaf,
/// an ear, and a one-vertex spur are lost).
#[test]
fn the_proxy_skeleton_keeps_the_direct_skeletons_limbs() {
    let Some(data) = test_data::shared_data() else { return };
    let path = data.join("meshes/koala_100k.obj");
    let source = mesh_io::load_path(&path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let direct = contract::run(graph.clone(), &Default::default()).unwrap();
    let o = contract::Options { proxy_above: 1000, ..Default::default() };
    let proxied = contract::run(graph, &o).unwrap();
    assert!(proxied.proxy.is_some() && direct.proxy.is_none());
    let a = skeletonize::run(direct, &Default::default()).unwrap();
    let b = skeletonize::run(proxied, &Default::default()).unwrap();
    rig_ir::encode_frame(&b).unwrap();
    assert!(b.report.curve_nodes < a.report.curve_nodes * 2, "a proxy-sized curve skeleton");
    let (la, lb) = (leaves(&a), leaves(&b));
    let matched = la.iter().filter(|p| lb.iter().any(|q| dist(**p, *q) <= 0.1)).count();
    eprintln!(
        "koala_100k: {} direct leaves, {} proxy leaves, {matched} matched",
        la.len(),
        lb.len()
    );
    assert!(
        la.len() >= 5 && matched >= 5,
        "koala_100k on a proxy: only {matched} of {} leaves kept",
        la.len()
    );
}

/// Connected pieces (over mesh edges) of the vertices `keep` selects.
fn pieces(adj: &[Vec<(usize, Real)>], keep: &[bool]) -> Vec<Vec<usize>> {
    let mut piece = vec![usize::MAX; keep.len()];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for v in 0..keep.len() {
        if !keep[v] || piece[v] != usize::MAX {
            continue;
        }
        let mut stack = vec![v];
        piece[v] = out.len();
        let mut members = Vec::new();
        while let Some(a) = stack.pop() {
            members.push(a);
            for &(w, _) in &adj[a] {
                if keep[w] && piece[w] == usize::MAX {
                    piece[w] = out.len();
                    stack.push(w);
                }
            }
        }
        out.push(members);
    }
    out
}

fn mean(p: &[Vec3], members: &[usize]) -> Vec3 {
    let c = members.iter().fold([0.0; 3], |acc, &v| rig_geom::add(acc, p[v]));
    rig_geom::scale(c, 1.0 / members.len() as Real)
}

/// The stretching cat stands on y. Its front legs lie side by side on the ground and touch
/// along their length (one piece of the lowest 3 % of the surface, one cross-section loop
/// from elbow to paws), so they are one limb to a curve skeleton: the test asks for a leaf
/// at each hind paw, at the far end of the joined front legs, at the tail tip and on the
/// head.
#[test]
fn cat_lowres_has_a_leaf_at_each_hind_paw_the_front_paws_the_tail_and_the_head() {
    let s = skeleton_of(&test_data::fixture("cat_lowres.obj"));
    let adj = adjacency(&s);
    let p = &s.contracted.graph.welded.positions;
    let b = rig_geom::Aabb::of_points(p);
    let ext = rig_geom::sub(b.max, b.min);
    let low: Vec<bool> = p.iter().map(|q| q[1] < b.min[1] + 0.03 * ext[1]).collect();
    let mut ground = pieces(&adj, &low);
    ground.sort_by_key(|m| std::cmp::Reverse(m.len()));
    assert_eq!(
        ground.len(),
        3,
        "the mesh test should find the joined front legs and two hind paws"
    );
    let front = &ground[0];
    assert!(mean(p, front)[0] < 0.0 && ground[1..].iter().all(|m| mean(p, m)[0] > 0.0));
    // The far end of the front legs: their vertex farthest from the hind paws.
    let hind = rig_geom::scale(rig_geom::add(mean(p, &ground[1]), mean(p, &ground[2])), 0.5);
    let paws = front
        .iter()
        .map(|&v| p[v])
        .max_by(|a, c| dist(*a, hind).total_cmp(&dist(*c, hind)))
        .unwrap();
    let tail = *p.iter().max_by(|a, c| a[1].total_cmp(&c[1])).unwrap();
    let tips = vec![
        ("hind paw 1".to_string(), mean(p, &ground[1])),
        ("hind paw 2".to_string(), mean(p, &ground[2])),
        ("front paws".to_string(), paws),
        ("tail tip".to_string(), tail),
    ];
    let leaves = leaves(&s);
    let used = assert_each_tip_has_its_own_leaf("cat_lowres", &tips, &leaves, 0.1);
    // Head: another leaf in the front half, above the front legs.
    let head = leaves.iter().enumerate().any(|(l, q)| {
        !used[l] && q[0] < (b.min[0] + b.max[0]) / 2.0 && q[1] > b.min[1] + 0.25 * ext[1]
    });
    assert!(head, "cat_lowres: no leaf on the head");
}

/// koala_100k's collapse leaves one chain into the head, whose region holds the snout and
/// the right ear: splitting the leaf at its separate tips gives the ear its own leaf (the
/// ears are the two pieces of the top 5 % of the surface).
#[test]
fn a_leaf_region_with_two_separate_tips_is_split() {
    let Some(data) = test_data::shared_data() else { return };
    let source = mesh_io::load_path(&data.join("meshes/koala_100k.obj"), None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    // The tip split alone: no symmetry, no trunk or socket joints, which would change both.
    let on = skeletonize::Options {
        symmetry: 0.0,
        spine_segment: 0.0,
        sockets: false,
        ..Default::default()
    };
    let off = skeletonize::Options { tip_persistence: 0.0, ..on.clone() };
    let plain = skeletonize::run(contracted.clone(), &off).unwrap();
    let s = skeletonize::run(contracted, &on).unwrap();
    assert!(s.report.tips_split >= 2 && plain.report.tips_split == 0);
    assert_eq!(s.joints.len() as u64, plain.joints.len() as u64 + s.report.tips_split);
    let adj = adjacency(&s);
    let p = &s.contracted.graph.welded.positions;
    let b = rig_geom::Aabb::of_points(p);
    let top: Vec<bool> = p.iter().map(|q| q[1] > b.max[1] - 0.05 * (b.max[1] - b.min[1])).collect();
    let ears: Vec<Vec3> = pieces(&adj, &top).iter().map(|m| mean(p, m)).collect();
    assert_eq!(ears.len(), 2, "the mesh test should find two ears");
    let nearest = |leaves: &[Vec3], e: Vec3| {
        leaves.iter().map(|&q| dist(q, e)).fold(Real::INFINITY, Real::min)
    };
    let (with, without) = (leaves(&s), leaves(&plain));
    let gained = ears
        .iter()
        .filter(|&&e| {
            let (a, z) = (nearest(&with, e), nearest(&without, e));
            eprintln!("koala_100k: ear leaf at {a:.3} split, {z:.3} unsplit");
            a < 0.06 && z > 0.1
        })
        .count();
    assert!(gained >= 1, "splitting should give an ear its own leaf");
    // Every leaf of the plain skeleton but the split one is still there.
    let kept = without.iter().filter(|q| with.iter().any(|w| dist(**q, *w) < 1e-9)).count();
    assert_eq!(kept, without.len() - 1);
}

/// smpl_man stands in a T-pose: each arm is straight from the shoulder to the wrist, so
/// merging nearly collinear chain joints alone would leave one bone from the neck to the
/// wrist. The bone-length limit keeps a joint in the middle of each arm (30–60 % of the
/// way out to the fingertips, where the elbow is; the torso is narrower than that), before
/// naming.
#[test]
fn a_straight_arm_keeps_a_joint_near_its_elbow() {
    let Some(path) = test_data::shared_mesh("smpl_man.obj") else { return };
    let source = mesh_io::load_path(&path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    // Without naming, which would split an elbow into a straight arm anyway.
    let named = skeletonize::Options { kind: skeletonize::KindChoice::None, ..Default::default() };
    let unlimited = skeletonize::Options { max_bone: 0.0, ..named.clone() };
    let plain = skeletonize::run(contracted.clone(), &unlimited).unwrap();
    let s = skeletonize::run(contracted, &named).unwrap();
    let g = &s.contracted.graph;
    let reach = g.welded.positions.iter().map(|p| p[0].abs()).fold(0.0, Real::max);
    let mid_arm = |s: &Skeleton, side: Real| {
        s.joints
            .iter()
            .map(|j| side * g.normalization.to_normalized(j.position)[0] / reach)
            .filter(|&x| (0.3..=0.6).contains(&x))
            .count()
    };
    for side in [-1.0, 1.0] {
        let (with, without) = (mid_arm(&s, side), mid_arm(&plain, side));
        eprintln!("smpl_man arm {side}: {with} mid-arm joints, {without} without the limit");
        assert!(with >= 1, "arm {side}: no joint between shoulder and wrist");
    }
    assert!(mid_arm(&plain, -1.0) + mid_arm(&plain, 1.0) < 2, "the case this guards");
}

/// The limb tips of a standing body, from the mesh alone: the connected pieces of its
/// lowest `low` of the height (feet or hooves) and, with `side` > 0, on either side the
/// lowest piece of the outermost `side` of its width along x above the lowest fifth
/// (hands and flippers hang below shoulder armour; toes can reach as far out).
fn standing_tips(s: &Skeleton, low: Real, side: Real) -> Vec<(String, Vec3)> {
    let adj = adjacency(s);
    let p = &s.contracted.graph.welded.positions;
    let b = rig_geom::Aabb::of_points(p);
    let ext = rig_geom::sub(b.max, b.min);
    let is_low: Vec<bool> = p.iter().map(|q| q[1] < b.min[1] + low * ext[1]).collect();
    let mut tips: Vec<(String, Vec3)> = pieces(&adj, &is_low)
        .iter()
        .enumerate()
        .map(|(k, m)| (format!("foot {}", k + 1), mean(p, m)))
        .collect();
    if side > 0.0 {
        for (name, sign) in [("left hand", 1.0), ("right hand", -1.0)] {
            let edge = if sign > 0.0 { b.max[0] } else { b.min[0] };
            // Above the feet (their toes can reach as far out).
            let outer: Vec<bool> = p
                .iter()
                .map(|q| sign * (q[0] - edge) > -side * ext[0] && q[1] > b.min[1] + 0.2 * ext[1])
                .collect();
            let lowest = pieces(&adj, &outer)
                .iter()
                .map(|m| mean(p, m))
                .min_by(|a, b| a[1].total_cmp(&b[1]));
            tips.extend(lowest.map(|c| (name.to_string(), c)));
        }
    }
    tips
}

/// Low-poly and open bodies keep every limb: a leaf at each of camel_b's four hooves
/// (its mesh is cut open and welded back), at decimated_knight's feet and hands (1,000
/// faces) and at the penguin's feet and flippers.
#[test]
fn low_poly_bodies_have_a_leaf_at_every_limb() {
    if test_data::shared_data().is_none() {
        return;
    }
    for (name, low, side, count) in [
        ("camel_b.obj", 0.03, 0.0, 4),
        ("decimated_knight.off", 0.05, 0.1, 4),
        ("penguin.obj", 0.05, 0.08, 4),
    ] {
        let path = test_data::dev_meshes().into_iter().find(|p| p.ends_with(name)).unwrap();
        let s = skeleton_of(&path);
        let tips = standing_tips(&s, low, side);
        assert_eq!(tips.len(), count, "{name}: the mesh test should find {count} limb tips");
        assert_each_tip_has_its_own_leaf(name, &tips, &leaves(&s), 0.1);
    }
}
