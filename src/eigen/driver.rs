//! The solve driver: the steps of a solve from the checked input to the
//! returned modes: analysis, cutoff count, plan, shift-invert Lanczos (or
//! the dense solve), selection of the modes, Sturm verdict.

use super::config::Target;
use super::error::EigenError;
use super::input::{components, Problem};
use super::options::EigenOptions;
use super::pairs::Output;
use super::plan::Plan;
use super::progress::Progress;
use super::rigid::classify_rigid;
use super::shift::{self, ExtraRhs};
use super::solution::{EigenSolution, EigenStats};
use super::sturm;
use super::verdict::{cutoff_verdict, sturm_verdict, Beside};
use crate::sparse::Pencil;
use faer::sparse::SparseColMatRef;
use faer::{ColRef, Mat};
use std::time::Instant;

/// See [`super::solve`].
pub(crate) fn solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &EigenOptions,
    mut rhs: Option<ExtraRhs<'_>>,
    progress: &mut dyn FnMut(Progress),
) -> Result<EigenSolution, EigenError> {
    let start = Instant::now();
    let pb = Problem::new(k, m, options)?;
    let n = pb.n();
    let mut stats = EigenStats {
        lambda_diag: pb.lambda_diag,
        ..Default::default()
    };
    let (pencil, parts) = analyse(&pb, &mut stats, progress)?;
    let cutoff = cutoff_count(&pb, &pencil, &mut stats, progress)?;
    let target = Target {
        count: if options.count == 0 { n } else { options.count },
        exclude_rigid: options.exclude_rigid,
        cap: cutoff.map_or(n, |(_, nu)| nu),
    };
    if target.cap == 0 {
        stats.total_seconds = start.elapsed().as_secs_f64();
        return Ok(no_modes(n, cutoff, stats));
    }
    let mut plan = Plan::new(&pb, &pencil, target, cutoff, parts)?;
    stats.block_size = plan.cfg.block;
    let pencil = &pencil;
    std::thread::scope(|scope| {
        let mut beside = Beside::new(scope, pencil, plan.concurrent);
        let output = if plan.dense {
            shift::dense(&pb, &mut plan, &mut stats)?
        } else {
            shift::lanczos_with_shift(
                &pb,
                pencil,
                &mut plan,
                &mut stats,
                progress,
                &mut |shift| beside.start(shift),
                rhs.as_mut(),
            )?
        };
        if let Some(w) = &output.warning {
            stats.warnings.push(w.clone());
        }
        let sel = select(&output, &pb, plan.target.count);
        let sturm = if options.sturm_check && !sel.eigenvalues.is_empty() {
            let (eigenvalues, next) = (&sel.eigenvalues, sel.next);
            sturm_verdict(
                eigenvalues,
                next,
                &plan,
                pencil,
                &mut beside,
                &mut stats,
                progress,
            )
        } else {
            cutoff_verdict(plan.cutoff, &sel.eigenvalues)
        };
        stats.total_seconds = start.elapsed().as_secs_f64();
        Ok(EigenSolution {
            eigenvalues: sel.eigenvalues,
            modes: sel.modes,
            residuals: sel.residuals,
            residual_floors: sel.floors,
            rigid: sel.rigid,
            sturm,
            stats,
        })
    })
}

/// The solution without modes (none below the cutoff).
fn no_modes(n: usize, cutoff: Option<(f64, usize)>, stats: EigenStats) -> EigenSolution {
    EigenSolution {
        eigenvalues: vec![],
        modes: Mat::zeros(n, 0),
        residuals: vec![],
        residual_floors: vec![],
        rigid: vec![],
        sturm: cutoff_verdict(cutoff, &[]),
        stats,
    }
}

/// Pattern union and symbolic analysis of the pencil, and beside it the
/// number of connected parts of the pattern of `K` ([`components`]): its
/// sequential union–find fills a core that the sequential stretches of the
/// analysis (the compression of the pattern, the supernodal structure, the
/// entries in tree order) leave idle.
fn analyse(
    pb: &Problem<'_>,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
) -> Result<(Pencil, usize), EigenError> {
    let (pencil, parts) = rayon::join(
        || Pencil::try_new(pb.k, pb.m, pb.options.ordering),
        || components(pb.k),
    );
    let pencil = pencil?;
    stats.ordering = pencil.ordering();
    stats.symbolic_seconds = pencil.seconds();
    stats.factor_nnz = pencil.factor_nnz();
    progress(Progress::Analysed {
        dofs: pb.n(),
        factor_nnz: stats.factor_nnz,
        seconds: pencil.seconds(),
    });
    Ok((pencil, parts))
}

/// With a cutoff `λ_max`, the Sturm count `(σ', ν(σ'))` at it: the number
/// of wanted modes.
fn cutoff_count(
    pb: &Problem<'_>,
    pencil: &Pencil,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
) -> Result<Option<(f64, usize)>, EigenError> {
    let Some(lmax) = pb.options.max_eigenvalue else {
        return Ok(None);
    };
    let t = Instant::now();
    let (shift, nu) = sturm::negatives_near(pencil, lmax, pb.par)?;
    stats.factorisations += 1;
    stats.sturm_seconds += t.elapsed().as_secs_f64();
    stats.sturm_count_seconds += t.elapsed().as_secs_f64();
    progress(Progress::SturmCount {
        shift,
        negatives: nu,
    });
    Ok(Some((shift, nu)))
}

/// The returned modes, ascending, before the Sturm check.
struct Selected {
    eigenvalues: Vec<f64>,
    /// `Φ`, each column's largest entry positive.
    modes: Mat<f64>,
    residuals: Vec<f64>,
    floors: Vec<f64>,
    rigid: Vec<bool>,
    /// The candidate after the returned ones (else the iteration's next
    /// Ritz value), an upper bound for the Sturm shift.
    next: Option<f64>,
}

/// The modes returned from the converged pairs: sorted ascending and
/// classified ([`classify_rigid`]); with `exclude_rigid` every rigid one and
/// `count` elastic ones, else the first `count`.
fn select(output: &Output, pb: &Problem<'_>, count: usize) -> Selected {
    let res = &output.res;
    let mut idx: Vec<usize> = (0..res.lambda.len()).collect();
    idx.sort_by(|&a, &c| res.lambda[a].total_cmp(&res.lambda[c]));
    let lam_sorted: Vec<f64> = idx.iter().map(|&i| res.lambda[i]).collect();
    let (rigid_all, _) = classify_rigid(&lam_sorted, pb.lambda_diag, pb.options.rigid_tolerance);
    let mut chosen = Vec::new();
    let mut elastic = 0;
    for (pos, &i) in idx.iter().enumerate() {
        if rigid_all[pos] && pb.options.exclude_rigid {
            chosen.push((i, true));
        } else if elastic < count {
            chosen.push((i, rigid_all[pos]));
            elastic += 1;
        }
    }
    let n = pb.n();
    let mut sel = Selected {
        eigenvalues: Vec::new(),
        modes: Mat::zeros(n, chosen.len()),
        residuals: Vec::new(),
        floors: Vec::new(),
        rigid: Vec::new(),
        next: if chosen.len() < lam_sorted.len() {
            Some(lam_sorted[chosen.len()])
        } else {
            output.next.map(|(l, _)| l)
        },
    };
    for (c, &(i, r)) in chosen.iter().enumerate() {
        let col = output.vectors.col(i);
        let sign = sign_of_largest(col);
        for row in 0..n {
            sel.modes[(row, c)] = sign * col[row];
        }
        sel.eigenvalues.push(res.lambda[i]);
        sel.residuals.push(res.residuals[i]);
        sel.floors.push(res.floors[i]);
        sel.rigid.push(r);
    }
    sel
}

/// The sign of the entry of largest magnitude (the first of equal ones).
fn sign_of_largest(col: ColRef<'_, f64>) -> f64 {
    let (mut big, mut at) = (0.0f64, 0usize);
    for row in 0..col.nrows() {
        if col[row].abs() > big {
            big = col[row].abs();
            at = row;
        }
    }
    if col[at] < 0.0 {
        -1.0
    } else {
        1.0
    }
}
