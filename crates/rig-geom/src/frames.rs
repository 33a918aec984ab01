//! Joint bind frames shared by the writers (COLLADA, glTF): which way is up, each joint's
//! frame along its bone, and rotations as quaternions.

use crate::{bone_frames, cross, mat4_from, norm, scale, Mat4, Real, Vec3};

/// A mesh's up axis as the user states it (the data is never rotated by saying so).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpAxis {
    X,
    Y,
    Z,
}

impl UpAxis {
    /// 0 → x, 1 → y, 2 → z.
    pub fn from_index(i: u8) -> Option<UpAxis> {
        match i {
            0 => Some(UpAxis::X),
            1 => Some(UpAxis::Y),
            2 => Some(UpAxis::Z),
            _ => None,
        }
    }

    pub fn vector(self) -> Vec3 {
        match self {
            UpAxis::X => [1.0, 0.0, 0.0],
            UpAxis::Y => [0.0, 1.0, 0.0],
            UpAxis::Z => [0.0, 0.0, 1.0],
        }
    }

    /// The rotation (row-major) taking this axis to +y, right-handed: z up turns
    /// `(x, y, z)` into `(x, z, −y)`, x up into `(−y, x, z)`.
    pub fn to_y_up(self) -> [[Real; 3]; 3] {
        match self {
            UpAxis::X => [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            UpAxis::Y => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            UpAxis::Z => [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]],
        }
    }
}

/// Every joint's bind frame in the user's coordinates (rotation from [`bone_frames`],
/// translation = the joint's position): local +y along the bone, the roll from `up` — and,
/// for bones along `up`, from the forward direction: `mirror_normal × up` where the
/// skeleton was made mirror-symmetric, else glTF's +z as seen from the model's own axes
/// (+z for y or x up, −y for z up: the axis [`UpAxis::to_y_up`] turns onto +z), so the
/// same model gets the same frames whichever way up its file is.
pub fn bind_frames(
    positions: &[Vec3],
    parents: &[Option<u32>],
    up: Vec3,
    mirror_normal: Option<Vec3>,
) -> Vec<Mat4> {
    let fallback = if up[2].abs() > 0.5 { [0.0, -up[2].signum(), 0.0] } else { [0.0, 0.0, 1.0] };
    let forward = mirror_normal
        .map(|n| cross(n, up))
        .filter(|f| norm(*f) > 1e-6)
        .map_or(fallback, |f| scale(f, 1.0 / norm(f)));
    bone_frames(positions, parents, up, forward)
        .into_iter()
        .zip(positions)
        .map(|(r, &p)| mat4_from(r, p))
        .collect()
}

/// Each rigid frame relative to its parent's (a root's as it is): the joints' local
/// transforms in a scene whose default pose is `world`.
pub fn local_frames(world: &[Mat4], parents: &[Option<u32>]) -> Vec<Mat4> {
    world
        .iter()
        .zip(parents)
        .map(|(m, p)| match p {
            Some(p) => crate::mat4_mul(&crate::mat4_rigid_inverse(&world[*p as usize]), m),
            None => *m,
        })
        .collect()
}

/// The unit quaternion `[x, y, z, w]` (w ≥ 0) of a rotation matrix (row-major), by
/// Shepperd's method: the largest of the four candidates, so no precision is lost near
/// half turns.
pub fn quaternion_of(r: &[[Real; 3]; 3]) -> [Real; 4] {
    let t = r[0][0] + r[1][1] + r[2][2];
    let q = if t > r[0][0].max(r[1][1]).max(r[2][2]) {
        let s = (1.0 + t).sqrt() * 2.0;
        [(r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s, 0.25 * s]
    } else if r[0][0] >= r[1][1] && r[0][0] >= r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [0.25 * s, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s, (r[2][1] - r[1][2]) / s]
    } else if r[1][1] >= r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [(r[0][1] + r[1][0]) / s, 0.25 * s, (r[1][2] + r[2][1]) / s, (r[0][2] - r[2][0]) / s]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [(r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, 0.25 * s, (r[1][0] - r[0][1]) / s]
    };
    let n = q.iter().map(|x| x * x).sum::<Real>().sqrt();
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    q.map(|x| sign * x / n)
}

/// The rotation matrix (row-major) of a unit quaternion `[x, y, z, w]`.
pub fn rotation_of_quaternion(q: [Real; 4]) -> [[Real; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation_matrix;

    #[test]
    fn quaternions_round_trip_rotations_including_half_turns() {
        let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.48, 0.6, 0.64]];
        for axis in axes {
            for deg in [0.0, 1e-4, 30.0, 90.0, 179.9, 180.0, 270.0] {
                let r = rotation_matrix(axis, (deg as Real).to_radians());
                let q = quaternion_of(&r);
                assert!(q[3] >= 0.0);
                let back = rotation_of_quaternion(q);
                for i in 0..3 {
                    for j in 0..3 {
                        assert!((back[i][j] - r[i][j]).abs() < 1e-12, "{axis:?} {deg}");
                    }
                }
            }
        }
    }

    #[test]
    fn every_up_axis_turns_onto_y_by_a_proper_rotation() {
        for up in [UpAxis::X, UpAxis::Y, UpAxis::Z] {
            let r = up.to_y_up();
            let v = up.vector();
            let turned: Vec3 = std::array::from_fn(|i| (0..3).map(|j| r[i][j] * v[j]).sum());
            assert_eq!(turned, [0.0, 1.0, 0.0]);
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            assert_eq!(det, 1.0);
        }
    }
}
