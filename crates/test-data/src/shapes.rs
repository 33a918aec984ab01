//! Small closed meshes written out in full, for unit tests.

type Vec3 = [f64; 3];

/// An outward-oriented octahedron of radius 1 about the origin: vertices ±x, ±y, ±z in
/// that order.
pub fn octahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let v = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let t = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (v, t)
}
