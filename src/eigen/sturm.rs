//! Sturm-sequence check: proof that no eigenvalue was skipped.
//!
//! For `M` SPD, `K − σM = L D Lᵀ` (no pivoting, a congruence) has, by
//! Sylvester's law of inertia, as many negative pivots `D_ii < 0` as the
//! pencil has eigenvalues `λ < σ`:
//!
//! ```text
//! ν(σ) = #{ i : D_ii < 0 } = #{ λ_j < σ }.
//! ```
//!
//! With σ' just above the last returned eigenvalue (and below the next one
//! when the solver knows an upper bound for it), the verdict is
//! `ν(σ') = #{returned λ < σ'}`. For an interior shift the returned modes are
//! a window; both ends are counted and the verdict is
//! `ν(σ'_hi) − ν(σ'_lo) = #{returned λ in [σ'_lo, σ'_hi)}`.
//!
//! The count is an `LDLᵀ` on the solver's symbolic structure that keeps no
//! factor (multifrontal, [`crate::sparse::Pencil::negative_pivots`]): it
//! holds the update matrices of the tree instead of a second factor (on the
//! 122k-DOF benchmark beam 84 MB instead of 550 MB, on the 829k-DOF beam
//! 1.30 GB instead of 8.7 GB), so it fits beside the iteration's factor. Inside
//! [`super::solve`] it usually runs concurrently with the end of the Lanczos
//! iteration, at a σ' predicted from converging Ritz values; a count at any
//! σ' above the last returned eigenvalue that equals the number returned
//! below σ' is a proof, so the prediction only has to be good, not exact.

use super::error::EigenError;
use super::input::{diag, validate};
use super::options::EigenOptions;
use super::progress::Progress;
use crate::sparse::{FillOrdering, Pencil, SparseError};
use faer::sparse::SparseColMatRef;
use faer::Par;

/// Relative distance of the Sturm shift above the last returned eigenvalue.
pub const STURM_GAP: f64 = 1e-3;
/// Relative distance below which two computed eigenvalues are one (multiple)
/// eigenvalue for the placement of the Sturm shift.
pub const SAME_EIGENVALUE: f64 = 1e-8;

/// Result of a Sturm count.
#[derive(Clone, Debug, PartialEq)]
pub struct SturmCheck {
    /// σ' (just above the last returned eigenvalue).
    pub shift: f64,
    /// `ν(σ')`: negative pivots of `K − σ'M` = eigenvalues below σ'.
    pub negatives: usize,
    /// Returned eigenvalues below σ' (for a window: inside it).
    pub expected: usize,
    /// `negatives − lower negatives == expected`.
    pub passed: bool,
    /// Lower end of a window `(σ'_lo, ν(σ'_lo))` (interior shifts only).
    pub lower: Option<(f64, usize)>,
}

pub(crate) struct Outcome {
    pub verdict: SturmCheck,
    pub factorisations: usize,
}

/// `ν(σ)` with an `LDLᵀ` on the pencil's symbolic structure; an exactly zero
/// pivot (σ is an eigenvalue) moves σ up by a relative 1e-9 and retries.
pub(crate) fn negatives_near(
    pencil: &Pencil,
    shift: f64,
    par: Par,
) -> Result<(f64, usize), EigenError> {
    let mut s = shift;
    for _ in 0..4 {
        match pencil.negative_pivots(s, par) {
            Ok(count) => return Ok((s, count)),
            Err(SparseError::ZeroPivot { .. }) => s += 1e-9 * s.abs().max(f64::MIN_POSITIVE),
            Err(e) => return Err(e.into()),
        }
    }
    Err(EigenError::Factorisation {
        shift,
        message: "LDLᵀ met zero pivots at every nearby shift".into(),
    })
}

/// The shift above the eigenvalue `last`: `last + STURM_GAP·max(|last|,
/// floor)`, but at most half way to `next` when `next` is a distinct
/// eigenvalue. A `next` equal to `last` to [`SAME_EIGENVALUE`] means the
/// returned modes cut a multiple eigenvalue: σ' is then put above the whole
/// cluster, and the verdict fails (the modes do not span the eigenspace).
pub(crate) fn above(last: f64, next: Option<f64>, floor: f64) -> f64 {
    let scale = last.abs().max(floor);
    let mut s = last + STURM_GAP * scale;
    if let Some(nx) = next.filter(|&nx| nx - last > SAME_EIGENVALUE * scale) {
        s = s.min(0.5 * (last + nx));
    }
    s
}

/// Sturm check of ascending `eigenvalues` with the solver's pencil.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_with(
    pencil: &Pencil,
    eigenvalues: &[f64],
    next: Option<f64>,
    window: bool,
    reuse: Option<(f64, usize)>,
    floor: f64,
    par: Par,
    progress: &mut dyn FnMut(Progress),
) -> Result<Outcome, EigenError> {
    let last = eigenvalues
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let first = eigenvalues.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut factorisations = 0;
    let (shift, negatives) = match reuse {
        Some(r) if r.0 > last => r,
        _ => {
            factorisations += 1;
            negatives_near(pencil, above(last, next, floor), par)?
        }
    };
    progress(Progress::SturmCount { shift, negatives });
    let lower = if window {
        factorisations += 1;
        let lo = first - STURM_GAP * first.abs().max(floor);
        let r = negatives_near(pencil, lo, par)?;
        progress(Progress::SturmCount {
            shift: r.0,
            negatives: r.1,
        });
        Some(r)
    } else {
        None
    };
    let lo_shift = lower.map_or(f64::NEG_INFINITY, |l| l.0);
    let expected = eigenvalues
        .iter()
        .filter(|&&l| l < shift && l >= lo_shift)
        .count();
    let base = lower.map_or(0, |l| l.1);
    let passed = negatives >= base && negatives - base == expected;
    Ok(Outcome {
        verdict: SturmCheck {
            shift,
            negatives,
            expected,
            passed,
            lower,
        },
        factorisations,
    })
}

/// `λ_d = median K_ii / M_ii`, the spectrum scale used for floors.
pub(crate) fn lambda_diag(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> f64 {
    let n = k.nrows();
    let mut r: Vec<f64> = (0..n)
        .map(|j| diag(k, j) / diag(m, j))
        .filter(|x| x.is_finite())
        .collect();
    if r.is_empty() {
        return 1.0;
    }
    r.sort_by(f64::total_cmp);
    r[r.len() / 2].abs().max(f64::MIN_POSITIVE)
}

/// Stand-alone Sturm check of a list of eigenvalues claimed to be the lowest
/// ones of `K φ = λ M φ` (for instance a solution from [`super::solve`],
/// possibly edited). `next`, if known, is an upper bound of the next
/// eigenvalue; σ' is placed at most half way to it.
pub fn sturm_check(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    eigenvalues: &[f64],
    next: Option<f64>,
) -> Result<SturmCheck, EigenError> {
    validate(
        k,
        m,
        &EigenOptions {
            count: 1,
            ..Default::default()
        },
    )?;
    if eigenvalues.is_empty() || eigenvalues.iter().any(|l| !l.is_finite()) {
        return Err(EigenError::InvalidOption(
            "the Sturm check needs a non-empty list of finite eigenvalues".into(),
        ));
    }
    let pencil = Pencil::try_new(k, m, FillOrdering::Auto)?;
    let floor = 1e-10 * lambda_diag(k, m);
    Ok(check_with(
        &pencil,
        eigenvalues,
        next,
        false,
        None,
        floor,
        Par::rayon(0),
        &mut |_| {},
    )?
    .verdict)
}
