//! Dense fallback for tiny problems (the Krylov basis would not fit in n):
//! `M = LLᵀ`, `C = L⁻¹KL⁻ᵀ = Y Λ Yᵀ`, `Φ = L⁻ᵀY` (M-orthonormal).

use super::config::{Config, Counters, Order, Target};
use super::error::EigenError;
use super::pairs::Output;
use super::residual::true_residuals;
use super::rigid::classify_rigid;
use super::solution::EigenStats;
use super::sym_eig::sym_eig;
use faer::sparse::SparseColMatRef;
use faer::{Mat, Par};

/// Dense generalised solve for tiny problems: `M = LLᵀ`,
/// `L⁻¹KL⁻ᵀ y = λ y`, `φ = L⁻ᵀ y`.
pub(crate) fn dense_solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    cfg: &Config,
    sigma: f64,
    target: Target,
    stats: &mut EigenStats,
) -> Result<Output, EigenError> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = k.nrows();
    let kd = k.to_dense();
    let md = m.to_dense();
    let ms = Mat::from_fn(n, n, |i, j| 0.5 * (md[(i, j)] + md[(j, i)]));
    let llt = ms
        .llt(faer::Side::Lower)
        .map_err(|_| EigenError::MassNotPositive {
            dof: 0,
            value: f64::NAN,
        })?;
    let l = llt.L();
    let mut c = Mat::from_fn(n, n, |i, j| 0.5 * (kd[(i, j)] + kd[(j, i)]));
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let (mut y, lam) = sym_eig(ct)?;
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut order: Vec<usize> = (0..n).collect();
    match cfg.order {
        Order::Largest => {}
        Order::Magnitude => {
            order.sort_by(|&a, &b| (lam[a] - sigma).abs().total_cmp(&(lam[b] - sigma).abs()))
        }
    }
    let (rigid, _) = classify_rigid(&lam, cfg.lambda_diag, cfg.rigid_tolerance);
    let nev = target.wanted(rigid.iter().filter(|&&x| x).count(), n);
    let mut x = Mat::zeros(n, nev);
    for (c, &i) in order[..nev].iter().enumerate() {
        x.col_mut(c).copy_from(y.col(i));
    }
    let mut counters = Counters::default();
    let res = true_residuals(k, m, x.as_ref(), cfg, &mut counters);
    counters.add_to(stats);
    let next = (nev < n).then(|| (lam[order[nev]], 0.0));
    Ok(Output {
        res,
        vectors: x,
        next,
        warning: None,
    })
}
