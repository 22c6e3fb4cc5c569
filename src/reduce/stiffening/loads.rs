//! The unit loads of the stiffening cases in the retained coordinates of the
//! constrained model, `f_z = Tᵀ f_y`.
//!
//! * **Inertial cases**: the consistent load of the d'Alembert body force
//!   `b = −ρ a(x̄)` ([`acceleration`], the definitions of
//!   [`LoadCase`](crate::reduce::LoadCase)),
//!   `f_a = ∫ N_a b dV = −Σ_b M_s,ab a(x̄_b)`, exact because `a` is linear
//!   in `x̄` and isoparametric elements interpolate linear fields exactly.
//!   Each nodal vector is turned from body to mesh axes, `a = Aᵀ ā`
//!   (`A` = [`BodyFrame::axes`](crate::reduce::BodyFrame)).
//! * **Interface cases**: a unit entry at the master row `3n + 6k + dof` of
//!   `y` (body axes already).

use super::super::error::ReduceError;
use super::super::load_case::LoadCase;
use super::super::model::ConstrainedModel;
use super::super::sparse::spmm;
use crate::mesh::Mesh;
use faer::sparse::SparseColMatRef;
use faer::Mat;

/// The acceleration `ā(x̄)` (body axes) of a unit inertial case at the
/// body-frame point `x̄`: `e_k`, `e_k × x̄`, or `c_ij(x̄)` (`c_ii = e_i x̄_i − x̄`,
/// `c_ij = e_i x̄_j + e_j x̄_i`); `None` for an interface case.
pub fn acceleration(case: &LoadCase, x: [f64; 3]) -> Option<[f64; 3]> {
    let e = |k: u8| {
        let mut v = [0.0; 3];
        v[k as usize] = 1.0;
        v
    };
    Some(match *case {
        LoadCase::Acceleration { axis } => e(axis),
        LoadCase::AngularAcceleration { axis } => {
            let w = e(axis);
            [
                w[1] * x[2] - w[2] * x[1],
                w[2] * x[0] - w[0] * x[2],
                w[0] * x[1] - w[1] * x[0],
            ]
        }
        LoadCase::Centrifugal { i, j } if i == j => {
            let mut v = x.map(|c| -c);
            v[i as usize] += x[i as usize];
            v
        }
        LoadCase::Centrifugal { i, j } => {
            let mut v = [0.0; 3];
            v[i as usize] += x[j as usize];
            v[j as usize] += x[i as usize];
            v
        }
        LoadCase::Interface { .. } => return None,
    })
}

/// The loads `f_z = Tᵀ f_y` of `cases` (one column each, `nz × c`);
/// `ms` is the scalar mass `M_s` (both triangles).
pub fn retained_loads(
    mesh: &Mesh,
    ms: SparseColMatRef<'_, usize, f64>,
    model: &ConstrainedModel,
    cases: &[LoadCase],
) -> Result<Mat<f64>, ReduceError> {
    let n = model.nodes;
    let a = model.frame.axes;
    let body: Vec<[f64; 3]> = mesh.nodes.iter().map(|&x| model.frame.to_body(x)).collect();
    let inertial: Vec<usize> = (0..cases.len())
        .filter(|&k| acceleration(&cases[k], [0.0; 3]).is_some())
        .collect();
    // Nodal accelerations in mesh axes, column 3q + c for inertial case q.
    let v = Mat::from_fn(n, 3 * inertial.len(), |node, col| {
        let ab = acceleration(&cases[inertial[col / 3]], body[node]).unwrap_or([0.0; 3]);
        let c = col % 3;
        a[0][c] * ab[0] + a[1][c] * ab[1] + a[2][c] * ab[2]
    });
    let mv = spmm(ms, v.as_ref());
    let mut nodal = Mat::<f64>::zeros(3 * n, cases.len());
    for (q, &k) in inertial.iter().enumerate() {
        for node in 0..n {
            for c in 0..3 {
                nodal[(3 * node + c, k)] = -mv[(node, 3 * q + c)];
            }
        }
    }
    let mut master = Mat::<f64>::zeros(6 * model.interfaces.len(), cases.len());
    for (k, case) in cases.iter().enumerate() {
        if let LoadCase::Interface { interface, dof } = case {
            let Some(index) = model.interfaces.iter().position(|g| &g.name == interface) else {
                return Err(ReduceError::UnknownName {
                    what: "stiffening load case interface".into(),
                    name: interface.clone(),
                    valid: model.interfaces.iter().map(|g| g.name.clone()).collect(),
                });
            };
            if *dof >= 6 {
                return Err(ReduceError::Invalid(format!(
                    "stiffening load case '{}': master DOF {dof} is not in 0..6",
                    case.name()
                )));
            }
            master[(6 * index + *dof as usize, k)] = 1.0;
        }
    }
    let mut f = model.t_nodal.apply_transpose(nodal.as_ref());
    f += model.t_master.apply_transpose(master.as_ref());
    Ok(f)
}
