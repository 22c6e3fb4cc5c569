//! Euler-parameter kinematics of a body frame (TR05 §2.1, eqs. 1–8;
//! Shabana, *Dynamics of Multibody Systems*, ch. 2; Nikravesh).
//!
//! Euler parameters `θ = [e₀, e₁, e₂, e₃] = [e₀, e]` with `θᵀθ = 1`. With
//! `E = [−e, ẽ + e₀I]` and `Ē = [−e, −ẽ + e₀I]` (3 × 4):
//!
//! * rotation matrix `A = E Ēᵀ = (e₀² − eᵀe) I + 2 e eᵀ + 2 e₀ ẽ`
//!   (the quadratic form, exact orthogonal when `θᵀθ = 1`),
//! * angular velocity in global axes `ω = G θ̇`, `G = 2E`,
//! * angular velocity in body axes `ω̄ = Ḡ θ̇`, `Ḡ = 2Ē`,
//! * `Ḡ θ = 0`, `Ḡ Ḡᵀ = 4I` and `Ḡ̇ θ̇ = 0` for unit `θ`, so
//!   `θ̇ = ¼ Ḡᵀ ω̄` is the velocity with `θᵀθ̇ = 0` that produces `ω̄`.
//!
//! The point velocity of eq. (8), `ṙ = Ṙ − A ũ Ḡ θ̇ + A S q̇_f`, uses
//! `Ȧ ū = A (ω̄ × ū) = −A ũ Ḡ θ̇`.

use nalgebra::{Matrix3, Matrix3x4, Vector3, Vector4};

/// 3-vector.
pub type V3 = Vector3<f64>;
/// 3 × 3 matrix.
pub type M3 = Matrix3<f64>;
/// Euler parameters `[e₀, e₁, e₂, e₃]`.
pub type Quat = Vector4<f64>;
/// 3 × 4 matrix (`G`, `Ḡ`).
pub type M34 = Matrix3x4<f64>;

/// Skew-symmetric matrix `ṽ` with `ṽ w = v × w`.
#[inline]
pub fn skew(v: &V3) -> M3 {
    M3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation matrix `A(θ) = E Ēᵀ` (columns: body axes in global coordinates).
#[inline]
pub fn rotation(p: &Quat) -> M3 {
    let (e0, e1, e2, e3) = (p[0], p[1], p[2], p[3]);
    let d = e0 * e0 - e1 * e1 - e2 * e2 - e3 * e3;
    M3::new(
        d + 2.0 * e1 * e1,
        2.0 * (e1 * e2 - e0 * e3),
        2.0 * (e1 * e3 + e0 * e2),
        2.0 * (e1 * e2 + e0 * e3),
        d + 2.0 * e2 * e2,
        2.0 * (e2 * e3 - e0 * e1),
        2.0 * (e1 * e3 - e0 * e2),
        2.0 * (e2 * e3 + e0 * e1),
        d + 2.0 * e3 * e3,
    )
}

/// `Ḡ = 2Ē = 2[−e, −ẽ + e₀I]`: body-axes angular velocity `ω̄ = Ḡ θ̇`.
#[inline]
pub fn g_bar(p: &Quat) -> M34 {
    let (e0, e1, e2, e3) = (p[0], p[1], p[2], p[3]);
    2.0 * M34::new(-e1, e0, e3, -e2, -e2, -e3, e0, e1, -e3, e2, -e1, e0)
}

/// `G = 2E = 2[−e, ẽ + e₀I]`: global angular velocity `ω = G θ̇`.
#[inline]
pub fn g_global(p: &Quat) -> M34 {
    let (e0, e1, e2, e3) = (p[0], p[1], p[2], p[3]);
    2.0 * M34::new(-e1, e0, -e3, e2, -e2, e3, e0, -e1, -e3, -e2, e1, e0)
}

/// Euler parameters of a rotation by `angle` \[rad\] about `axis` (any
/// length > 0).
pub fn from_axis_angle(axis: &V3, angle: f64) -> Quat {
    let n = axis.norm();
    if n == 0.0 || angle == 0.0 {
        return Quat::new(1.0, 0.0, 0.0, 0.0);
    }
    let s = (0.5 * angle).sin() / n;
    Quat::new((0.5 * angle).cos(), axis.x * s, axis.y * s, axis.z * s)
}

/// Euler parameters of a rotation matrix (Shepperd's method), `e₀ ≥ 0`.
pub fn from_matrix(a: &M3) -> Quat {
    let tr = a.trace();
    let c = [tr, a[(0, 0)], a[(1, 1)], a[(2, 2)]];
    let mut k = 0;
    for i in 1..4 {
        if c[i] > c[k] {
            k = i;
        }
    }
    let mut q = match k {
        0 => {
            let e0 = 0.5 * (1.0 + tr).sqrt();
            let f = 0.25 / e0;
            Quat::new(
                e0,
                (a[(2, 1)] - a[(1, 2)]) * f,
                (a[(0, 2)] - a[(2, 0)]) * f,
                (a[(1, 0)] - a[(0, 1)]) * f,
            )
        }
        1 => {
            let e1 = 0.5 * (1.0 + 2.0 * a[(0, 0)] - tr).sqrt();
            let f = 0.25 / e1;
            Quat::new(
                (a[(2, 1)] - a[(1, 2)]) * f,
                e1,
                (a[(0, 1)] + a[(1, 0)]) * f,
                (a[(0, 2)] + a[(2, 0)]) * f,
            )
        }
        2 => {
            let e2 = 0.5 * (1.0 + 2.0 * a[(1, 1)] - tr).sqrt();
            let f = 0.25 / e2;
            Quat::new(
                (a[(0, 2)] - a[(2, 0)]) * f,
                (a[(0, 1)] + a[(1, 0)]) * f,
                e2,
                (a[(1, 2)] + a[(2, 1)]) * f,
            )
        }
        _ => {
            let e3 = 0.5 * (1.0 + 2.0 * a[(2, 2)] - tr).sqrt();
            let f = 0.25 / e3;
            Quat::new(
                (a[(1, 0)] - a[(0, 1)]) * f,
                (a[(0, 2)] + a[(2, 0)]) * f,
                (a[(1, 2)] + a[(2, 1)]) * f,
                e3,
            )
        }
    };
    if q[0] < 0.0 {
        q = -q;
    }
    q / q.norm()
}

/// `θ̇ = ¼ Gᵀ ω` for a unit `θ`: the Euler-parameter velocity of the global
/// angular velocity `ω`, orthogonal to `θ`.
pub fn theta_dot_from_omega(p: &Quat, omega: &V3) -> Quat {
    0.25 * g_global(p).transpose() * omega
}

/// A right-handed orthonormal frame whose third column is `axis` (normalised).
/// The first column is the unit vector most orthogonal to the axis among the
/// global axes, projected and normalised, so the choice is deterministic.
pub fn frame_from_axis(axis: &V3) -> M3 {
    let z = axis / axis.norm();
    let trial = if z.x.abs() <= z.y.abs() && z.x.abs() <= z.z.abs() {
        V3::x()
    } else if z.y.abs() <= z.z.abs() {
        V3::y()
    } else {
        V3::z()
    };
    let x = (trial - z * z.dot(&trial)).normalize();
    let y = z.cross(&x);
    M3::from_columns(&[x, y, z])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(p: Quat) -> Quat {
        p / p.norm()
    }

    #[test]
    fn rotation_is_orthogonal_and_matches_g() {
        let p = unit(Quat::new(0.3, -0.5, 0.7, 0.2));
        let a = rotation(&p);
        assert!((a.transpose() * a - M3::identity()).norm() < 1e-14);
        assert!((a.determinant() - 1.0).abs() < 1e-14);
        // Ȧ = A ω̄̃ with ω̄ = Ḡ θ̇ (θᵀθ̇ = 0).
        let w = V3::new(0.4, -1.1, 0.8);
        let pd = 0.25 * g_bar(&p).transpose() * w;
        assert!(p.dot(&pd).abs() < 1e-15);
        let h = 1e-6;
        let ad = (rotation(&(p + h * pd)) - rotation(&(p - h * pd))) / (2.0 * h);
        assert!((ad - a * skew(&(g_bar(&p) * pd))).norm() < 1e-9);
        // G = A Ḡ.
        assert!((g_global(&p) - a * g_bar(&p)).norm() < 1e-14);
        assert!((g_bar(&p) * p).norm() < 1e-15);
    }

    #[test]
    fn matrix_round_trip() {
        for p in [
            Quat::new(0.1, 0.9, -0.3, 0.2),
            Quat::new(0.0, 0.0, 1.0, 0.0),
            Quat::new(0.2, 0.1, 0.1, -0.95),
        ] {
            let p = unit(p);
            let q = from_matrix(&rotation(&p));
            let s = if p[0] < 0.0 || (p[0] == 0.0 && q.dot(&p) < 0.0) {
                -1.0
            } else {
                1.0
            };
            assert!((q - s * p).norm() < 1e-14, "{p} {q}");
        }
        let p = from_axis_angle(&V3::new(0.0, 0.0, 2.0), 0.5);
        let a = rotation(&p);
        assert!(
            (a[(0, 0)] - 0.5f64.cos()).abs() < 1e-15 && (a[(1, 0)] - 0.5f64.sin()).abs() < 1e-15
        );
        let f = frame_from_axis(&V3::new(0.2, 1.0, 0.1));
        assert!(
            (f.transpose() * f - M3::identity()).norm() < 1e-14
                && (f.determinant() - 1.0).abs() < 1e-14
        );
    }
}
