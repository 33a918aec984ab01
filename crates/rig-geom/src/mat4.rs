//! Row-major 4×4 affine matrices (COLLADA node transforms, glTF nodes).

use crate::{rotation_matrix, Real, Vec3};

pub type Mat4 = [[Real; 4]; 4];

pub const MAT4_IDENTITY: Mat4 =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// `a × b`.
pub fn mat4_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

pub fn mat4_translation(t: Vec3) -> Mat4 {
    let mut m = MAT4_IDENTITY;
    for i in 0..3 {
        m[i][3] = t[i];
    }
    m
}

pub fn mat4_scaling(s: Vec3) -> Mat4 {
    let mut m = MAT4_IDENTITY;
    for i in 0..3 {
        m[i][i] = s[i];
    }
    m
}

/// Rotation by `radians` about the unit vector `axis` (see [`rotation_matrix`]).
pub fn mat4_rotation(axis: Vec3, radians: Real) -> Mat4 {
    let r = rotation_matrix(axis, radians);
    let mut m = MAT4_IDENTITY;
    for i in 0..3 {
        m[i][..3].copy_from_slice(&r[i]);
    }
    m
}

/// The affine matrix with rotation (or any 3×3 part) `r` and translation `t`.
pub fn mat4_from(r: [[Real; 3]; 3], t: Vec3) -> Mat4 {
    let mut m = MAT4_IDENTITY;
    for i in 0..3 {
        m[i][..3].copy_from_slice(&r[i]);
        m[i][3] = t[i];
    }
    m
}

/// The inverse of a rigid transform (rotation `R`, translation `t`): `Rᵀ`, `−Rᵀ t`.
pub fn mat4_rigid_inverse(m: &Mat4) -> Mat4 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = m[j][i];
        }
    }
    let t = [m[0][3], m[1][3], m[2][3]];
    let rt: Vec3 = std::array::from_fn(|i| -(r[i][0] * t[0] + r[i][1] * t[1] + r[i][2] * t[2]));
    mat4_from(r, rt)
}

/// `m` applied to the point `p`.
pub fn mat4_apply(m: &Mat4, p: Vec3) -> Vec3 {
    std::array::from_fn(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn translate_after_rotate_moves_the_rotated_point() {
        let m = mat4_mul(
            &mat4_translation([1.0, 0.0, 0.0]),
            &mat4_rotation([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2),
        );
        // (1, 0, 0) rotated 90° about z is (0, 1, 0); then +x.
        let p = mat4_apply(&m, [1.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12 && p[2].abs() < 1e-12);
        assert_eq!(mat4_mul(&MAT4_IDENTITY, &mat4_scaling([2.0; 3]))[1][1], 2.0);
        // A rigid transform times its inverse is the identity.
        let inv = mat4_rigid_inverse(&m);
        let id = mat4_mul(&m, &inv);
        for i in 0..4 {
            for j in 0..4 {
                assert!((id[i][j] - MAT4_IDENTITY[i][j]).abs() < 1e-12);
            }
        }
    }
}
