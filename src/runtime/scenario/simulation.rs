//! The `[simulation]` table: time span, step and integrator options.

use super::error::{Ctx, ScenarioError};
use super::raw::RawSimulation;
use super::values::finite;
use crate::runtime::integrator::Options;

/// Checks the time span (`start_time < end_time`, a positive step) and
/// gravity, and makes the integrator options: generalised-α with spectral
/// radius `rho_inf` ∈ [0, 1] (default 0.8) and the Newton settings.
pub(super) fn options(ctx: &Ctx, s: &RawSimulation) -> Result<Options, ScenarioError> {
    for (k, v) in [
        ("simulation.end_time", s.end_time),
        ("simulation.step", s.step),
        ("simulation.start_time", s.start_time),
    ] {
        finite(ctx, k, &[v])?;
    }
    if !(s.step > 0.0) {
        return Err(ctx.err(
            "simulation.step",
            format!("expected a positive time step [s], got {}", s.step),
        ));
    }
    if !(s.end_time > s.start_time) {
        return Err(ctx.err(
            "simulation.end_time",
            format!(
                "expected an end time after the start time {}, got {}",
                s.start_time, s.end_time
            ),
        ));
    }
    let rho = s.rho_inf.unwrap_or(0.8);
    if !(0.0..=1.0).contains(&rho) {
        return Err(ctx.err(
            "simulation.rho_inf",
            format!("expected a spectral radius in [0, 1], got {rho}"),
        ));
    }
    finite(ctx, "simulation.gravity", &s.gravity)?;
    let mut options = Options {
        step: s.step,
        rho_inf: rho,
        ..Default::default()
    };
    if let Some(t) = s.newton_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(ctx.err(
                "simulation.newton_tolerance",
                "expected a relative tolerance in (0, 1)",
            ));
        }
        options.newton_tol = t;
    }
    if let Some(t) = s.constraint_tolerance {
        if !(t > 0.0) {
            return Err(ctx.err(
                "simulation.constraint_tolerance",
                "expected a positive tolerance",
            ));
        }
        options.constraint_tol = t;
    }
    if let Some(n) = s.max_iterations {
        if n == 0 {
            return Err(ctx.err("simulation.max_iterations", "expected at least 1"));
        }
        options.max_iterations = n;
    }
    Ok(options)
}
