//! The solve driver: input checks, spectrum scale, pencil and shift,
//! Lanczos (or the dense fallback), ordering and classification of the
//! modes, Sturm check.

use super::lanczos::{self, Config, Counters, Order, Target};
use super::sturm::{self, SturmCheck};
use super::{
    classify_rigid, dense, EigenError, EigenOptions, EigenSolution, EigenStats, Progress,
    AUTO_SHIFT_FRACTION, DENSE_LIMIT, MAX_RIGID_BLOCK,
};
use crate::sparse::{FactorKind, Pencil, SparseError};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, Par};
use rayon::prelude::*;
use std::time::Instant;

pub(crate) fn validate(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    o: &EigenOptions,
) -> Result<(), EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != m.ncols() {
        return Err(EigenError::Dimension(format!(
            "K is {}×{}, M is {}×{}: both must be square",
            k.nrows(),
            k.ncols(),
            m.nrows(),
            m.ncols()
        )));
    }
    if m.nrows() != n {
        return Err(EigenError::Dimension(format!(
            "K is {n}×{n} but M is {0}×{0}",
            m.nrows()
        )));
    }
    if n == 0 {
        return Err(EigenError::Dimension(
            "the problem has no degrees of freedom".into(),
        ));
    }
    if o.count == 0 && o.max_eigenvalue.is_none() {
        return Err(EigenError::InvalidOption(
            "count = 0 and no max_eigenvalue: nothing to compute".into(),
        ));
    }
    if o.count > n {
        return Err(EigenError::CountTooLarge { count: o.count, n });
    }
    if !(o.tolerance > 0.0 && o.tolerance < 1.0) {
        return Err(EigenError::InvalidOption(format!(
            "tolerance {} must be in (0, 1)",
            o.tolerance
        )));
    }
    if o.block_size == 0 || o.block_size > 64 {
        return Err(EigenError::InvalidOption(format!(
            "block size {} must be in 1..=64",
            o.block_size
        )));
    }
    if o.max_iterations == 0 {
        return Err(EigenError::InvalidOption(
            "max_iterations must be positive".into(),
        ));
    }
    if let Some(l) = o.max_eigenvalue {
        if !l.is_finite() {
            return Err(EigenError::InvalidOption(format!(
                "max_eigenvalue {l} is not finite"
            )));
        }
    }
    if let Some(s) = o.shift {
        if !s.is_finite() {
            return Err(EigenError::InvalidOption(format!(
                "shift {s} is not finite"
            )));
        }
    }
    // The first bad column of K, else of M (columns checked in parallel).
    for (name, a) in [("K", k), ("M", m)] {
        let bad = (0..n).into_par_iter().find_first(|&j| {
            a.val_of_col(j).iter().any(|v| !v.is_finite())
                || a.row_idx_of_col_raw(j).iter().any(|&i| i >= n)
        });
        if let Some(j) = bad {
            if a.val_of_col(j).iter().any(|v| !v.is_finite()) {
                return Err(EigenError::NonFinite {
                    matrix: name,
                    column: j,
                });
            }
            return Err(EigenError::Dimension(format!(
                "{name} has a row index out of range in column {j}"
            )));
        }
    }
    Ok(())
}

/// Diagonal entry of column `j` (summing duplicates).
pub(crate) fn diag(a: SparseColMatRef<'_, usize, f64>, j: usize) -> f64 {
    a.row_idx_of_col_raw(j)
        .iter()
        .zip(a.val_of_col(j))
        .filter(|(&i, _)| i == j)
        .map(|(_, &v)| v)
        .sum()
}

/// Number of connected components of the pattern of `K` (union–find).
fn components(k: SparseColMatRef<'_, usize, f64>) -> usize {
    let n = k.nrows();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for j in 0..n {
        // The root of j, kept up to date through the column.
        let mut b = find(&mut parent, j);
        for &i in k.row_idx_of_col_raw(j) {
            let a = find(&mut parent, i);
            if a != b {
                let root = a.min(b);
                parent[a.max(b)] = root;
                b = root;
            }
        }
    }
    (0..n).filter(|&i| find(&mut parent, i) == i).count()
}

/// See [`super::solve`].
pub(crate) fn solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &EigenOptions,
    mut rhs: Option<ExtraRhs<'_>>,
    progress: &mut dyn FnMut(Progress),
) -> Result<EigenSolution, EigenError> {
    let start = Instant::now();
    validate(k, m, options)?;
    let n = k.nrows();
    let mut ratios = {
        let not_positive = |mj: f64| mj.is_nan() || mj <= 0.0;
        if let Some(j) = (0..n)
            .into_par_iter()
            .find_first(|&j| not_positive(diag(m, j)))
        {
            return Err(EigenError::MassNotPositive {
                dof: j,
                value: diag(m, j),
            });
        }
        (0..n)
            .into_par_iter()
            .map(|j| diag(k, j) / diag(m, j))
            .collect::<Vec<f64>>()
    };
    let (_, &mut median, _) = ratios.select_nth_unstable_by(n / 2, f64::total_cmp);
    let lambda_diag = median.abs().max(f64::MIN_POSITIVE);
    let mut stats = EigenStats {
        lambda_diag,
        ..Default::default()
    };
    let par = Par::rayon(0);

    // The part count (a sequential union–find over K) runs beside the
    // analysis, whose sequential stretches (the compression of the pattern,
    // the supernodal structure, the entries in tree order) leave a core idle.
    let (pencil, parts) = rayon::join(|| Pencil::try_new(k, m, options.ordering), || components(k));
    let pencil = pencil?;
    stats.ordering = pencil.ordering();
    stats.symbolic_seconds = pencil.seconds();
    stats.factor_nnz = pencil.factor_nnz();
    progress(Progress::Analysed {
        dofs: n,
        factor_nnz: stats.factor_nnz,
        seconds: pencil.seconds(),
    });

    // Cutoff: the Sturm count below λ_max is the number of wanted modes.
    let mut known_count: Option<(f64, usize)> = None;
    if let Some(lmax) = options.max_eigenvalue {
        let t = Instant::now();
        let (shift, nu) = sturm::negatives_near(&pencil, lmax, par)?;
        stats.factorisations += 1;
        stats.sturm_seconds += t.elapsed().as_secs_f64();
        stats.sturm_count_seconds += t.elapsed().as_secs_f64();
        progress(Progress::SturmCount {
            shift,
            negatives: nu,
        });
        known_count = Some((shift, nu));
    }
    let cap = known_count.map_or(n, |(_, nu)| nu);
    let count = if options.count == 0 { n } else { options.count };
    let target = Target {
        count,
        exclude_rigid: options.exclude_rigid,
        cap,
    };
    if cap == 0 {
        stats.total_seconds = start.elapsed().as_secs_f64();
        let sturm = known_count.map(|(shift, nu)| SturmCheck {
            shift,
            negatives: nu,
            expected: 0,
            passed: nu == 0,
            lower: None,
        });
        return Ok(EigenSolution {
            eigenvalues: vec![],
            modes: Mat::zeros(n, 0),
            residuals: vec![],
            residual_floors: vec![],
            rigid: vec![],
            sturm,
            stats,
        });
    }

    // At most 6 rigid modes per connected part; the block holds them all
    // (up to MAX_RIGID_BLOCK) so that the first block captures the whole
    // rigid eigenspace (a block Krylov space holds at most b copies of an
    // eigenvalue).
    let rigid_guess = 6 * parts;
    let b = options
        .block_size
        .max(rigid_guess.min(MAX_RIGID_BLOCK))
        .min(n);
    stats.block_size = b;
    let mut cfg = Config {
        block: b,
        tolerance: options.tolerance,
        max_cycles: options.max_iterations,
        max_basis: options.max_basis,
        seed: options.seed,
        order: Order::Largest,
        par,
        lambda_diag,
        rigid_tolerance: options.rigid_tolerance,
        known: options
            .rigid_modes
            .as_ref()
            .map(|r| super::deflate::prepare(k, m, r.as_ref(), lambda_diag))
            .transpose()?,
    };
    let nev0 = (if options.exclude_rigid {
        count.saturating_add(rigid_guess)
    } else {
        count
    })
    .min(cap)
    .min(n);
    let use_dense = lanczos::basis_size(nev0, b) + b > n;

    let concurrent = options.sturm_check
        && options.shift.is_none()
        && known_count.is_none()
        && room_for_sturm_count(
            &pencil,
            n * (lanczos::preferred_basis(nev0, b, n, cfg.max_basis) + b),
        );
    let pencil = &pencil;
    std::thread::scope(|scope| {
        let mut pending = None;
        let output = if use_dense {
            if n > DENSE_LIMIT {
                return Err(EigenError::Capacity);
            }
            stats.dense = true;
            let shift = options.shift.unwrap_or(0.0);
            if options.shift.is_some() {
                cfg.order = Order::Magnitude;
            }
            stats.shift = shift;
            let t = Instant::now();
            let out = dense::dense_solve(k, m, &cfg, shift, target, &mut stats)?;
            stats.ritz_seconds += t.elapsed().as_secs_f64();
            out
        } else {
            // The Sturm count at a predicted σ' runs on a second thread
            // during the last Lanczos cycles (when memory allows, see
            // `room_for_sturm_count`; the prediction is made in `lanczos`).
            // It has a thread pool of its own, as large as the iteration's:
            // the system shares the cores between the two (the iteration's
            // products would otherwise queue behind long supernode tasks), and
            // the count has all of them once the iteration has ended.
            let mut predict = |shift: f64| {
                if concurrent && pending.is_none() {
                    pending = Some(scope.spawn(move || {
                        let t = Instant::now();
                        let threads = rayon::current_num_threads();
                        let count =
                            match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                                Ok(pool) => pool.install(|| {
                                    sturm::negatives_near(pencil, shift, Par::rayon(threads))
                                }),
                                Err(_) => sturm::negatives_near(pencil, shift, Par::Seq),
                            };
                        (count, t.elapsed().as_secs_f64())
                    }));
                }
            };
            lanczos_with_shift(
                k,
                m,
                pencil,
                options,
                &mut cfg,
                target,
                rigid_guess,
                &mut stats,
                progress,
                &mut predict,
                rhs.as_mut(),
            )?
        };

        if let Some(w) = &output.warning {
            stats.warnings.push(w.clone());
        }
        // Sort ascending, classify, select.
        let mut idx: Vec<usize> = (0..output.res.lambda.len()).collect();
        idx.sort_by(|&a, &c| output.res.lambda[a].total_cmp(&output.res.lambda[c]));
        let lam_sorted: Vec<f64> = idx.iter().map(|&i| output.res.lambda[i]).collect();
        let (rigid_all, _) = classify_rigid(&lam_sorted, lambda_diag, options.rigid_tolerance);
        let mut chosen = Vec::new();
        let mut elastic = 0;
        for (pos, &i) in idx.iter().enumerate() {
            if rigid_all[pos] && options.exclude_rigid {
                chosen.push((i, true));
            } else if elastic < count {
                chosen.push((i, rigid_all[pos]));
                elastic += 1;
            }
        }
        let mut modes = Mat::zeros(n, chosen.len());
        let mut eigenvalues = Vec::new();
        let mut residuals = Vec::new();
        let mut floors = Vec::new();
        let mut rigid = Vec::new();
        for (c, &(i, r)) in chosen.iter().enumerate() {
            let col = output.vectors.col(i);
            let (mut big, mut at) = (0.0f64, 0usize);
            for row in 0..n {
                if col[row].abs() > big {
                    big = col[row].abs();
                    at = row;
                }
            }
            let sign = if col[at] < 0.0 { -1.0 } else { 1.0 };
            for row in 0..n {
                modes[(row, c)] = sign * col[row];
            }
            eigenvalues.push(output.res.lambda[i]);
            residuals.push(output.res.residuals[i]);
            floors.push(output.res.floors[i]);
            rigid.push(r);
        }

        let sturm = if options.sturm_check && !eigenvalues.is_empty() {
            let t = Instant::now();
            let next = if chosen.len() < lam_sorted.len() {
                Some(lam_sorted[chosen.len()])
            } else {
                output.next.map(|(l, _)| l)
            };
            let window = cfg.order == Order::Magnitude;
            let reuse = known_count.filter(|_| cap == chosen.len() && !window);
            let floor = 1e-10 * lambda_diag;
            let last = eigenvalues
                .iter()
                .cloned()
                .fold(f64::NEG_INFINITY, f64::max);
            let joined = pending.take().and_then(|h| h.join().ok());
            if let Some((_, seconds)) = &joined {
                stats.sturm_count_seconds += seconds;
            }
            let predicted = joined.and_then(|(count, _)| count.ok());
            let concurrent_verdict = predicted
                .filter(|&(shift, _)| shift > last && !window)
                .and_then(|(shift, nu)| {
                    let expected = eigenvalues.iter().filter(|&&l| l < shift).count();
                    (nu == expected).then_some(SturmCheck {
                        shift,
                        negatives: nu,
                        expected,
                        passed: true,
                        lower: None,
                    })
                });
            if predicted.is_some() {
                stats.factorisations += 1;
            }
            let check = match concurrent_verdict {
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
                    let check = sturm::check_with(
                        pencil,
                        &eigenvalues,
                        next,
                        window,
                        reuse,
                        floor,
                        par,
                        &mut |p| progress(p),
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
                    // The modes are good; only the proof is missing.
                    stats.warnings.push(format!("Sturm check not done: {e}"));
                    None
                }
            }
        } else {
            known_count.map(|(shift, nu)| {
                let below = eigenvalues.iter().filter(|&&l| l < shift).count();
                SturmCheck {
                    shift,
                    negatives: nu,
                    expected: below,
                    passed: nu == below,
                    lower: None,
                }
            })
        };
        stats.total_seconds = start.elapsed().as_secs_f64();
        Ok(EigenSolution {
            eigenvalues,
            modes,
            residuals,
            residual_floors: floors,
            rigid,
            sturm,
            stats,
        })
    })
}

/// Extra right-hand sides solved with the shift-invert factor, and whether
/// they were (see [`super::solve_with_rhs`]).
pub(crate) type ExtraRhs<'a> = (MatMut<'a, f64>, &'a mut bool);

/// Whether the Sturm count fits comfortably in memory beside the iteration:
/// the iteration's factor, its basis `V` and `M V` (`basis` entries each),
/// and the count's estimate ([`Pencil::negative_pivots_memory`]) below 80 % of
/// `MemAvailable` (read before the iteration allocates).
fn room_for_sturm_count(pencil: &Pencil, basis: usize) -> bool {
    let need = 8.0 * (pencil.factor_nnz() + 2 * basis) as f64
        + pencil.negative_pivots_memory(rayon::current_num_threads());
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
    });
    available.is_some_and(|kb| need < 0.8 * kb * 1024.0)
}

/// Factorises at the shift (automatic or given; an automatic shift whose
/// `LLᵀ` fails is moved down 100× up to three times) and runs the Lanczos
/// iteration.
#[allow(clippy::too_many_arguments)]
fn lanczos_with_shift(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    pencil: &Pencil,
    options: &EigenOptions,
    cfg: &mut Config,
    target: Target,
    rigid_guess: usize,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
    predict: &mut dyn FnMut(f64),
    rhs: Option<&mut ExtraRhs<'_>>,
) -> Result<lanczos::Output, EigenError> {
    let par = cfg.par;
    let mut auto_attempts = 0;
    let mut sigma = options
        .shift
        .unwrap_or(-AUTO_SHIFT_FRACTION * stats.lambda_diag);
    let factor = loop {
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
                break f;
            }
            Err(SparseError::NotPositiveDefinite { .. }) if options.shift.is_some() => {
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
                cfg.order = Order::Magnitude;
                break f;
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
    };
    stats.shift = sigma;
    if let Some((b, solved)) = rhs {
        // `K⁻¹ B` with the same factor (σ = 0, LLᵀ only: see `solve_with_rhs`).
        if sigma == 0.0 && factor.kind() == FactorKind::Llt {
            let t = Instant::now();
            factor.solve_in_place(b.as_mut(), par);
            stats.solve_seconds += t.elapsed().as_secs_f64();
            **solved = true;
        }
    }
    let mut counters = Counters::default();
    let result = lanczos::run(
        k,
        m,
        &factor,
        cfg,
        target,
        rigid_guess,
        &mut counters,
        progress,
        predict,
    );
    absorb(stats, &counters);
    let out = match result {
        Err(EigenError::Capacity) if k.nrows() <= DENSE_LIMIT => {
            stats.dense = true;
            dense::dense_solve(k, m, cfg, sigma, target, stats)?
        }
        other => other?,
    };
    Ok(out)
}

pub(crate) fn absorb(stats: &mut EigenStats, c: &Counters) {
    stats.block_solves += c.block_solves;
    stats.rhs_solved += c.rhs_solved;
    stats.spmm_columns += c.spmm_columns;
    stats.cycles += c.cycles;
    stats.second_passes += c.second_passes;
    stats.deflations += c.deflations;
    stats.purifications += c.purifications;
    stats.refinements += c.refinements;
    stats.solve_seconds += c.solve_seconds;
    stats.ortho_seconds += c.ortho_seconds;
    stats.spmm_seconds += c.spmm_seconds;
    stats.gs_seconds += c.gs_seconds;
    stats.restart_seconds += c.restart_seconds;
    stats.ritz_seconds += c.ritz_seconds;
}
