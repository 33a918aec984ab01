//! Dirty meshes through the watertight proxy (issue 15): synthetic soups, hole-punched,
//! cut and handled versions of dev meshes made here (`test_data::dirty`), wuson's 51
//! parts, hands forced through the proxy, a 30,000-gon and a soup of 20,000 loose
//! triangles. Each compares with the clean mesh's own skeleton where it can.

use rig_geom::{dist, InsideTester, Real, Vec3};
use rig_ir::{BodyKind, ProxyKind, Skeleton, SourceMesh};
use skeletonize::Options;
use test_data::dirty;

fn dev_mesh(name: &str) -> Option<std::path::PathBuf> {
    test_data::dev_meshes().into_iter().find(|p| p.file_name().is_some_and(|f| f == name))
}

fn clean(name: &str) -> Option<SourceMesh> {
    Some(mesh_io::load_path(&dev_mesh(name)?, None).unwrap())
}

fn with(m: &SourceMesh, (positions, triangles): (Vec<Vec3>, Vec<[u32; 3]>)) -> SourceMesh {
    SourceMesh { name: m.name.clone(), positions, triangles, ..Default::default() }
}

/// The pipeline to a skeleton with the weld off (so that a soup stays a soup).
fn skeleton(m: SourceMesh, proxy: contract::ProxyMode) -> Skeleton {
    let graph =
        mesh_graph::run(m, &mesh_graph::Options { weld_tolerance: 0.0, ..Default::default() })
            .unwrap();
    let c = contract::run(graph, &contract::Options { proxy, ..Default::default() }).unwrap();
    skeletonize::run(c, &Options::default()).unwrap()
}

fn diag(s: &Skeleton) -> Real {
    1.0 / s.contracted.graph.normalization.scale
}

fn joint<'a>(s: &'a Skeleton, name: &str) -> Option<&'a rig_ir::Joint> {
    s.joints.iter().find(|j| j.name == name)
}

fn leaves(s: &Skeleton) -> Vec<Vec3> {
    let children = rig_ir::children_of(&s.joints);
    s.joints.iter().zip(&children).filter(|(_, c)| c.is_empty()).map(|(j, _)| j.position).collect()
}

/// Where a limb reaches: the joint of `from`'s subtree farthest from it.
fn reach(s: &Skeleton, from: &str) -> Vec3 {
    let children = rig_ir::children_of(&s.joints);
    let start = s.joints.iter().position(|j| j.name == from).unwrap();
    let (mut best, mut far) = (s.joints[start].position, 0.0);
    let mut stack = vec![start];
    while let Some(k) = stack.pop() {
        let d = dist(s.joints[k].position, s.joints[start].position);
        if d > far {
            (best, far) = (s.joints[k].position, d);
        }
        stack.extend(&children[k]);
    }
    best
}

fn on_watertight_proxy(s: &Skeleton) -> bool {
    s.contracted.proxy.as_ref().is_some_and(|p| p.kind == ProxyKind::Watertight)
}

/// Joints outside the proxy's closed surface (user units; none may be more than 1 % of the
/// diagonal outside — a joint on the surface of a thin part counts as inside).
fn joints_outside_proxy(s: &Skeleton) -> usize {
    let pg = s.contracted.proxy.as_ref().and_then(|p| p.graph.as_deref()).unwrap();
    let inside = InsideTester::new(&pg.welded.positions, &pg.welded.triangles);
    let tree = rig_geom::KdTree::new(&pg.welded.positions);
    s.joints
        .iter()
        .filter(|j| {
            let p = pg.normalization.to_normalized(j.position);
            let near = tree.nearest(p).map_or(Real::INFINITY, |(_, d2)| d2.sqrt());
            !inside.contains(p) && near > 0.01
        })
        .count()
}

/// smpl_man as a soup, with 5 % of its triangles gone in holes, cut into 40 pieces, and
/// with a handle. The soup's and the pieces' cracks are welded and the holes filled
/// (mesh-graph), so the first three are contracted as closed meshes again, the handle (a
/// clean genus-1 mesh) as it is: each is a biped with the clean mesh's limbs — as many
/// leaves, each within 3 % of the diagonal of one of the clean skeleton's and the other
/// way round (fingers included) — and no loop cut.
#[test]
fn dirty_humans_keep_the_clean_limbs() {
    let Some(m) = clean("smpl_man.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    let d = diag(&reference);
    let mut variants = torn(&m);
    variants.push(("handle", dirty::handle(&m.positions, &m.triangles, belly(&m))));
    let clean_tips = leaves(&reference);
    for (what, mesh) in variants {
        let s = skeleton(with(&m, mesh), contract::ProxyMode::Auto);
        assert!(s.contracted.proxy.is_none(), "{what}: {:?}", s.contracted.graph.report.dirty);
        let body = s.report.body.as_ref().unwrap();
        // The cut is the clean mesh again up to its copies' 1e-6 moves, yet its torso's
        // sheet first collapses into another tree (the legs hang from the left shoulder):
        // the edge collapse of a medial sheet is that sensitive (docs/limitations.md). Such
        // a tree fits no biped, and its hand is no hand model (it leaves the body beyond
        // it), so the collapse is run again and a restart's upright biped kept.
        assert_eq!(body.kind, BodyKind::Biped, "{what}");
        assert_eq!(body.up, [0.0, 1.0, 0.0], "{what}");
        assert!(s.report.loops_cut.is_empty(), "{what}: {} loops cut", s.report.loops_cut.len());
        let tips = leaves(&s);
        let (miss, extra) = (farthest(&clean_tips, &tips) / d, farthest(&tips, &clean_tips) / d);
        eprintln!(
            "smpl_man {what}: {} joints, {} leaves (clean {}), a clean leaf at most {miss:.3} \
             from one of these, these at most {extra:.3} from a clean one",
            s.joints.len(),
            tips.len(),
            clean_tips.len()
        );
        // Every clean limb is there; only the holes may add a few short branches (where
        // a filled hole changed the surface near a spur the clean mesh's skeleton just
        // pruned: measured, the two heels and one on the chest).
        assert!(miss <= 0.03, "{what}: a clean leaf {miss:.3} of the diagonal from any");
        if what == "holes" {
            assert!(tips.len() <= clean_tips.len() + 3, "{what}: {} leaves", tips.len());
        } else {
            assert_eq!(tips.len(), clean_tips.len(), "{what}");
            assert!(extra <= 0.03, "{what}: a leaf {extra:.3} of the diagonal from any clean one");
        }
    }
}

/// smpl_man sampled four times finer (every triangle split at its edges' midpoints: the
/// same shape, 27,554 vertices) is contracted directly. Its torso's medial sheet first
/// collapsed askew — the spine a chord from the hips to the right shoulder — and the
/// whole was named a hand (the right hand's five fingers, the body its "thumb"); a hand
/// that leaves most of the mesh beyond its palm is no hand model, so the collapse runs
/// again, and of the restarts the one standing upright is kept over a full quadruped fit
/// lying on its belly. It is an upright biped whose every clean leaf but the crown has one
/// within 3 % of the diagonal, the crown one within 4 %. (Measured 1.4 % for all, 15
/// leaves against 13, while a biped needed exactly two to four ground leaves; since the
/// toes of one foot count as one foot the first collapse fits, its toes split, its head's
/// chain running from the face to the back of the head with the ears off it: the hands'
/// and feet's leaves within 1.4 %, the crown's nearest leaf 3.2 %, 19 leaves.)
#[test]
fn a_human_sampled_finer_is_still_an_upright_biped() {
    let Some(m) = clean("smpl_man.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    let d = diag(&reference);
    let s =
        skeleton(with(&m, dirty::subdivide(&m.positions, &m.triangles)), contract::ProxyMode::Auto);
    assert!(s.contracted.proxy.is_none());
    let body = s.report.body.as_ref().unwrap();
    let tips = leaves(&s);
    let crown = joint(&reference, "HeadTop_End").unwrap().position;
    let limbs: Vec<Vec3> = leaves(&reference).into_iter().filter(|&p| p != crown).collect();
    let miss = farthest(&limbs, &tips) / d;
    let crown_miss = farthest(&[crown], &tips) / d;
    eprintln!(
        "smpl_man subdivided: {:?} up {:?}, {} joints, {} leaves, a clean limb's leaf at most {miss:.3} away, the crown {crown_miss:.3}, {} restarts",
        body.kind,
        body.up,
        s.joints.len(),
        tips.len(),
        s.report.collapse_restarts
    );
    assert_eq!(body.kind, BodyKind::Biped);
    assert_eq!(body.up, [0.0, 1.0, 0.0]);
    assert!(s.report.loops_cut.is_empty());
    assert!(miss <= 0.03, "a clean leaf {miss:.3} of the diagonal from any");
    assert!(crown_miss <= 0.04, "the clean crown {crown_miss:.3} of the diagonal from any leaf");
}

/// The same dirty humans forced through the watertight proxy: bipeds whose limbs end
/// where the clean mesh's do — the toes within 3 % of the diagonal; each arm's reach (its
/// subtree's joint farthest from the shoulder) and the head's end within 6 % (the proxy's
/// cells do not separate SMPL's fingers, so its arm chains end in the palm, 5 % short of
/// the clean mesh's fingertips) — with no loop cut and every joint inside the proxy.
/// (Joints inside a chain are placed by the names' alignment and move more: the knees by
/// up to 14 %.)
#[test]
fn dirty_humans_through_the_proxy_keep_their_limbs() {
    let Some(m) = clean("smpl_man.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    let d = diag(&reference);
    for (what, mesh) in torn(&m) {
        let s = skeleton(with(&m, mesh), contract::ProxyMode::Watertight);
        assert!(on_watertight_proxy(&s), "{what}");
        let body = s.report.body.as_ref().unwrap();
        assert_eq!(body.kind, BodyKind::Biped, "{what}");
        assert!(s.report.loops_cut.is_empty(), "{what}: {} loops cut", s.report.loops_cut.len());
        let mut line = format!("smpl_man {what} (proxy): {} joints", s.joints.len());
        let mut worst: Vec<String> = Vec::new();
        for (name, tolerance) in
            [("LeftToeBase", 0.03), ("RightToeBase", 0.03), ("HeadTop_End", 0.06)]
        {
            let (a, b) = (joint(&reference, name).unwrap(), joint(&s, name));
            let b = b.unwrap_or_else(|| panic!("{what}: no {name}"));
            let off = dist(a.position, b.position) / d;
            line += &format!(", {name} {off:.3}");
            if off > tolerance {
                worst.push(format!("{name} is {off:.3} of the diagonal off"));
            }
        }
        for (arm, hand) in [("LeftArm", "LeftHand"), ("RightArm", "RightHand")] {
            let (a, b) = (reach(&reference, arm), reach(&s, arm));
            let off = dist(a, b) / d;
            line += &format!(", {hand} reach {off:.3}");
            if off > 0.06 {
                worst.push(format!("{hand}'s reach is {off:.3} of the diagonal off"));
            }
        }
        eprintln!("{line}");
        assert!(worst.is_empty(), "{what}: {}", worst.join("; "));
        assert_eq!(joints_outside_proxy(&s), 0, "{what}");
    }
}

/// Positions and triangles.
type Triangles = (Vec<Vec3>, Vec<[u32; 3]>);

/// smpl_man as a soup, with 5 % of its triangles in holes, and cut into 40 pieces.
fn torn(m: &SourceMesh) -> Vec<(&'static str, Triangles)> {
    vec![
        ("soup", dirty::soup(&m.positions, &m.triangles, 1)),
        ("holes", dirty::holes(&m.positions, &m.triangles, 0.05, 2)),
        ("cut", dirty::cut(&m.positions, &m.triangles, 40, 3)),
    ]
}

/// A point on the belly, at 60 % of the height: where the handle goes.
fn belly(m: &SourceMesh) -> Vec3 {
    let b = rig_geom::Aabb::of_points(&m.positions);
    [0.5 * (b.min[0] + b.max[0]), b.min[1] + 0.6 * (b.max[1] - b.min[1]), b.max[2]]
}

/// The largest distance from a point of `from` to its nearest point of `to`.
fn farthest(from: &[Vec3], to: &[Vec3]) -> Real {
    from.iter()
        .map(|p| to.iter().map(|q| dist(*p, *q)).fold(Real::INFINITY, Real::min))
        .fold(0.0, Real::max)
}

/// The cat as a soup, cut into 40 pieces and with 5 % of its triangles in holes, as
/// mesh-graph repairs them (the first two welded back together, the holes filled): each
/// is a quadruped, contracted as it is, without a loop cut, with just the clean cat's six
/// leaves, each within 3 % of the diagonal of a clean one (measured 1.7 %, 2.9 % and
/// 1.7 %), its head and its tail reaching where the clean cat's do (within 5 %). (The
/// soup was named facing its
/// tail, its paws 3.3 % off, until the head was told by the thickness halfway along each
/// end.) The cut is the clean cat again but for its copies' 1e-6 moves, which were enough
/// to lose a front leg's chain (`other`) until a skeleton fitting no body was collapsed
/// again (4 restarts). The holed cat had three more leaves and a front paw 7.1 % off
/// until the vertices its holes left unused were dropped (one was a one-vertex limb).
#[test]
fn dirty_cats_repaired_keep_the_clean_cats_limbs() {
    let Some(m) = clean("cat_lowres.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    assert_eq!(reference.report.body.as_ref().unwrap().kind, BodyKind::Quadruped);
    let d = diag(&reference);
    let clean_tips = leaves(&reference);
    for (what, mesh) in [
        ("soup", dirty::soup(&m.positions, &m.triangles, 4)),
        ("cut", dirty::cut(&m.positions, &m.triangles, 40, 5)),
        ("holes", dirty::holes(&m.positions, &m.triangles, 0.05, 6)),
    ] {
        let s = skeleton(with(&m, mesh), contract::ProxyMode::Auto);
        assert!(s.contracted.proxy.is_none(), "{what}");
        let tips = leaves(&s);
        let (miss, extra) = (farthest(&clean_tips, &tips) / d, farthest(&tips, &clean_tips) / d);
        let body = s.report.body.as_ref().unwrap();
        eprintln!(
            "cat {what} (repaired): {:?}, {} joints, {} leaves, {miss:.3} / {extra:.3}, {} restarts",
            body.kind,
            s.joints.len(),
            tips.len(),
            s.report.collapse_restarts
        );
        assert_eq!(body.kind, BodyKind::Quadruped, "{what}");
        assert!(s.report.loops_cut.is_empty(), "{what}: {} loops cut", s.report.loops_cut.len());
        // Named facing the same way: the head where the clean cat's is, the tail's end
        // where its tail ends (the soup was once named facing its tail).
        for (from, tolerance) in [("Head", 0.05), ("Tail1", 0.05)] {
            let off = dist(reach(&s, from), reach(&reference, from)) / d;
            eprintln!("cat {what} (repaired): {from}'s reach {off:.3} off");
            assert!(off <= tolerance, "{what}: {from} reaches {off:.3} of the diagonal off");
        }
        assert_eq!(tips.len(), clean_tips.len(), "{what}");
        assert!(miss <= 0.03, "{what}: a clean leaf {miss:.3} of the diagonal from any");
        assert!(extra <= 0.03, "{what}: a leaf {extra:.3} of the diagonal from any");
    }
}

/// The cat with 5 % of its triangles punched out in small holes, ten seeds, as mesh-graph
/// repairs it: every copy is a quadruped with the clean cat's six limbs — four feet, the
/// tail and the head — each within 8 % of the diagonal of the clean one's (measured:
/// feet at most 1 %, the tail 2 %, the front paws 7 %), the head's end within 16 % (it
/// ends at the crown in four seeds, at the nose in the clean cat: 14 % apart). Before the
/// vertices the holes left unused were dropped, each became a part of its own, joined by
/// an edge and left where it was by the contraction: four seeds had 5, 7, 7 and 9 leaves.
#[test]
fn holed_cats_keep_the_clean_cats_six_limbs() {
    let Some(m) = clean("cat_lowres.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    let d = diag(&reference);
    let children = rig_ir::children_of(&reference.joints);
    let clean_leaves: Vec<&rig_ir::Joint> = reference
        .joints
        .iter()
        .zip(&children)
        .filter(|(_, c)| c.is_empty())
        .map(|(j, _)| j)
        .collect();
    assert_eq!(clean_leaves.len(), 6);
    for seed in 1..=10 {
        let s = skeleton(
            with(&m, dirty::holes(&m.positions, &m.triangles, 0.05, seed)),
            contract::ProxyMode::Auto,
        );
        let body = s.report.body.as_ref().unwrap();
        let tips = leaves(&s);
        eprintln!(
            "cat holes seed {seed}: {:?} fit {:.2}, {} leaves",
            body.kind,
            body.confidence,
            tips.len()
        );
        assert_eq!(body.kind, BodyKind::Quadruped, "seed {seed}");
        assert_eq!(tips.len(), 6, "seed {seed}: {} leaves", tips.len());
        assert!(
            s.report.loops_cut.is_empty(),
            "seed {seed}: {} loops cut",
            s.report.loops_cut.len()
        );
        for j in &clean_leaves {
            let off = tips.iter().map(|p| dist(*p, j.position)).fold(Real::INFINITY, Real::min) / d;
            let tolerance = if j.name == "HeadTop_End" { 0.16 } else { 0.08 };
            assert!(off <= tolerance, "seed {seed}: {}'s nearest leaf {off:.3} off", j.name);
        }
    }
}

/// smpl_man with 1, 5, 20 and 100 stray triangles (1 % of the diagonal across, anywhere
/// in its box: a scan's floating debris) is contracted as it is — the debris are small
/// pieces, which neither make it dirty nor pull on it, stop its medial balls, flip its
/// inside test or open it — and keeps the clean skeleton's 13 leaves, each within 3 % of
/// the diagonal of a clean one (measured 0–0.9 %); every debris vertex follows a body
/// joint. Before, one stray triangle in front of the chest pulled out the vertex it was
/// joined to, and the spike became a pair of extra leaves (made mirror images); 20 of them
/// were too many parts, 100 too long a boundary: both went through the proxy, which
/// melted its fingers (5 and 9 leaves).
#[test]
fn stray_triangles_leave_a_human_as_it_was() {
    let Some(m) = clean("smpl_man.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
    let d = diag(&reference);
    let clean_tips = leaves(&reference);
    let bbox = rig_geom::Aabb::of_points(&m.positions);
    for count in [1, 5, 20, 100] {
        let mut rng = dirty::Rng::new(count as u64);
        let (mut v, mut t) = (m.positions.clone(), m.triangles.clone());
        for _ in 0..count {
            let c: Vec3 =
                std::array::from_fn(|k| bbox.min[k] + rng.unit() * (bbox.max[k] - bbox.min[k]));
            let base = v.len() as u32;
            for _ in 0..3 {
                v.push(std::array::from_fn(|k| c[k] + 0.01 * d * (rng.unit() - 0.5)));
            }
            t.push([base, base + 1, base + 2]);
        }
        let s = skeleton(with(&m, (v, t)), contract::ProxyMode::Auto);
        assert!(
            s.contracted.proxy.is_none(),
            "{count} strays: {:?}",
            s.contracted.graph.report.dirty
        );
        assert_eq!(s.report.small_pieces.len(), count, "{count} strays");
        let body = s.report.body.as_ref().unwrap();
        assert_eq!(body.kind, BodyKind::Biped, "{count} strays");
        let tips = leaves(&s);
        let (miss, extra) = (farthest(&clean_tips, &tips) / d, farthest(&tips, &clean_tips) / d);
        eprintln!("smpl_man + {count} strays: {} leaves, {miss:.3} / {extra:.3}", tips.len());
        assert_eq!(tips.len(), clean_tips.len(), "{count} strays");
        assert!(miss <= 0.03 && extra <= 0.03, "{count} strays: {miss:.3} / {extra:.3}");
        let stray = m.positions.len() as u32..;
        for joint in &s.joints {
            let strays_only =
                !joint.vertices.is_empty() && joint.vertices.iter().all(|v| stray.contains(v));
            assert!(!strays_only, "{count} strays: {} stands for strays only", joint.name);
        }
    }
}

/// Faces wound against their neighbours — 5 % of them in patches of one to seven (three
/// sets, the triangles `dirty::holes` would remove), or every face whose first corner lies
/// on one side of the middle — are turned back by mesh-graph, so the cat and smpl_man give
/// the clean mesh's skeleton: the same joints at the same places. Before, a flipped
/// patch's normals sent its medial balls out of the surface: the cat lost two legs for
/// one set and its head's end moved 8–16 % of the diagonal for the others, smpl_man's
/// leaves up to 2 %.
#[test]
fn flipped_faces_give_the_clean_skeleton() {
    for name in ["cat_lowres.obj", "smpl_man.obj"] {
        let Some(m) = clean(name) else { return };
        let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
        let flip = |t: &[u32; 3]| [t[0], t[2], t[1]];
        let mut variants = Vec::new();
        for seed in 1..=3 {
            let (_, kept) = dirty::holes(&m.positions, &m.triangles, 0.05, seed);
            let kept: std::collections::HashSet<[u32; 3]> = kept.into_iter().collect();
            let t = m.triangles.iter().map(|t| if kept.contains(t) { *t } else { flip(t) });
            variants.push((format!("5 % flipped (seed {seed})"), t.collect::<Vec<_>>()));
        }
        let b = rig_geom::Aabb::of_points(&m.positions);
        let mid = 0.5 * (b.min[0] + b.max[0]);
        let half =
            m.triangles.iter().map(
                |t| {
                    if m.positions[t[0] as usize][0] > mid {
                        flip(t)
                    } else {
                        *t
                    }
                },
            );
        variants.push(("half flipped".to_string(), half.collect()));
        for (what, t) in variants {
            let s = skeleton(with(&m, (m.positions.clone(), t)), contract::ProxyMode::Auto);
            let flipped = s.contracted.graph.report.triangles_flipped;
            eprintln!("{name} {what}: {flipped} triangles flipped back, {} joints", s.joints.len());
            assert!(flipped > 0, "{name} {what}");
            assert_eq!(s.report.body, reference.report.body, "{name} {what}");
            assert_eq!(s.joints.len(), reference.joints.len(), "{name} {what}");
            for (a, b) in s.joints.iter().zip(&reference.joints) {
                assert_eq!((&a.name, a.position), (&b.name, b.position), "{name} {what}");
            }
        }
    }
}

/// The cat as a soup, cut into 40 pieces and with 5 % of its triangles in holes, forced
/// through the proxy (by default mesh-graph welds the first two back together and fills
/// the holes): each gives one tree without loops, every joint inside the proxy,
/// a skeleton of a cat's size (before cavities were filled the holes gave 274 joints) and
/// about as many limbs (leaf chains of 5 % of the diagonal or more) as the clean cat
/// through the proxy: at most one fewer, at most two more. (Not the same: the cat's
/// skeleton is sensitive to small changes of its surface — the cut gives 5 to 7 limbs
/// for different cuts, and where they end differs by up to 14 % of the diagonal;
/// docs/watertight.md.)
#[test]
fn dirty_cats_give_one_clean_tree() {
    let Some(m) = clean("cat_lowres.obj") else { return };
    let reference = skeleton(m.clone(), contract::ProxyMode::Watertight);
    let limbs = long_leaves(&reference, 0.05).len();
    for (what, mesh) in [
        ("soup", dirty::soup(&m.positions, &m.triangles, 4)),
        ("cut", dirty::cut(&m.positions, &m.triangles, 40, 5)),
        ("holes", dirty::holes(&m.positions, &m.triangles, 0.05, 6)),
    ] {
        let s = skeleton(with(&m, mesh), contract::ProxyMode::Watertight);
        assert!(on_watertight_proxy(&s), "{what}");
        assert!(s.report.loops_cut.is_empty(), "{what}");
        assert_eq!(joints_outside_proxy(&s), 0, "{what}");
        let n = s.joints.len();
        assert!((10..=40).contains(&n), "{what}: {n} joints");
        let mine = long_leaves(&s, 0.05).len();
        eprintln!("cat {what}: {n} joints, {mine} limbs (clean: {limbs})");
        assert!(mine + 1 >= limbs && mine <= limbs + 2, "{what}: {mine} limbs, clean {limbs}");
    }
}

/// Leaves whose chain (up to the nearest branching) is at least `fraction` of the
/// diagonal long: the limbs, not the spurs.
fn long_leaves(s: &Skeleton, fraction: Real) -> Vec<Vec3> {
    let children = rig_ir::children_of(&s.joints);
    let mut out = Vec::new();
    for (k, j) in s.joints.iter().enumerate() {
        if !children[k].is_empty() {
            continue;
        }
        let (mut length, mut x) = (0.0, k);
        while let Some(p) = s.joints[x].parent {
            length += dist(s.joints[x].position, s.joints[p as usize].position);
            x = p as usize;
            if children[x].len() > 1 || s.joints[x].parent.is_none() {
                break;
            }
        }
        if length >= fraction * diag(s) {
            out.push(j.position);
        }
    }
    out
}

/// Thin parts survive the proxy: hand_lowres and the WebXR hand forced through it are
/// hands, and each fingertip of the clean mesh's skeleton has its own leaf within 10 % of
/// the diagonal.
#[test]
fn hands_keep_five_fingers_through_the_proxy() {
    let xr = test_data::shared_data().map(|d| d.join("rigged/webxr_hand_left/left.glb"));
    let paths = [dev_mesh("hand_lowres.obj"), xr.filter(|p| p.exists())];
    if paths.iter().any(Option::is_none) {
        assert!(test_data::shared_data().is_none(), "a hand mesh is missing");
        return;
    }
    for path in paths.into_iter().flatten() {
        let m = mesh_io::load_path(&path, None).unwrap();
        let direct = skeleton(m.clone(), contract::ProxyMode::None);
        let s = skeleton(m, contract::ProxyMode::Watertight);
        assert!(on_watertight_proxy(&s));
        assert_eq!(s.report.body.as_ref().unwrap().kind, BodyKind::Hand, "{}", path.display());
        let tips = leaves(&direct);
        assert_eq!(tips.len(), 5, "{}: the clean hand", path.display());
        let mine = leaves(&s);
        let mut used = vec![false; mine.len()];
        for tip in &tips {
            let (k, off) = mine
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, p)| (k, dist(*tip, *p) / diag(&s)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(off <= 0.10, "{}: a fingertip's nearest leaf is {off:.3} off", path.display());
            used[k] = true;
        }
        // The same hand, side and digits: each named tip near the clean hand's tip of
        // that name.
        assert_eq!(s.joints[0].name, direct.joints[0].name, "{}", path.display());
        let side = s.joints[0].name.trim_end_matches("Hand");
        for digit in ["Thumb", "Index", "Middle", "Ring", "Pinky"] {
            let name = format!("{side}Hand{digit}4");
            let at = |sk: &Skeleton| {
                sk.joints
                    .iter()
                    .find(|j| j.name == name)
                    .map(|j| j.position)
                    .unwrap_or_else(|| panic!("{}: no {name}", path.display()))
            };
            let off = dist(at(&s), at(&direct)) / diag(&s);
            assert!(off <= 0.10, "{}: {name} {off:.3} off the clean hand's", path.display());
        }
    }
}

/// wuson's 51 parts (tuft strands, horns, a separate belly piece) become one solid: a
/// quadruped with four named legs, one tree, every joint inside the proxy and inside (or
/// on) wuson's own parts, every generic end joint standing for some of the user's
/// vertices. The flat alligator cut-out is inflated into a pillow: both its legs get a
/// chain of their own (before: no legs), reaching the bottom fifth of its height, and
/// every joint lies on the cut-out. simpleskin's flat strip has
/// a convex outline and is contracted as it is.
#[test]
fn wuson_is_one_animal_and_the_alligator_gets_its_legs() {
    let (Some(w), Some(a)) = (clean("wuson.obj"), clean("alligator.obj")) else { return };
    let s = skeleton(w.clone(), contract::ProxyMode::Auto);
    assert!(on_watertight_proxy(&s));
    assert_eq!(s.report.body.as_ref().unwrap().kind, BodyKind::Quadruped);
    for leg in ["LeftUpLeg", "RightUpLeg", "LeftArm", "RightArm"] {
        assert!(joint(&s, leg).is_some(), "wuson: no {leg}");
    }
    assert!(s.report.loops_cut.is_empty());
    assert_eq!(joints_outside_proxy(&s), 0);
    // And inside wuson's own parts by their winding number, or on their surface (within
    // 0.5 % of the diagonal of a triangle): the scorer's ray parity calls Tail2 outside,
    // where three overlapping parts give a winding number of 3.3. (With the weld off, a
    // spur under the chest ends on the belly's surface: winding number 0.49, 1e-5 of the
    // diagonal from it.)
    let winding = rig_geom::WindingNumber::new(&w.positions, &w.triangles);
    let mut stack = Vec::new();
    for j in &s.joints {
        let n = winding.at(j.position, &mut stack);
        let off = w
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| w.positions[v as usize]);
                dist(j.position, rig_geom::closest_on_triangle(j.position, a, b, c))
            })
            .fold(Real::INFINITY, Real::min)
            / diag(&s);
        assert!(
            n >= 0.5 || off <= 0.005,
            "wuson: {} outside its parts (winding number {n:.2}, {off:.4} from the surface)",
            j.name
        );
    }
    // No generic end joint stands for (almost) none of the user's vertices: the proxy's
    // skeleton had four spokes from the hips and a chain under the belly holding 0 or 1 of
    // wuson's 2,110 vertices; they merge into their parents, and the regions, the vertices'
    // joints and the mirror pairs stay consistent.
    let children = rig_ir::children_of(&s.joints);
    for (k, j) in s.joints.iter().enumerate() {
        if children[k].is_empty() && j.name.starts_with("joint_") {
            assert!(j.vertices.len() >= 3, "wuson: {} holds {} vertices", j.name, j.vertices.len());
        }
    }
    assert!(s.report.empty_ends_merged >= 4, "{}", s.report.empty_ends_merged);
    for (v, &j) in s.joint_of_vertex.iter().enumerate() {
        assert!(s.joints[j as usize].vertices.binary_search(&(v as u32)).is_ok(), "vertex {v}");
    }
    let unsided =
        |n: &str| n.replace("Left", "").replace("Right", "").replace("_L", "").replace("_R", "");
    for &[a, b] in &s.report.mirror_pairs {
        let (a, b) = (&s.joints[a as usize].name, &s.joints[b as usize].name);
        assert!(a != b && unsided(a) == unsided(b), "mirror pair {a}, {b}");
    }

    let bbox = rig_geom::Aabb::of_points(&a.positions);
    let s = skeleton(a.clone(), contract::ProxyMode::Auto);
    assert!(on_watertight_proxy(&s), "the alligator is inflated");
    // A flat cut-out holds nothing (the scorer calls every joint outside): every joint
    // lies in its plane (z = 0) and on one of its triangles.
    let on_a_triangle = |p: Vec3| {
        a.triangles.iter().any(|t| {
            let [u, v, w] = t.map(|i| a.positions[i as usize]);
            let side =
                |a: Vec3, b: Vec3| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
            let (x, y, z) = (side(u, v), side(v, w), side(w, u));
            (x >= 0.0 && y >= 0.0 && z >= 0.0) || (x <= 0.0 && y <= 0.0 && z <= 0.0)
        })
    };
    for j in &s.joints {
        assert!(
            j.position[2].abs() <= 1e-9 * bbox.diagonal(),
            "alligator: {} off the plane",
            j.name
        );
        assert!(on_a_triangle(j.position), "alligator: {} outside the outline", j.name);
    }
    let low = bbox.min[1] + 0.2 * (bbox.max[1] - bbox.min[1]);
    let children = rig_ir::children_of(&s.joints);
    let feet: Vec<usize> = (0..s.joints.len())
        .filter(|&k| children[k].is_empty() && s.joints[k].position[1] <= low)
        .collect();
    assert!(feet.len() >= 2, "alligator: {} feet", feet.len());
    for &f in &feet {
        // A chain: the foot's parent is not the branching it hangs from.
        let p = s.joints[f].parent.unwrap() as usize;
        assert!(children[p].len() == 1, "alligator: a foot straight off the body");
    }
    assert!(feet.windows(2).all(|w| {
        (s.joints[w[0]].position[0] - s.joints[w[1]].position[0]).abs()
            > 0.1 * (bbox.max[0] - bbox.min[0])
    }));

    let Some(strip) = test_data::shared_data()
        .map(|d| d.join("rigged/simpleskin/simpleskin_bind.obj"))
        .filter(|p| p.exists())
    else {
        return;
    };
    let s = skeleton(mesh_io::load_path(&strip, None).unwrap(), contract::ProxyMode::Auto);
    assert!(s.contracted.proxy.is_none(), "simpleskin is a convex strip");
}

/// A 30,000-gon (a wavy disc) and 20,000 loose random triangles rig without an abort or a
/// huge allocation: the polygon is cut as a strip (no vertex of more than six edges; a fan
/// gave one vertex 30,000 and `contract` asked for 4 GB), too costly to fill, so it is
/// contracted as it is; the soup's loose triangles join their nearest joint instead of
/// each getting one. (The disc's skeleton is poor: its strip of slivers collapses into a
/// zig-zag of thousands of joints; a flat polygon needs remeshing, docs/limitations.md.)
#[test]
fn a_huge_polygon_and_a_random_soup_rig_in_a_few_joints() {
    let n = 30_000;
    let mut obj = String::new();
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let r = 1.0 + 0.1 * (7.0 * a).sin();
        obj += &format!("v {} {} {}\n", r * a.cos(), r * a.sin(), 0.05 * (3.0 * a).sin());
    }
    obj += "f";
    for k in 1..=n {
        obj += &format!(" {k}");
    }
    obj += "\n";
    let m = mesh_io::load_bytes(obj.as_bytes(), "ngon", Some(mesh_io::Format::Obj), None).unwrap();
    let s = skeleton(m, contract::ProxyMode::Auto);
    assert!(s.contracted.proxy.is_none());
    let g = &s.contracted.graph;
    let degree = mesh_graph::degrees(g);
    assert!(degree.iter().all(|&d| d <= 6), "a hub of {:?} edges", degree.iter().max());
    rig_ir::Validate::validate(&s).unwrap();

    let mut rng = dirty::Rng::new(9);
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for t in 0..20_000u32 {
        let c = [rng.unit(), rng.unit(), rng.unit()];
        for _ in 0..3 {
            positions.push(c.map(|x| x + 0.04 * (rng.unit() - 0.5)));
        }
        triangles.push([3 * t, 3 * t + 1, 3 * t + 2]);
    }
    let m = SourceMesh { name: "soup".into(), positions, triangles, ..Default::default() };
    let s = skeleton(m, contract::ProxyMode::Auto);
    assert!(s.joints.len() <= 40, "{} joints", s.joints.len());
}

/// The armadillo stands on +y (a biped after restarts of its collapse; its first
/// skeleton fits nothing, its hands reaching below its knees). With 5 % of its triangles
/// punched out (filled again by mesh-graph now; before, contracted through the watertight
/// proxy) its skeleton once fitted an upside-down biped (up −y, fit 0.53) or one lying on
/// its back (−z, 0.91, seed 9): a mesh is not taken to be modelled upside down or on its
/// side unless the body fits fully that way. Every variant is a biped standing on +y
/// (measured: fit 0.70–1.00; while the vertices its holes left unused were kept as
/// one-vertex parts, five were unnamed).
#[test]
fn a_holed_armadillo_is_a_biped_standing_on_y() {
    let Some(m) = clean("armadillo_29k.obj") else { return };
    for seed in 1..=9 {
        let s = skeleton(
            with(&m, dirty::holes(&m.positions, &m.triangles, 0.05, seed)),
            contract::ProxyMode::Auto,
        );
        let body = s.report.body.as_ref().unwrap();
        eprintln!(
            "armadillo holes seed {seed}: {:?} fit {:.2} up {:?}",
            body.kind, body.confidence, body.up
        );
        assert_eq!(body.kind, BodyKind::Biped, "seed {seed}");
        assert!(body.up[1] > 0.99, "seed {seed}: up {:?} (fit {:.2})", body.up, body.confidence);
    }
}

/// Asserts that the soups (two seeds), the cuts into 40 pieces (two seeds) and the copy
/// sampled 4× finer of each of `meshes` (dev mesh names) fit the same `kind` as the clean
/// mesh, facing its way within 30°.
fn variants_face_the_clean_way(meshes: &[&str], kind: BodyKind) {
    let Some(meshes) = meshes.iter().map(|n| clean(n)).collect::<Option<Vec<_>>>() else {
        return;
    };
    for m in meshes {
        let name = m.name.clone();
        let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
        let body = reference.report.body.clone().unwrap();
        assert_eq!(body.kind, kind, "{name}");
        let (v, t) = (&m.positions, &m.triangles);
        for (what, mesh) in [
            ("soup (seed 4)", dirty::soup(v, t, 4)),
            ("cut (seed 4)", dirty::cut(v, t, 40, 4)),
            ("soup (seed 7)", dirty::soup(v, t, 7)),
            ("cut (seed 7)", dirty::cut(v, t, 40, 7)),
            ("sampled 4x finer", dirty::subdivide(v, t)),
        ] {
            let s = skeleton(with(&m, mesh), contract::ProxyMode::Auto);
            let b = s.report.body.as_ref().unwrap();
            let facing = rig_geom::dot(b.forward, body.forward);
            eprintln!("{name} {what}: {:?}, facing {facing:.3}", b.kind);
            assert_eq!(b.kind, kind, "{name} {what}");
            assert!(facing >= 30f64.to_radians().cos(), "{name} {what}: facing {facing:.3}");
        }
    }
}

/// Dirty and resampled copies of the dev quadrupeds — as a triangle soup and cut into
/// 40 pieces, which mesh-graph welds back together (the same surface but for moves of
/// 1e-6) or the watertight proxy rigs (wuson), and with every triangle split into four —
/// are quadrupeds facing the way the clean mesh's skeleton faces: the head told from the
/// tail on each. (The cat as a repaired soup and wuson cut with seed 4 were named facing
/// their tails while the head was told by the thickest joint of all the branches at each
/// end; spot sampled 4× finer was a biped standing on its front legs, its rear half for
/// a tail, until a biped's tail had to weigh less than its legs. Not asserted here: where
/// the hips are, which the collapse decides — wuson's soup puts them 24 % of the
/// diagonal from the clean's; holed copies, which may lose limbs: docs/limitations.md.
/// The camel is left out: its hind legs touch, and its soup fits a hand.)
#[test]
fn dirty_quadrupeds_face_the_clean_way() {
    let quadrupeds = ["horse_v1987.off", "spot_triangulated.obj", "wuson.obj", "cat_lowres.obj"];
    variants_face_the_clean_way(&quadrupeds, BodyKind::Quadruped);
}

/// The same for bipeds: the cartoon elephant (stumpy feet, a trunk), the knight, the
/// penguin, smpl_man and smplx. (The elephant's soups and its 4× copy were named facing
/// backwards while the facing was told by the last bones of its feet, which the collapse
/// points either way: it is now told by the mesh — the soles reaching beyond the shins,
/// else the head's vertices beyond the chest. smplx sampled 4× finer ends each foot in
/// several toe leaves: more than four ground leaves fitted no biped, and it was named a
/// quadruped lying on its belly until the toes of one foot counted as one foot.)
#[test]
fn dirty_bipeds_face_the_clean_way() {
    let bipeds = [
        "elephant.obj",
        "decimated_knight.off",
        "penguin.obj",
        "smpl_man.obj",
        "smplx_neutral.obj",
    ];
    variants_face_the_clean_way(&bipeds, BodyKind::Biped);
}

/// A hand sampled 4× finer is still a hand: hand_lowres so lost a finger's chain in its
/// first collapse (`other`), and a hand ranked with no body among the restarts, which
/// kept none of them; now a restart that fits a hand is kept when none fits a body. Each
/// of its five fingertips (`…4`) lies within 5 % of the diagonal of the clean hand's.
#[test]
fn a_hand_sampled_finer_is_still_a_hand() {
    for name in ["hand_lowres.obj", "webxr_hand_left_bind.obj"] {
        let Some(m) = clean(name) else { return };
        let reference = skeleton(m.clone(), contract::ProxyMode::Auto);
        let d = diag(&reference);
        let s = skeleton(
            with(&m, dirty::subdivide(&m.positions, &m.triangles)),
            contract::ProxyMode::Auto,
        );
        let b = s.report.body.as_ref().unwrap();
        eprintln!("{name} 4x: {:?}, {} restarts", b.kind, s.report.collapse_restarts);
        assert_eq!(b.kind, BodyKind::Hand, "{name}");
        let tips: Vec<&rig_ir::Joint> =
            reference.joints.iter().filter(|j| j.name.ends_with('4')).collect();
        assert_eq!(tips.len(), 5, "{name}: the clean hand's fingertips");
        for tip in tips {
            let mine = joint(&s, &tip.name).unwrap_or_else(|| panic!("{name}: no {}", tip.name));
            let off = dist(mine.position, tip.position) / d;
            eprintln!("{name} 4x: {} {off:.3} off", tip.name);
            assert!(off <= 0.05, "{name}: {} {off:.3} of the diagonal off", tip.name);
        }
    }
}
