//! The Sturm verdict of a solve: the count at a predicted shift run beside
//! the last Lanczos cycles, and the count after the iteration when that one
//! does not prove the result (see `sturm.rs` for the method).

use super::config::Order;
use super::error::EigenError;
use super::plan::Plan;
use super::progress::Progress;
use super::solution::EigenStats;
use super::sturm::{self, SturmCheck};
use crate::sparse::Pencil;
use faer::Par;
use std::thread::{Scope, ScopedJoinHandle};
use std::time::Instant;

/// `(σ', ν(σ'))` of a count, or why it could not be made, and its wall time.
type Count = (Result<(f64, usize), EigenError>, f64);

/// The Sturm count at a predicted σ', on a thread of its own during the last
/// Lanczos cycles (the prediction is made in `lanczos`). It has a thread
/// pool of its own, as large as the iteration's: the system shares the cores
/// between the two (the iteration's products would otherwise queue behind
/// long supernode tasks), and the count has all of them once the iteration
/// has ended.
pub(crate) struct Beside<'scope, 'env> {
    scope: &'scope Scope<'scope, 'env>,
    pencil: &'env Pencil,
    /// Counting beside the iteration is allowed ([`Plan::concurrent`]).
    enabled: bool,
    /// The count started, if any.
    pending: Option<ScopedJoinHandle<'scope, Count>>,
}

impl<'scope, 'env> Beside<'scope, 'env> {
    pub fn new(scope: &'scope Scope<'scope, 'env>, pencil: &'env Pencil, enabled: bool) -> Self {
        Self {
            scope,
            pencil,
            enabled,
            pending: None,
        }
    }

    /// Starts the count at `shift`, unless one was started.
    pub fn start(&mut self, shift: f64) {
        if !self.enabled || self.pending.is_some() {
            return;
        }
        let pencil = self.pencil;
        self.pending = Some(self.scope.spawn(move || {
            let t = Instant::now();
            let threads = rayon::current_num_threads();
            let count = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                Ok(pool) => {
                    pool.install(|| sturm::negatives_near(pencil, shift, Par::rayon(threads)))
                }
                Err(_) => sturm::negatives_near(pencil, shift, Par::Seq),
            };
            (count, t.elapsed().as_secs_f64())
        }));
    }

    /// Waits for the count started, if any (`None` also when its thread
    /// panicked).
    fn join(&mut self) -> Option<Count> {
        self.pending.take().and_then(|h| h.join().ok())
    }
}

/// The Sturm verdict on the returned `eigenvalues` (ascending; `next`, when
/// known, is an upper bound of the next eigenvalue): the count made beside
/// the iteration when it proves them ([`proof`]), else a count at σ' above
/// the last one (the cutoff count reused when it is that count). A count that
/// cannot be made is a warning: the modes are good, only the proof is
/// missing.
pub(crate) fn sturm_verdict(
    eigenvalues: &[f64],
    next: Option<f64>,
    plan: &Plan,
    pencil: &Pencil,
    beside: &mut Beside<'_, '_>,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
) -> Option<SturmCheck> {
    let t = Instant::now();
    let window = plan.cfg.order == Order::Magnitude;
    let joined = beside.join();
    if let Some((_, seconds)) = &joined {
        stats.sturm_count_seconds += seconds;
    }
    let predicted = joined.and_then(|(count, _)| count.ok());
    if predicted.is_some() {
        stats.factorisations += 1;
    }
    let proved = predicted
        .filter(|_| !window)
        .and_then(|(shift, nu)| proof(shift, nu, eigenvalues));
    let check = match proved {
        Some(verdict) => {
            progress(Progress::SturmCount {
                shift: verdict.shift,
                negatives: verdict.negatives,
            });
            Ok(sturm::Outcome {
                verdict,
                factorisations: 0,
            })
        }
        None => {
            let t = Instant::now();
            let reuse = plan
                .cutoff
                .filter(|_| plan.target.cap == eigenvalues.len() && !window);
            let floor = 1e-10 * plan.cfg.lambda_diag;
            let check = sturm::check_with(
                pencil,
                eigenvalues,
                next,
                window,
                reuse,
                floor,
                plan.cfg.par,
                progress,
            );
            stats.sturm_count_seconds += t.elapsed().as_secs_f64();
            check
        }
    };
    stats.sturm_seconds += t.elapsed().as_secs_f64();
    match check {
        Ok(check) => {
            stats.factorisations += check.factorisations;
            Some(check.verdict)
        }
        Err(e) => {
            stats.warnings.push(format!("Sturm check not done: {e}"));
            None
        }
    }
}

/// The passed verdict of a count `ν(σ') = nu` that proves the ascending
/// `eigenvalues`: σ' above the last of them and `ν(σ')` equal to the number
/// returned below σ'; `None` when it does not.
fn proof(shift: f64, nu: usize, eigenvalues: &[f64]) -> Option<SturmCheck> {
    let last = eigenvalues
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let expected = eigenvalues.iter().filter(|&&l| l < shift).count();
    (shift > last && nu == expected).then_some(SturmCheck {
        shift,
        negatives: nu,
        expected,
        passed: true,
        lower: None,
    })
}

/// The verdict of the cutoff count `(σ', ν(σ'))` alone, when no check is
/// made after the iteration: passed when as many eigenvalues below σ' were
/// returned.
pub(crate) fn cutoff_verdict(
    cutoff: Option<(f64, usize)>,
    eigenvalues: &[f64],
) -> Option<SturmCheck> {
    cutoff.map(|(shift, nu)| {
        let below = eigenvalues.iter().filter(|&&l| l < shift).count();
        SturmCheck {
            shift,
            negatives: nu,
            expected: below,
            passed: nu == below,
            lower: None,
        }
    })
}
