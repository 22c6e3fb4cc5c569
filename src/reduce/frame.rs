//! The body frame of each reference condition (TR05 §3.3).
//!
//! * **free** (mean axes): origin at the centre of mass `c`, axes along the
//!   principal axes of the inertia tensor about `c` ([`principal_axes`]);
//! * **clamped**: origin at the clamped interface's master node, mesh axes;
//! * **three-point**: origin at A, `x̄ = (B − A)/|B − A|`,
//!   `z̄ = x̄ × (C − A)/|x̄ × (C − A)|`, `ȳ = z̄ × x̄`.

use super::basis::BodyFrame;
use super::error::ReduceError;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Relative tolerance below which two principal moments are taken as equal.
pub const DEGENERATE_MOMENTS: f64 = 1e-6;

fn unit(v: Vector3<f64>) -> Vector3<f64> {
    v / v.norm()
}

/// Flips `v` so that its largest-magnitude component is positive (the first
/// such component on ties).
fn fix_sign(v: Vector3<f64>) -> Vector3<f64> {
    let mut k = 0;
    for i in 1..3 {
        if v[i].abs() > v[k].abs() * (1.0 + 1e-12) {
            k = i;
        }
    }
    if v[k] < 0.0 {
        -v
    } else {
        v
    }
}

/// The mesh axis with the largest projection onto the plane normal to `n`
/// (unit), projected onto that plane and normalised.
fn best_axis_in_plane(n: Vector3<f64>) -> Vector3<f64> {
    let mut best = Vector3::zeros();
    let mut best_len = -1.0;
    for k in 0..3 {
        let e = Vector3::ith(k, 1.0);
        let p = e - n * n.dot(&e);
        if p.norm() > best_len * (1.0 + 1e-12) {
            best_len = p.norm();
            best = p;
        }
    }
    unit(best)
}

/// Principal axes of a symmetric inertia tensor, as the rows of a proper
/// rotation, with a deterministic convention:
///
/// 1. axes sorted by principal moment, **ascending**;
/// 2. the first two axes are signed so that their largest-magnitude
///    component is positive; the third is `x̄ × ȳ` (right-handed);
/// 3. moments equal to within [`DEGENERATE_MOMENTS`] (relative to the
///    largest) leave the axes within their eigenspace free: a degenerate pair
///    takes, as its first axis, the mesh axis with the largest projection on
///    the eigenplane (projected); three equal moments give the mesh axes.
///
/// Also returns the principal moments in the same order.
pub fn principal_axes(inertia: [[f64; 3]; 3]) -> ([[f64; 3]; 3], [f64; 3]) {
    let j = Matrix3::from_fn(|r, c| 0.5 * (inertia[r][c] + inertia[c][r]));
    let eig = SymmetricEigen::new(j);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lam = order.map(|k| eig.eigenvalues[k]);
    let vec = order.map(|k| eig.eigenvectors.column(k).into_owned());
    let scale = lam[2].abs().max(f64::MIN_POSITIVE);
    let eq01 = (lam[1] - lam[0]).abs() <= DEGENERATE_MOMENTS * scale;
    let eq12 = (lam[2] - lam[1]).abs() <= DEGENERATE_MOMENTS * scale;
    let (x, y) = if eq01 && eq12 {
        (Vector3::x(), Vector3::y())
    } else if eq01 {
        let z = unit(vec[2]);
        let x = fix_sign(best_axis_in_plane(z));
        (x, fix_sign(z.cross(&x)))
    } else if eq12 {
        let x = fix_sign(unit(vec[0]));
        (x, fix_sign(best_axis_in_plane(x)))
    } else {
        let x = fix_sign(unit(vec[0]));
        // re-orthogonalise the second axis against the first
        let y = vec[1] - x * x.dot(&vec[1]);
        (x, fix_sign(unit(y)))
    };
    let z = x.cross(&y);
    let rows = [[x[0], x[1], x[2]], [y[0], y[1], y[2]], [z[0], z[1], z[2]]];
    (rows, lam)
}

/// The mean-axis frame: centre of mass and principal axes.
pub fn free_frame(center_of_mass: [f64; 3], inertia: [[f64; 3]; 3]) -> BodyFrame {
    BodyFrame {
        origin: center_of_mass,
        axes: principal_axes(inertia).0,
    }
}

/// The frame of a clamped reference: on the master node, mesh axes.
pub fn clamped_frame(master: [f64; 3]) -> BodyFrame {
    BodyFrame {
        origin: master,
        ..BodyFrame::identity()
    }
}

/// The three-point frame (see the module documentation).
pub fn three_point_frame(
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    names: &[String; 3],
) -> Result<BodyFrame, ReduceError> {
    let (va, vb, vc) = (Vector3::from(a), Vector3::from(b), Vector3::from(c));
    let ab = vb - va;
    let ac = vc - va;
    let size = ab.norm().max(ac.norm());
    if !(ab.norm() > 1e-9 * size.max(f64::MIN_POSITIVE)) || ab.norm() == 0.0 {
        return Err(ReduceError::Reference(format!(
            "three-point: points A '{}' and B '{}' coincide; A, B and C must be distinct points",
            names[0], names[1]
        )));
    }
    for (k, d) in [(0usize, ac), (1, vc - vb)] {
        if !(d.norm() > 1e-9 * size) {
            return Err(ReduceError::Reference(format!(
                "three-point: points {} '{}' and C '{}' coincide; A, B and C must be distinct points",
                ["A", "B"][k],
                names[k],
                names[2]
            )));
        }
    }
    let x = ab / ab.norm();
    let n = x.cross(&ac);
    if !(n.norm() > 1e-6 * ac.norm()) || ac.norm() == 0.0 {
        return Err(ReduceError::Reference(format!(
            "three-point: point C '{}' lies on the line through A '{}' and B '{}'; the rotation about AB would not be fixed",
            names[2], names[0], names[1]
        )));
    }
    let z = n / n.norm();
    let y = z.cross(&x);
    Ok(BodyFrame {
        origin: a,
        axes: [[x[0], x[1], x[2]], [y[0], y[1], y[2]], [z[0], z[1], z[2]]],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_rotation(a: &[[f64; 3]; 3]) -> bool {
        let m = Matrix3::from_fn(|r, c| a[r][c]);
        (m * m.transpose() - Matrix3::identity()).norm() < 1e-12
            && (m.determinant() - 1.0).abs() < 1e-12
    }

    #[test]
    fn conventions() {
        // distinct moments, axes permuted and signed arbitrarily
        let (a, lam) = principal_axes([[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(lam, [1.0, 2.0, 3.0]);
        assert_eq!(a, [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]);
        // beam-like: smallest about x, degenerate pair y/z
        let (a, _) = principal_axes([[0.04, 0.0, 0.0], [0.0, 3.3, 0.0], [0.0, 0.0, 3.3]]);
        assert_eq!(a, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        let (a, _) = principal_axes([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]);
        assert!(is_rotation(&a));
        // rotated tensor
        let c = 0.6f64;
        let s = 0.8f64;
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let d = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 5.0));
        let j = r * d * r.transpose();
        let (a, _) = principal_axes([
            [j[(0, 0)], j[(0, 1)], j[(0, 2)]],
            [j[(1, 0)], j[(1, 1)], j[(1, 2)]],
            [j[(2, 0)], j[(2, 1)], j[(2, 2)]],
        ]);
        assert!(is_rotation(&a));
        assert!((a[0][0] - c).abs() < 1e-12 && (a[0][1] - s).abs() < 1e-12);
    }

    #[test]
    fn three_point() {
        let names = ["A".to_string(), "B".to_string(), "C".to_string()];
        let f = three_point_frame([0.0; 3], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0], &names).unwrap();
        assert_eq!(f.axes, [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]);
        assert!(three_point_frame([0.0; 3], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0], &names).is_err());
        let e = three_point_frame([0.0; 3], [0.0; 3], [3.0, 0.0, 0.0], &names).unwrap_err();
        assert!(e.to_string().contains("A 'A' and B 'B' coincide"), "{e}");
        let e = three_point_frame([0.0; 3], [1.0, 0.0, 0.0], [0.0; 3], &names).unwrap_err();
        assert!(e.to_string().contains("A 'A' and C 'C' coincide"), "{e}");
        let e = three_point_frame([0.0; 3], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], &names).unwrap_err();
        assert!(e.to_string().contains("B 'B' and C 'C' coincide"), "{e}");
        let e = three_point_frame([0.0; 3], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0], &names).unwrap_err();
        assert!(e.to_string().contains("C 'C' lies on the line"), "{e}");
    }
}
