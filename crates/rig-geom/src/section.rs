//! Plane sections of a triangle mesh: where a trunk's middle is, where a hand narrows to
//! its wrist.
//!
//! A plane cuts a closed mesh in closed loops (polygons). The loop around a point is found
//! by walking from triangle to triangle over the edges the plane crosses; its area
//! centroid is the middle of the body there — what a spine joint's place is to an animator,
//! where a region's vertex centroid leans to whichever side the region covers.

use crate::{cross, dot, norm, scale, sub, FastMap, Real, Vec3};

/// A closed loop of a plane's cut through a mesh: its area centroid and its area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    pub centre: Vec3,
    pub area: Real,
}

/// The section through `point` normal to `normal`: the area centroid and area of the
/// smallest closed loop of the cut that encloses `point` (loops inside it — teeth, eyes —
/// are not subtracted). `None` when no closed loop encloses the point (it is outside, or
/// the loop around it runs over a boundary or a non-manifold edge), when that loop has no
/// area, or when its centroid falls outside it (a crescent).
pub fn section(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    point: Vec3,
    normal: Vec3,
) -> Option<Section> {
    let len = norm(normal);
    if !(len > 0.0) || !len.is_finite() {
        return None;
    }
    let n = scale(normal, 1.0 / len);
    // A vertex exactly on the plane counts as above it: every triangle then crosses the
    // plane at two edges or none.
    let above: Vec<bool> = positions.iter().map(|&p| dot(sub(p, point), n) >= 0.0).collect();
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // The crossing triangles' two crossed edges, and the triangles on each crossed edge.
    let mut crossing: Vec<[(u32, u32); 2]> = Vec::new();
    let mut on_edge: FastMap<(u32, u32), [u32; 3]> = FastMap::default();
    for t in triangles {
        let s = t.map(|v| above[v as usize]);
        if s[0] == s[1] && s[1] == s[2] {
            continue;
        }
        let mut edges = [(0, 0); 2];
        let mut k = 0;
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            if s[i] != s[(i + 1) % 3] {
                edges[k] = key(a, b);
                k += 1;
            }
        }
        let id = crossing.len() as u32;
        crossing.push(edges);
        for e in edges {
            // [count, first, second]: a third triangle marks the edge non-manifold.
            let slot = on_edge.entry(e).or_insert([0, u32::MAX, u32::MAX]);
            if slot[0] < 2 {
                slot[1 + slot[0] as usize] = id;
            }
            slot[0] += 1;
        }
    }
    // In-plane coordinates about `point`.
    let u = unit_across(n);
    let w = cross(n, u);
    let at = |(a, b): (u32, u32)| {
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        let (da, db) = (dot(sub(pa, point), n), dot(sub(pb, point), n));
        let t = da / (da - db);
        let q = sub(crate::add(pa, scale(sub(pb, pa), t)), point);
        [dot(q, u), dot(q, w)]
    };
    let mut seen = vec![false; crossing.len()];
    let mut best: Option<(Real, [Real; 2])> = None;
    let mut ring: Vec<[Real; 2]> = Vec::new();
    for start in 0..crossing.len() {
        if seen[start] {
            continue;
        }
        ring.clear();
        let mut closed = true;
        let (mut cur, mut entry) = (start, crossing[start][0]);
        loop {
            seen[cur] = true;
            let [e0, e1] = crossing[cur];
            let exit = if e0 == entry { e1 } else { e0 };
            ring.push(at(exit));
            let slot = on_edge[&exit];
            if slot[0] != 2 {
                closed = false;
                break;
            }
            let next = if slot[1] as usize == cur { slot[2] } else { slot[1] } as usize;
            if next == start {
                break;
            }
            if seen[next] {
                closed = false;
                break;
            }
            (cur, entry) = (next, exit);
        }
        if !closed || ring.len() < 3 || !encloses(&ring, [0.0, 0.0]) {
            continue;
        }
        let Some((area, c)) = area_centroid(&ring) else { continue };
        if best.is_none_or(|b| area < b.0) {
            best = Some((area, c));
        }
    }
    let (area, c) = best?;
    Some(Section { centre: crate::add(point, crate::add(scale(u, c[0]), scale(w, c[1]))), area })
}

/// A unit vector normal to `n` (unit).
fn unit_across(n: Vec3) -> Vec3 {
    let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let c = cross(n, a);
    scale(c, 1.0 / norm(c))
}

/// Whether `p` is inside the polygon (crossing number).
fn encloses(ring: &[[Real; 2]], p: [Real; 2]) -> bool {
    let mut inside = false;
    let mut j = ring.len() - 1;
    for i in 0..ring.len() {
        let (a, b) = (ring[i], ring[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// The polygon's unsigned area and area centroid; `None` for no area or a centroid
/// outside the polygon.
fn area_centroid(ring: &[[Real; 2]]) -> Option<(Real, [Real; 2])> {
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..ring.len() {
        let (p, q) = (ring[i], ring[(i + 1) % ring.len()]);
        let c = p[0] * q[1] - q[0] * p[1];
        a2 += c;
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    if !(a2.abs() > 1e-300) {
        return None;
    }
    let c = [cx / (3.0 * a2), cy / (3.0 * a2)];
    (c[0].is_finite() && c[1].is_finite() && encloses(ring, c)).then_some((0.5 * a2.abs(), c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section_centre(v: &[Vec3], t: &[[u32; 3]], p: Vec3, n: Vec3) -> Option<Vec3> {
        section(v, t, p, n).map(|s| s.centre)
    }

    /// A closed box `[0, sx] × [0, sy] × [0, sz]`, split in `k` slabs along x so that a
    /// plane normal to x crosses many triangles.
    fn slab_box(k: usize, size: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut v = Vec::new();
        for i in 0..=k {
            let x = size[0] * i as Real / k as Real;
            for (y, z) in [(0.0, 0.0), (size[1], 0.0), (size[1], size[2]), (0.0, size[2])] {
                v.push([x, y, z]);
            }
        }
        let mut t = Vec::new();
        for i in 0..k as u32 {
            let (a, b) = (4 * i, 4 * (i + 1));
            for s in 0..4 {
                let (p, q) = (a + s, a + (s + 1) % 4);
                let (r, o) = (b + (s + 1) % 4, b + s);
                t.push([p, q, r]);
                t.push([p, r, o]);
            }
        }
        let last = 4 * k as u32;
        t.push([0, 2, 1]);
        t.push([0, 3, 2]);
        t.push([last, last + 1, last + 2]);
        t.push([last, last + 2, last + 3]);
        (v, t)
    }

    #[test]
    fn a_box_section_is_centred_on_its_axis() {
        let (v, t) = slab_box(7, [3.0, 2.0, 1.0]);
        let c = section_centre(&v, &t, [1.3, 0.2, 0.9], [1.0, 0.0, 0.0]).unwrap();
        assert!((c[0] - 1.3).abs() < 1e-12 && (c[1] - 1.0).abs() < 1e-9, "{c:?}");
        assert!((c[2] - 0.5).abs() < 1e-9, "{c:?}");
        let area = section(&v, &t, [1.3, 0.2, 0.9], [1.0, 0.0, 0.0]).unwrap().area;
        assert!((area - 2.0).abs() < 1e-9, "{area}");
        // A slanted plane: still the middle of the box's cross-section.
        let c = section_centre(&v, &t, [1.5, 1.7, 0.1], [1.0, 0.0, 0.2]).unwrap();
        assert!((c[1] - 1.0).abs() < 1e-9, "{c:?}");
        // Outside the box, and past its end: nothing.
        assert!(section_centre(&v, &t, [1.3, 2.5, 0.5], [1.0, 0.0, 0.0]).is_none());
        assert!(section_centre(&v, &t, [3.5, 1.0, 0.5], [1.0, 0.0, 0.0]).is_none());
    }

    #[test]
    fn of_two_loops_the_one_around_the_point_counts() {
        let (mut v, mut t) = slab_box(4, [2.0, 1.0, 1.0]);
        let (v2, t2) = slab_box(3, [2.0, 1.0, 1.0]);
        let off = v.len() as u32;
        v.extend(v2.iter().map(|p| [p[0], p[1] + 5.0, p[2]]));
        t.extend(t2.iter().map(|tr| tr.map(|i| i + off)));
        let c = section_centre(&v, &t, [0.7, 5.9, 0.1], [1.0, 0.0, 0.0]).unwrap();
        assert!((c[1] - 5.5).abs() < 1e-9 && (c[2] - 0.5).abs() < 1e-9, "{c:?}");
        let c = section_centre(&v, &t, [0.7, 0.1, 0.1], [1.0, 0.0, 0.0]).unwrap();
        assert!((c[1] - 0.5).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn an_open_tube_gives_no_section_through_its_cut() {
        let (v, mut t) = slab_box(5, [2.0, 1.0, 1.0]);
        // Remove one side's two triangles in the third slab: the loop there is open.
        t.remove(2 * 4 * 2);
        t.remove(2 * 4 * 2);
        assert!(section_centre(&v, &t, [1.0, 0.5, 0.5], [1.0, 0.0, 0.0]).is_none());
        assert!(section_centre(&v, &t, [0.2, 0.5, 0.5], [1.0, 0.0, 0.0]).is_some());
    }
}
