//! Classification of computed modes into rigid-body and elastic ones.

/// `τ_abs`: `|λ| ≤ τ_abs λ_d` is zero at double precision for any FE mesh.
pub const RIGID_ABSOLUTE: f64 = 1e-12;

/// Rigid-mode flags and the first elastic eigenvalue `λ_e`.
///
/// `λ_e = min { λ_i : λ_i > τ_abs λ_d }`; mode i is rigid iff
/// `|λ_i| ≤ max(τ_abs λ_d, τ_rel λ_e)`. A computed rigid eigenvalue is at
/// rounding level (`~ε_mach λ_d`) or, from a residual ρ, `~ρ² λ_e`; elastic
/// eigenvalues are `≥ τ_abs λ_d` for any mesh short of `L/h ~ 10⁶`.
pub fn classify_rigid(
    lambda: &[f64],
    lambda_diag: f64,
    rigid_tolerance: f64,
) -> (Vec<bool>, Option<f64>) {
    let floor = RIGID_ABSOLUTE * lambda_diag;
    let lambda_e = lambda
        .iter()
        .cloned()
        .filter(|&l| l > floor)
        .reduce(f64::min);
    let threshold = floor.max(lambda_e.map_or(0.0, |e| rigid_tolerance * e));
    (
        lambda.iter().map(|&l| l.abs() <= threshold).collect(),
        lambda_e,
    )
}
