//! Craig–Bampton and Guyan bases.
//!
//! The retained coordinates `z` of the constrained model split into the
//! boundary `b` (the interface master DOFs left by the reference condition)
//! and the interior `i`. The basis is
//!
//! ```text
//! V = [ Ψ_i  Φ_n ]      Ψ_i = −K_ii⁻¹ K_ib   (static constraint modes)
//!     [ I    0   ]      K_ii Φ_n = M_ii Φ_n Λ_n (fixed-interface normal modes)
//! ```
//!
//! * `K_ii` is factorised once (supernodal `LLᵀ`): the fixed-interface
//!   Lanczos solve runs at σ = 0 and solves all boundary columns of Ψ with
//!   its factor ([`eigen::solve_with_rhs`]); only Guyan (no normal modes) and
//!   the dense path of tiny interiors factorise on their own. The reduced stiffness of the constraint
//!   modes is the Schur complement `K_bb + K_bi Ψ_i`, formed one-sided (the
//!   two-sided `Vᵀ K V` adds `Ψᵀ(K_ib + K_ii Ψ)`, zero in exact arithmetic
//!   but a sum of rounding noise over the interior); so Guyan condensation
//!   reproduces the full model's static stiffness at the interfaces to the
//!   accuracy the full model itself is determined with. (One step of
//!   iterative refinement of `Ψ` was measured to change nothing and is not
//!   done.)
//! * `Φ_n`: the lowest `n` (or all below `f_max`) modes of
//!   `(K_ii, M_ii)` by the Lanczos solver (a cutoff below the first of them
//!   is an error, not a silent Guyan basis). Guyan: `n = 0`. The solver's
//!   Sturm check is off unless asked for (`sturm_check`): it costs one more
//!   factorisation, and these modes only enrich the Rayleigh–Ritz basis.
//! * **orthonormalize** (default): the reduced eigenproblem
//!   `(VᵀK_zV) x = λ (VᵀM_zV) x` is solved densely and the basis replaced by
//!   `V X`: M-orthonormal, K-diagonal; its `λ` are the reduced frequencies.
//!   Otherwise the basis is `V` itself (kinds `Constraint`, `FixedInterface`).
//! * **free-floating** bodies (reference `free`): the constraint modes
//!   contain the rigid-body modes exactly (`K r = 0` ⇒ `r_i = −K_ii⁻¹ K_ib r_b`),
//!   so the reduced problem has six zero eigenvalues. They are dropped
//!   (reported in `dropped_rigid_hz`), the rest is projected M-orthogonal to
//!   the exact rigid modes and re-orthonormalised (mean axes). This requires
//!   `orthonormalize`.
//! * **clamped**: the clamped interface's master DOFs are not coordinates
//!   at all, so they are in neither set.
//! * **stiffening**: the loads of the unit load cases are solved with the
//!   same factor of `K_ii`, beside `Ψ_i`, and completed through the Schur
//!   complement ([`super::stiffening`]).

use super::basis::{Basis, ModeInfo, ModeKind};
use super::dense::{mul, rigid_complement, ritz, triple};
use super::error::ReduceError;
use super::modal::lowest_hz;
use super::model::{ConstrainedModel, DofKind};
use super::report::{ReduceProgress, ReductionReport};
use super::sparse::{project, submatrix, symmetrize};
use super::spec::{Method, ReductionConfig, Reference};
use super::stiffening::{self, Condensation, Loads, StaticSolution};
use crate::eigen::{self, eigenvalue_of_hz, frequency_hz, EigenOptions};
use crate::mesh::Mesh;
use crate::sparse::{solve_spd, SparseError};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::{Accum, Mat, MatMut, MatRef, Par};
use std::time::Instant;

/// Builds the Craig–Bampton (or Guyan) basis in retained coordinates, in
/// the steps of the module documentation: partition, fixed-interface
/// modes, constraint modes, reduced matrices, orthonormalisation.
pub(crate) fn basis(
    mesh: &Mesh,
    model: &ConstrainedModel,
    config: &ReductionConfig,
    statics: Option<Loads>,
    report: &mut ReductionReport,
    progress: &mut dyn FnMut(ReduceProgress),
) -> Result<(Basis, Option<StaticSolution>), ReduceError> {
    let split = Partition::new(model, config)?;
    let nb = split.boundary.len();
    report.boundary_dofs = nb;
    let Blocks { k_ii, m_ii, k_ib } = Blocks::new(model, &split);

    // Right-hand sides of the static constraint modes, Ψ_i = −K_ii⁻¹ K_ib,
    // then the interior rows of the stiffening loads.
    let extra = statics.as_ref().map_or(0, |l| l.loads.ncols());
    let mut psi = negated(k_ib.as_ref(), extra);
    if let Some(l) = &statics {
        for (k, &z) in split.interior.iter().enumerate() {
            for j in 0..extra {
                psi[(k, nb + j)] = l.loads[(z, j)];
            }
        }
    }

    // Fixed-interface normal modes at σ = 0; the same LLᵀ of K_ii solves Ψ.
    let normal = normal_modes(
        k_ii.as_ref(),
        m_ii.as_ref(),
        config,
        psi.as_mut(),
        report,
        progress,
    )?;
    let psi_solved = normal.psi_solved;

    // Static constraint modes: own factorisation only when the eigen solve
    // made none (Guyan, or the dense path of a small interior).
    progress(ReduceProgress::Stage {
        stage: "constraint modes",
    });
    let t = Instant::now();
    if !psi_solved {
        solve_spd(k_ii.as_ref(), psi.as_mut(), Par::rayon(0)).map_err(|source| match source {
            SparseError::NotPositiveDefinite { .. } => not_restrained(),
            source => ReduceError::Factorisation(format!("constraint modes: {source}")),
        })?;
    }
    let w = psi.as_ref().subcols(nb, extra).to_owned();
    let psi = psi.as_ref().subcols(0, nb).to_owned();
    let schur = schur_complement(model, &split.boundary, k_ib.as_ref(), psi.as_ref());
    let statics = match statics {
        Some(loads) => {
            let c = Condensation {
                boundary: &split.boundary,
                interior: &split.interior,
                k_ib: k_ib.as_ref(),
                psi: psi.as_ref(),
                schur: &schur,
            };
            let free = config.reference == Reference::Free;
            Some(stiffening::condensed_solution(
                mesh,
                model,
                free,
                &c,
                w.as_ref(),
                loads,
            )?)
        }
        None => None,
    };
    drop((w, k_ib));
    report.timing("constraint modes", t.elapsed().as_secs_f64());

    report.normal_mode_hz = normal.lambda.iter().map(|&l| frequency_hz(l)).collect();
    let k_r = reduced_stiffness(&schur, k_ii.as_ref(), normal.phi.as_ref());
    drop(k_ii);
    drop(m_ii);

    let t = Instant::now();
    let v = split.vectors(psi, normal.phi);
    let m_r = project(model.mass.as_ref(), v.as_ref());
    report.timing("reduced matrices", t.elapsed().as_secs_f64());
    let reduced = Reduced { v, k_r, m_r };
    if !config.orthonormalize {
        return Ok((reduced.into_basis(model, &split.boundary), statics));
    }
    progress(ReduceProgress::Stage {
        stage: "orthonormalize",
    });
    Ok((
        orthonormalize(mesh, model, config, reduced, report)?,
        statics,
    ))
}

/// The retained coordinates `z` split into the boundary `b` (the master
/// DOFs left by the reference condition) and the interior `i`.
struct Partition {
    /// Boundary coordinates, ascending.
    boundary: Vec<usize>,
    /// Interior coordinates, ascending.
    interior: Vec<usize>,
    /// Index of each coordinate in `interior` (`usize::MAX`: boundary).
    interior_index: Vec<usize>,
}

impl Partition {
    /// The partition of the model's coordinates; no boundary is an error.
    fn new(model: &ConstrainedModel, config: &ReductionConfig) -> Result<Partition, ReduceError> {
        let nz = model.dof_count();
        let boundary = model.boundary();
        if boundary.is_empty() {
            return Err(ReduceError::Invalid(format!(
                "{} needs at least one interface whose master DOFs are not all fixed by the reference condition",
                config.method.name()
            )));
        }
        let mut new_index = vec![usize::MAX; nz];
        let mut interior = Vec::with_capacity(nz - boundary.len());
        let mut is_boundary = vec![false; nz];
        for &j in &boundary {
            is_boundary[j] = true;
        }
        for j in 0..nz {
            if !is_boundary[j] {
                new_index[j] = interior.len();
                interior.push(j);
            }
        }
        Ok(Partition {
            boundary,
            interior,
            interior_index: new_index,
        })
    }

    /// `V = [Ψ_i Φ_n; I 0]` in retained coordinates (nz × (nb + nn)):
    /// interior rows from `Ψ_i` and `Φ_n`, boundary rows the identity on
    /// the constraint modes.
    fn vectors(&self, psi: Mat<f64>, phi_n: Mat<f64>) -> Mat<f64> {
        let (nz, nb, nn) = (
            self.interior_index.len(),
            self.boundary.len(),
            phi_n.ncols(),
        );
        let mut bpos = vec![usize::MAX; nz];
        for (c, &j) in self.boundary.iter().enumerate() {
            bpos[j] = c;
        }
        Mat::from_fn(nz, nb + nn, |r, c| match self.interior_index[r] {
            usize::MAX => f64::from(u8::from(c == bpos[r])),
            i if c < nb => psi[(i, c)],
            i => phi_n[(i, c - nb)],
        })
    }
}

/// The blocks of `K_z`, `M_z` on the partition.
struct Blocks {
    /// `K_ii`.
    k_ii: SparseColMat<usize, f64>,
    /// `M_ii`.
    m_ii: SparseColMat<usize, f64>,
    /// `K_ib`.
    k_ib: SparseColMat<usize, f64>,
}

impl Blocks {
    fn new(model: &ConstrainedModel, split: &Partition) -> Blocks {
        let (new_index, interior, ni) =
            (&split.interior_index, &split.interior, split.interior.len());
        Blocks {
            k_ii: submatrix(model.stiffness.as_ref(), new_index, ni, interior),
            m_ii: submatrix(model.mass.as_ref(), new_index, ni, interior),
            k_ib: submatrix(model.stiffness.as_ref(), new_index, ni, &split.boundary),
        }
    }
}

/// `−A` as a dense matrix, with `extra` more (zero) columns.
fn negated(a: SparseColMatRef<'_, usize, f64>, extra: usize) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(a.nrows(), a.ncols() + extra);
    for c in 0..a.ncols() {
        for (&r, &v) in a.row_idx_of_col_raw(c).iter().zip(a.val_of_col(c)) {
            out[(r, c)] -= v;
        }
    }
    out
}

/// The fixed-interface normal modes `K_ii Φ_n = M_ii Φ_n Λ_n`.
struct NormalModes {
    /// `Λ_n`, ascending.
    lambda: Vec<f64>,
    /// `Φ_n` (ni × nn), M_ii-orthonormal.
    phi: Mat<f64>,
    /// The eigen solve's factor of `K_ii` also solved `Ψ_i` in place.
    psi_solved: bool,
}

/// The lowest `n` (or all below `f_max`) modes of `(K_ii, M_ii)` by the
/// Lanczos solver at σ = 0, whose factor of `K_ii` also solves the
/// right-hand sides `psi` when it can; none for Guyan.
fn normal_modes(
    k_ii: SparseColMatRef<'_, usize, f64>,
    m_ii: SparseColMatRef<'_, usize, f64>,
    config: &ReductionConfig,
    mut psi: MatMut<'_, f64>,
    report: &mut ReductionReport,
    progress: &mut dyn FnMut(ReduceProgress),
) -> Result<NormalModes, ReduceError> {
    let ni = k_ii.nrows();
    let count = config.mode_count();
    if config.method == Method::Guyan || (count == 0 && config.fmax.is_none()) {
        return Ok(NormalModes {
            lambda: Vec::new(),
            phi: Mat::zeros(ni, 0),
            psi_solved: false,
        });
    }
    let stage = "fixed-interface modes";
    progress(ReduceProgress::Stage { stage });
    let t = Instant::now();
    if count > ni {
        return Err(ReduceError::Invalid(format!(
            "{count} normal modes requested but the interior has {ni} DOFs"
        )));
    }
    let options = EigenOptions {
        count,
        max_eigenvalue: config.fmax.map(eigenvalue_of_hz),
        shift: Some(0.0),
        sturm_check: config.sturm_check(),
        ..Default::default()
    };
    let (sol, solved) = eigen::solve_with_rhs(
        k_ii.as_ref(),
        m_ii.as_ref(),
        &options,
        psi.as_mut(),
        &mut |p| progress(ReduceProgress::Eigen { stage, progress: p }),
    )
    .map_err(|source| match source {
        eigen::EigenError::NotPositiveDefinite { .. } | eigen::EigenError::Factorisation { .. } => {
            not_restrained()
        }
        source => ReduceError::Eigen { stage, source },
    })?;
    report.record_eigen(stage, &sol);
    report.timing(stage, t.elapsed().as_secs_f64());
    if sol.eigenvalues.is_empty() {
        // A cutoff below the first normal mode: say so rather than
        // return a Guyan basis that was not asked for.
        return Err(match config.fmax {
            Some(fmax) => ReduceError::BelowCutoff {
                what: "fixed-interface normal mode",
                fmax,
                lowest_hz: lowest_hz(k_ii.as_ref(), m_ii.as_ref(), false),
            },
            None => {
                ReduceError::Numerical("the eigen solver returned no fixed-interface mode".into())
            }
        });
    }
    Ok(NormalModes {
        lambda: sol.eigenvalues.clone(),
        phi: sol.modes,
        psi_solved: solved,
    })
}

/// The reduced stiffness of the constraint modes, one-sided (no
/// `Ψᵀ K_ii Ψ`): the Schur complement `K_bb + K_bi Ψ_i`.
fn schur_complement(
    model: &ConstrainedModel,
    boundary: &[usize],
    k_ib: SparseColMatRef<'_, usize, f64>,
    psi: MatRef<'_, f64>,
) -> Mat<f64> {
    let nb = boundary.len();
    let k_bb = Mat::from_fn(nb, nb, |r, c| entry(model, boundary[r], boundary[c]));
    let mut schur = k_bb;
    sparse_dense_matmul(
        schur.as_mut(),
        Accum::Add,
        k_ib.transpose(),
        psi,
        1.0,
        Par::rayon(0),
    );
    symmetrize(&schur)
}

/// `K_r = [[K_bb + K_bi Ψ, 0], [0, Φ_nᵀ K_ii Φ_n]]`: the coupling
/// `Ψᵀ K Φ_n = (K_ib + K_ii Ψ)ᵀ Φ_n` is the static residual, zero by
/// construction.
fn reduced_stiffness(
    schur: &Mat<f64>,
    k_ii: SparseColMatRef<'_, usize, f64>,
    phi_n: MatRef<'_, f64>,
) -> Mat<f64> {
    let (nb, nn) = (schur.nrows(), phi_n.ncols());
    let k_nn = project(k_ii, phi_n);
    let mut k_r = Mat::<f64>::zeros(nb + nn, nb + nn);
    k_r.as_mut().submatrix_mut(0, 0, nb, nb).copy_from(schur);
    k_r.as_mut().submatrix_mut(nb, nb, nn, nn).copy_from(&k_nn);
    k_r
}

/// The basis `V` and its reduced matrices `K_r = Vᵀ K_z V` (one-sided in
/// the constraint block) and `M_r = Vᵀ M_z V`.
struct Reduced {
    v: Mat<f64>,
    k_r: Mat<f64>,
    m_r: Mat<f64>,
}

impl Reduced {
    /// `V` itself as the basis: constraint modes (one per boundary
    /// coordinate) then fixed-interface modes, frequencies `√(k_jj / m_jj) / 2π`.
    fn into_basis(self, model: &ConstrainedModel, boundary: &[usize]) -> Basis {
        let Reduced { v, k_r, m_r } = self;
        let nb = boundary.len();
        let nn = v.ncols() - nb;
        let mut info = Vec::with_capacity(nb + nn);
        for (c, &j) in boundary.iter().enumerate() {
            let DofKind::Master { interface, dof } = model.dofs[j] else {
                unreachable!("boundary DOFs are master DOFs")
            };
            info.push(ModeInfo {
                frequency_hz: frequency_hz(k_r[(c, c)] / m_r[(c, c)]),
                kind: ModeKind::Constraint {
                    interface: model.interfaces[interface].name.clone(),
                    dof: dof as usize,
                },
            });
        }
        for c in nb..nb + nn {
            info.push(ModeInfo {
                frequency_hz: frequency_hz(k_r[(c, c)] / m_r[(c, c)]),
                kind: ModeKind::FixedInterface,
            });
        }
        Basis {
            vectors: v,
            info,
            stiffness: k_r,
            mass: m_r,
        }
    }
}

/// The reduced eigenproblem `K_r x = λ M_r x` solved densely and the basis
/// replaced by `V X`: M-orthonormal, K-diagonal. A free body drops its six
/// rigid-body modes and is projected M-orthogonal to the exact ones (mean
/// axes).
fn orthonormalize(
    mesh: &Mesh,
    model: &ConstrainedModel,
    config: &ReductionConfig,
    reduced: Reduced,
    report: &mut ReductionReport,
) -> Result<Basis, ReduceError> {
    let Reduced { v, k_r, m_r } = reduced;
    let free = config.reference == Reference::Free;
    let t = Instant::now();
    let (mut lambda, x, mut k_ff, mut m_ff) = ritz(&k_r, &m_r)?;
    let vectors = if free {
        if lambda.len() <= 6 {
            return Err(ReduceError::Invalid(format!(
                "the free-floating {} basis has {} vectors, all rigid-body modes; add interfaces or normal modes",
                config.method.name(),
                lambda.len()
            )));
        }
        // The six lowest are the rigid-body modes (λ ≈ 0 to rounding).
        if lambda[5].abs() > 1e-6 * lambda[6].abs() {
            report.warnings.push(format!(
                "the 6th reduced eigenvalue {:.3e} is not small against the 7th {:.3e}; rigid-body separation is poor",
                lambda[5], lambda[6]
            ));
        }
        report.dropped_rigid_hz = lambda[..6].iter().map(|&l| frequency_hz(l.abs())).collect();
        // Project out the exact rigid modes in V-coordinates:
        // P = V X_e − R C (see dense::rigid_complement).
        let xe = x.as_ref().subcols(6, lambda.len() - 6);
        let r = model.rigid_modes(mesh);
        let (c, m_p) = rigid_complement(model.mass.as_ref(), r.as_ref(), v.as_ref(), &m_r, xe)?;
        // K R = 0: the stiffness of P is X_eᵀ K_r X_e.
        let k_p = triple(xe, &k_r);
        let (l2, y, k2, m2) = ritz(&k_p, &m_p)?;
        (lambda, k_ff, m_ff) = (l2, k2, m2);
        let mut out = mul(v.as_ref(), mul(xe, y.as_ref()).as_ref());
        faer::linalg::matmul::matmul(
            out.as_mut(),
            faer::Accum::Add,
            r.as_ref(),
            mul(c.as_ref(), y.as_ref()).as_ref(),
            -1.0,
            Par::rayon(0),
        );
        out
    } else {
        mul(v.as_ref(), x.as_ref())
    };
    report.timing("orthonormalize", t.elapsed().as_secs_f64());
    let info = lambda
        .iter()
        .map(|&l| ModeInfo {
            frequency_hz: frequency_hz(l),
            kind: ModeKind::Elastic,
        })
        .collect();
    Ok(Basis {
        vectors,
        info,
        stiffness: k_ff,
        mass: m_ff,
    })
}

/// `K_ii` singular or indefinite: the interfaces do not hold the part.
fn not_restrained() -> ReduceError {
    ReduceError::Factorisation(
        "K_ii is not positive definite: the part is not fully restrained when all interface masters are fixed".into(),
    )
}

/// `K_z[i, j]` (summing duplicates).
fn entry(model: &ConstrainedModel, i: usize, j: usize) -> f64 {
    let k = model.stiffness.as_ref();
    k.row_idx_of_col_raw(j)
        .iter()
        .zip(k.val_of_col(j))
        .filter(|(&r, _)| r == i)
        .map(|(_, &v)| v)
        .sum()
}
