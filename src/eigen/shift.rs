//! Shift-invert: the shift σ, the factorisation of `K − σM` at it and the
//! Lanczos iteration on it; the dense solve of tiny problems.

use super::config::{Counters, Order};
use super::dense::dense_solve;
use super::error::EigenError;
use super::input::Problem;
use super::lanczos;
use super::options::{AUTO_SHIFT_FRACTION, DENSE_LIMIT};
use super::pairs::Output;
use super::plan::Plan;
use super::progress::Progress;
use super::solution::EigenStats;
use crate::sparse::{Factor, FactorKind, Pencil, SparseError};
use faer::MatMut;
use std::time::Instant;

/// Extra right-hand sides solved with the shift-invert factor, and whether
/// they were (see [`super::solve_with_rhs`]).
pub(crate) type ExtraRhs<'a> = (MatMut<'a, f64>, &'a mut bool);

/// Dense solve of a problem whose Krylov basis would not fit (at most
/// [`DENSE_LIMIT`] DOFs, else [`EigenError::Capacity`]): the modes nearest a
/// given shift, else the lowest.
pub(crate) fn dense(
    pb: &Problem<'_>,
    plan: &mut Plan,
    stats: &mut EigenStats,
) -> Result<Output, EigenError> {
    if pb.n() > DENSE_LIMIT {
        return Err(EigenError::Capacity);
    }
    stats.dense = true;
    let shift = pb.options.shift.unwrap_or(0.0);
    if pb.options.shift.is_some() {
        plan.cfg.order = Order::Magnitude;
    }
    stats.shift = shift;
    let t = Instant::now();
    let out = dense_solve(pb.k, pb.m, &plan.cfg, shift, plan.target, stats)?;
    stats.ritz_seconds += t.elapsed().as_secs_f64();
    Ok(out)
}

/// Factorises at the shift ([`factor_at_shift`]), solves the extra
/// right-hand sides with that factor, and runs the Lanczos iteration; a
/// small problem whose basis outgrows `n` falls back to the dense solve.
pub(crate) fn lanczos_with_shift(
    pb: &Problem<'_>,
    pencil: &Pencil,
    plan: &mut Plan,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
    predict: &mut dyn FnMut(f64),
    rhs: Option<&mut ExtraRhs<'_>>,
) -> Result<Output, EigenError> {
    let factor = factor_at_shift(pb, pencil, plan, stats, progress)?;
    let sigma = factor.shift();
    stats.shift = sigma;
    if let Some((b, solved)) = rhs {
        // `K⁻¹ B` with the same factor (σ = 0, LLᵀ only: see `solve_with_rhs`).
        if sigma == 0.0 && factor.kind() == FactorKind::Llt {
            let t = Instant::now();
            factor.solve_in_place(b.as_mut(), plan.cfg.par);
            stats.solve_seconds += t.elapsed().as_secs_f64();
            **solved = true;
        }
    }
    let mut counters = Counters::default();
    let result = lanczos::run(
        pb.k,
        pb.m,
        &factor,
        &plan.cfg,
        plan.target,
        plan.rigid_guess,
        &mut counters,
        progress,
        predict,
    );
    counters.add_to(stats);
    match result {
        Err(EigenError::Capacity) if pb.n() <= DENSE_LIMIT => {
            stats.dense = true;
            dense_solve(pb.k, pb.m, &plan.cfg, sigma, plan.target, stats)
        }
        other => other,
    }
}

/// The factorisation of `K − σM`: at the given shift (`LDLᵀ` when `LLᵀ`
/// fails, an interior shift, whose nearest modes are then wanted), or at the
/// automatic `σ = −ε λ_d`, moved down 100× up to three times while `LLᵀ`
/// fails.
fn factor_at_shift<'p>(
    pb: &Problem<'_>,
    pencil: &'p Pencil,
    plan: &mut Plan,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
) -> Result<Factor<'p>, EigenError> {
    let par = plan.cfg.par;
    let mut auto_attempts = 0;
    let mut sigma = pb
        .options
        .shift
        .unwrap_or(-AUTO_SHIFT_FRACTION * stats.lambda_diag);
    loop {
        let t = Instant::now();
        match pencil.factor(sigma, FactorKind::Llt, par) {
            Ok(f) => {
                stats.factorisations += 1;
                stats.factor_seconds += t.elapsed().as_secs_f64();
                progress(Progress::Factorised {
                    shift: sigma,
                    ldlt: false,
                    seconds: f.seconds(),
                });
                return Ok(f);
            }
            Err(SparseError::NotPositiveDefinite { .. }) if pb.options.shift.is_some() => {
                // Interior shift: LDLᵀ, modes nearest σ.
                stats.factorisations += 1;
                let f = pencil
                    .factor(sigma, FactorKind::Ldlt, par)
                    .map_err(|e| match e {
                        SparseError::ZeroPivot { .. } => EigenError::Factorisation {
                            shift: sigma,
                            message:
                                "zero pivot in LDLᵀ: the shift is an eigenvalue; move it slightly"
                                    .into(),
                        },
                        e => e.into(),
                    })?;
                stats.factor_seconds += t.elapsed().as_secs_f64();
                progress(Progress::Factorised {
                    shift: sigma,
                    ldlt: true,
                    seconds: f.seconds(),
                });
                plan.cfg.order = Order::Magnitude;
                return Ok(f);
            }
            Err(SparseError::NotPositiveDefinite { .. }) => {
                stats.factorisations += 1;
                auto_attempts += 1;
                if auto_attempts >= 4 {
                    return Err(EigenError::NotPositiveDefinite { shift: sigma });
                }
                sigma *= 100.0;
            }
            Err(e) => return Err(e.into()),
        }
    }
}
