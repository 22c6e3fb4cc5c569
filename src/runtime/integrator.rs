//! Generalised-α on the index-3 system (Arnold & Brüls 2007, *Convergence
//! of the generalized-α scheme for constrained mechanical systems*; Chung &
//! Hulbert 1993 parameters), fixed step, Newton iterations on the dense
//! system with the scaling of Bottasso, Bauchau & Cardona (2007).
//!
//! With the spectral radius at infinite frequency `ρ∞ ∈ [0, 1]`:
//! `α_m = (2ρ∞ − 1)/(ρ∞ + 1)`, `α_f = ρ∞/(ρ∞ + 1)`, `γ = ½ + α_f − α_m`,
//! `β = ¼ (γ + ½)²`. Per step, with the acceleration-like variable `a`:
//!
//! ```text
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n
//! q_{n+1} = q_n + h q̇_n + h² (½ − β) a_n + h² β a_{n+1}
//! q̇_{n+1} = q̇_n + h (1 − γ) a_n + h γ a_{n+1}
//! M(q) q̈ + C_qᵀ λ = Q(q, q̇, t),   C(q, t) = 0      at t_{n+1}
//! ```
//!
//! Newton on `(Δq, Δλ̃)` with `q̇ += γ' Δq`, `q̈ += β' Δq`,
//! `β' = (1 − α_m)/(β h² (1 − α_f))`, `γ' = γ/(β h)`, on the scaled system
//!
//! ```text
//! [ βh² (β'M + γ'D + K + ∂g/∂q) + ∂(C_qᵀλ̃)/∂q   C_qᵀ ] [Δq ]     [ βh² r + ... ]
//! [ C_q                                            0   ] [Δλ̃]  = −[ C           ]
//! ```
//!
//! with `λ̃ = βh² λ`, so that the matrix stays O(1) as h → 0. The matrix is
//! kept (modified Newton) until an iteration contracts by less than a factor
//! 4, then rebuilt at the current iterate. The non-linear part `∂g/∂q`
//! (inertia, gravity, loads, constraint reactions) is by finite differences.

use super::linalg::DenseLu;
use super::system::System;
use faer::reborrow::ReborrowMut;
use faer::Mat;
use std::fmt;

/// Generalised-α coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenAlpha {
    /// α_m.
    pub alpha_m: f64,
    /// α_f.
    pub alpha_f: f64,
    /// β.
    pub beta: f64,
    /// γ.
    pub gamma: f64,
}

impl GenAlpha {
    /// Chung–Hulbert parameters for spectral radius `ρ∞ ∈ [0, 1]`.
    pub fn from_rho_inf(rho: f64) -> Self {
        let alpha_m = (2.0 * rho - 1.0) / (rho + 1.0);
        let alpha_f = rho / (rho + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        GenAlpha { alpha_m, alpha_f, beta: 0.25 * (gamma + 0.5) * (gamma + 0.5), gamma }
    }
}

/// Integrator options.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Time step h [s].
    pub step: f64,
    /// Spectral radius at infinite frequency ρ∞ ∈ [0, 1].
    pub rho_inf: f64,
    /// Newton tolerance: the residual of the equations of motion, each row
    /// times its coordinate's scale (virtual work of a characteristic
    /// displacement), relative to the largest such magnitude of its terms.
    pub newton_tol: f64,
    /// Newton tolerance on the constraint residual (max |C|, metres for
    /// positions, radians for orientations).
    pub constraint_tol: f64,
    /// Maximum Newton iterations per step (per Jacobian).
    pub max_iterations: usize,
    /// Rebuild the Newton matrix at every iteration (full Newton).
    pub full_newton: bool,
    /// Stop as soon as the contraction of the last iteration (or, for the
    /// first, of the previous step) predicts a residual within the
    /// tolerances, saving the final residual evaluation.
    pub estimate_convergence: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { step: 1e-3, rho_inf: 0.8, newton_tol: 1e-8, constraint_tol: 1e-12, max_iterations: 25, full_newton: false, estimate_convergence: true }
    }
}

/// Simulation state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time [s].
    pub t: f64,
    /// Coordinates q.
    pub q: Vec<f64>,
    /// Velocities q̇.
    pub v: Vec<f64>,
    /// Accelerations q̈.
    pub qdd: Vec<f64>,
    /// Lagrange multipliers λ (constraint forces in the units of `C_qᵀλ`).
    pub lambda: Vec<f64>,
}

/// Counters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Steps taken.
    pub steps: usize,
    /// Newton iterations (residual evaluations in Newton).
    pub iterations: usize,
    /// Newton matrix factorisations.
    pub jacobians: usize,
    /// Largest number of iterations in one step.
    pub max_step_iterations: usize,
}

/// A failure of the integrator.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// Newton did not converge.
    NoConvergence {
        /// Time of the step that failed [s].
        t: f64,
        /// Iterations done.
        iterations: usize,
        /// Residual of the equations of motion relative to its terms (see
        /// [`Options::newton_tol`]) at the last iterate.
        residual: f64,
        /// Max |C| at the last iterate.
        constraint: f64,
    },
    /// The Newton matrix is singular (redundant or missing constraints, a
    /// massless direction) or not finite.
    Singular {
        /// Time [s].
        t: f64,
        /// Smallest relative pivot.
        pivot_ratio: f64,
    },
    /// The initial conditions cannot be made consistent with the constraints.
    Initial(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::NoConvergence { t, iterations, residual, constraint } => write!(
                f,
                "Newton iteration did not converge at t = {t:.9} s after {iterations} iterations: \
                 relative residual of the equations of motion {residual:.3e}, constraint residual {constraint:.3e} \
                 (try a smaller step, a smaller rho_inf, or check the model)"
            ),
            SimError::Singular { t, pivot_ratio } => write!(
                f,
                "singular Newton matrix at t = {t:.9} s (smallest relative pivot {pivot_ratio:.2e}): redundant joints, \
                 an unconstrained massless direction or non-finite values"
            ),
            SimError::Initial(m) => write!(f, "inconsistent initial conditions: {m}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Generalised-α integrator of a [`System`].
pub struct Integrator {
    /// The system.
    pub sys: System,
    /// Current state.
    pub state: State,
    /// Options.
    pub opts: Options,
    /// Coefficients.
    pub coef: GenAlpha,
    /// Counters.
    pub stats: Stats,
    /// Largest weighted correction of the initial positions and velocities.
    pub initial_correction: (f64, f64),
    acc: Vec<f64>,
    t0: f64,
    theta: f64,
    lu: DenseLu,
    have_matrix: bool,
    scales: Vec<f64>,
    r: Vec<f64>,
    r0: Vec<f64>,
    rfd: Vec<f64>,
    rhs: Vec<f64>,
    c: Vec<f64>,
    cq: Mat<f64>,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| if x.is_nan() { f64::INFINITY } else { m.max(x.abs()) })
}

impl Integrator {
    /// Prepares the integration from `state.q`, `state.v` at `state.t`:
    /// normalises the Euler parameters, projects positions and velocities
    /// onto the constraints (least weighted change; velocities in the
    /// kinetic-energy metric) and solves for consistent accelerations and
    /// multipliers.
    pub fn new(sys: System, mut state: State, opts: Options) -> Result<Self, SimError> {
        if !(opts.step > 0.0 && opts.step.is_finite()) {
            return Err(SimError::Initial(format!("step {} must be positive", opts.step)));
        }
        if !(0.0..=1.0).contains(&opts.rho_inf) {
            return Err(SimError::Initial(format!("rho_inf {} must be in [0, 1]", opts.rho_inf)));
        }
        let nq = sys.nq();
        let nc = sys.nc();
        if state.q.len() != nq || state.v.len() != nq {
            return Err(SimError::Initial(format!("state has {} coordinates, the system {nq}", state.q.len())));
        }
        for b in &sys.bodies {
            let o = b.offset + 3;
            let n = state.q[o..o + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
            state.q[o..o + 4].iter_mut().for_each(|x| *x /= n);
        }
        state.qdd = vec![0.0; nq];
        state.lambda = vec![0.0; nc];
        let n = nq + nc;
        let mut it = Integrator {
            scales: sys.coordinate_scales(),
            sys,
            state,
            coef: GenAlpha::from_rho_inf(opts.rho_inf),
            opts,
            stats: Stats::default(),
            initial_correction: (0.0, 0.0),
            acc: vec![0.0; nq],
            t0: 0.0,
            theta: 1.0,
            lu: DenseLu::new(n),
            have_matrix: false,
            r: vec![0.0; nq],
            r0: vec![0.0; nq],
            rfd: vec![0.0; nq],
            rhs: vec![0.0; n],
            c: vec![0.0; nc],
            cq: Mat::zeros(nc, nq),
        };
        it.t0 = it.state.t;
        it.initialise()?;
        Ok(it)
    }

    fn weighted(&self, dq: &[f64]) -> f64 {
        dq.iter().zip(&self.scales).fold(0.0f64, |m, (d, s)| if d.is_nan() { f64::INFINITY } else { m.max((d / s).abs()) })
    }

    /// Fills the saddle-point matrix `[W C_qᵀ; C_q 0]` with `W = M(q)` or
    /// the diagonal `1/scale²`, at the current constraint Jacobian.
    fn saddle(&mut self, mass: bool) -> bool {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let q = self.state.q.clone();
        let mut m = self.lu.matrix_mut();
        m.fill(0.0);
        if mass {
            self.sys.add_mass_matrix(&q, 1.0, m.rb_mut().submatrix_mut(0, 0, nq, nq));
        } else {
            // Least weighted change; modal coordinates cost 10⁶ times more,
            // so that the rigid-body coordinates take up the correction.
            for b in &self.sys.bodies {
                for j in b.offset..b.offset + b.nq() {
                    let w = if j >= b.offset + 7 { 1e6 } else { 1.0 };
                    m[(j, j)] = w / (self.scales[j] * self.scales[j]);
                }
            }
        }
        for i in 0..nc {
            for j in 0..nq {
                m[(nq + i, j)] = self.cq[(i, j)];
                m[(j, nq + i)] = self.cq[(i, j)];
            }
        }
        self.lu.factor()
    }

    fn eval_constraints(&mut self, t: f64) {
        let nq = self.sys.nq();
        let z = vec![0.0; nq];
        let lam = vec![0.0; self.sys.nc()];
        let q = std::mem::take(&mut self.state.q);
        self.sys.residual(t, &q, &z, &z, &lam, false, &mut self.r, Some(&mut self.c), Some(self.cq.as_mut()));
        self.state.q = q;
    }

    fn initialise(&mut self) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let t = self.state.t;
        // Positions: Gauss-Newton with the least weighted correction.
        let mut total = vec![0.0; nq];
        for iter in 0..=30 {
            self.eval_constraints(t);
            if max_abs(&self.c) <= 1e-13 {
                break;
            }
            if iter == 30 {
                return Err(SimError::Initial(format!("the joints cannot all be satisfied (largest residual {:.3e} after 30 iterations)", max_abs(&self.c))));
            }
            if !self.saddle(false) {
                return Err(SimError::Initial(format!("singular constraint Jacobian (relative pivot {:.2e}): redundant or conflicting joints", self.lu.pivot_ratio)));
            }
            self.rhs[..nq].fill(0.0);
            for i in 0..nc {
                self.rhs[nq + i] = -self.c[i];
            }
            self.lu.solve_in_place(&mut self.rhs);
            for j in 0..nq {
                self.state.q[j] += self.rhs[j];
                total[j] += self.rhs[j];
            }
        }
        self.initial_correction.0 = self.weighted(&total);
        // Velocities: C_q Δv = −(C_q v + C_t) in the kinetic-energy metric.
        self.eval_constraints(t);
        let dt = 1e-6 * self.opts.step.max(1e-3);
        let ct = {
            let q = self.state.q.clone();
            let cp = self.sys.constraints(t + dt, &q);
            let cm = self.sys.constraints(t - dt, &q);
            cp.iter().zip(&cm).map(|(a, b)| (a - b) / (2.0 * dt)).collect::<Vec<_>>()
        };
        let mut err = vec![0.0; nc];
        for i in 0..nc {
            err[i] = ct[i] + (0..nq).map(|j| self.cq[(i, j)] * self.state.v[j]).sum::<f64>();
        }
        if max_abs(&err) > 0.0 {
            if !self.saddle(true) && !self.saddle(false) {
                return Err(SimError::Initial("singular velocity projection".into()));
            }
            self.rhs[..nq].fill(0.0);
            for i in 0..nc {
                self.rhs[nq + i] = -err[i];
            }
            self.lu.solve_in_place(&mut self.rhs);
            let dv = self.rhs[..nq].to_vec();
            for j in 0..nq {
                self.state.v[j] += dv[j];
            }
            let hscale = self.opts.step.max(1e-300);
            self.initial_correction.1 = self.weighted(&dv) * hscale;
        }
        // Accelerations: [M C_qᵀ; C_q 0] [q̈; λ] = [Q; −d²C/dε²(q + εq̇, t + ε)].
        let vmax = self.weighted(&self.state.v.clone()).max(1e-12);
        let eps = (1e-4 / vmax).min(1e-4);
        let gam = {
            let (q, v) = (self.state.q.clone(), self.state.v.clone());
            let shift = |s: f64| q.iter().zip(&v).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let cp = self.sys.constraints(t + eps, &shift(eps));
            let cm = self.sys.constraints(t - eps, &shift(-eps));
            let c0 = self.sys.constraints(t, &q);
            (0..nc).map(|i| -(cp[i] - 2.0 * c0[i] + cm[i]) / (eps * eps)).collect::<Vec<_>>()
        };
        let z = vec![0.0; nq];
        let lam = vec![0.0; nc];
        let (q, v) = (self.state.q.clone(), self.state.v.clone());
        self.sys.residual(t, &q, &v, &z, &lam, true, &mut self.r, Some(&mut self.c), Some(self.cq.as_mut()));
        if !self.saddle(true) {
            return Err(SimError::Initial(format!("singular mass-constraint matrix (relative pivot {:.2e}): redundant joints or a massless body", self.lu.pivot_ratio)));
        }
        for j in 0..nq {
            self.rhs[j] = -self.r[j];
        }
        self.rhs[nq..].copy_from_slice(&gam);
        self.lu.solve_in_place(&mut self.rhs);
        self.state.qdd.copy_from_slice(&self.rhs[..nq]);
        self.state.lambda.copy_from_slice(&self.rhs[nq..]);
        self.acc.copy_from_slice(&self.state.qdd);
        self.have_matrix = false;
        Ok(())
    }

    fn coefficients(&self) -> (f64, f64, f64) {
        let h = self.opts.step;
        let GenAlpha { alpha_m, alpha_f, beta, gamma } = self.coef;
        let bp = (1.0 - alpha_m) / (beta * h * h * (1.0 - alpha_f));
        let gp = gamma / (beta * h);
        (beta * h * h, bp, gp)
    }

    /// Builds and factors the Newton matrix at the current iterate
    /// (`q`, `v`, `qdd`, `lambda` of `trial`).
    fn build_matrix(&mut self, t: f64, trial: &mut State) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let (bh2, bp, gp) = self.coefficients();
        self.stats.jacobians += 1;
        self.sys.residual(t, &trial.q, &trial.v, &trial.qdd, &trial.lambda, false, &mut self.r0, Some(&mut self.c), Some(self.cq.as_mut()));
        {
            let mut m = self.lu.matrix_mut();
            m.fill(0.0);
            self.sys.add_mass_matrix(&trial.q, bh2 * bp, m.rb_mut().submatrix_mut(0, 0, nq, nq));
            self.sys.add_linear_tangent(bh2, bh2 * gp, m.rb_mut().submatrix_mut(0, 0, nq, nq));
            for j in 0..nq {
                let e = 1e-7 * self.scales[j].max(trial.q[j].abs());
                let (q0, v0) = (trial.q[j], trial.v[j]);
                trial.q[j] = q0 + e;
                trial.v[j] = v0 + gp * e;
                self.sys.residual(t, &trial.q, &trial.v, &trial.qdd, &trial.lambda, false, &mut self.rfd, None, None);
                trial.q[j] = q0;
                trial.v[j] = v0;
                for i in 0..nq {
                    let d = self.rfd[i] - self.r0[i];
                    if d != 0.0 {
                        m[(i, j)] += bh2 * d / e;
                    }
                }
            }
            for i in 0..nc {
                for j in 0..nq {
                    m[(nq + i, j)] = self.cq[(i, j)];
                    m[(j, nq + i)] = self.cq[(i, j)];
                }
            }
        }
        let ok = self.lu.factor();
        self.have_matrix = ok;
        if ok {
            Ok(())
        } else {
            Err(SimError::Singular { t, pivot_ratio: self.lu.pivot_ratio })
        }
    }

    /// Advances one step of size h.
    pub fn step(&mut self) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let h = self.opts.step;
        let GenAlpha { alpha_m, alpha_f, beta, gamma } = self.coef;
        let (bh2, bp, gp) = self.coefficients();
        let t1 = self.t0 + (self.stats.steps + 1) as f64 * h;
        let n_step = self.stats.steps + 1;
        // Predictor: q̈_{n+1} = q̈_n.
        let mut pred = self.state.clone();
        pred.t = t1;
        let mut a1 = vec![0.0; nq];
        for j in 0..nq {
            a1[j] = (alpha_f * self.state.qdd[j] - alpha_m * self.acc[j] + (1.0 - alpha_f) * pred.qdd[j]) / (1.0 - alpha_m);
            pred.q[j] = self.state.q[j] + h * self.state.v[j] + h * h * ((0.5 - beta) * self.acc[j] + beta * a1[j]);
            pred.v[j] = self.state.v[j] + h * ((1.0 - gamma) * self.acc[j] + gamma * a1[j]);
        }
        // Multipliers are iterated scaled: λ̃ = βh² λ.
        for l in pred.lambda.iter_mut() {
            *l *= bh2;
        }
        let mut fresh_tries = 0;
        'attempt: loop {
            let mut trial = pred.clone();
            let mut fresh = false;
            if !self.have_matrix || self.opts.full_newton || fresh_tries > 0 {
                self.build_scaled(t1, &mut trial)?;
                fresh = true;
            }
            let mut last = f64::INFINITY;
            let mut iters = 0usize;
            loop {
                // Residual at the scaled multipliers: λ = λ̃ / βh².
                let lam: Vec<f64> = trial.lambda.iter().map(|l| l / bh2).collect();
                self.sys.residual(t1, &trial.q, &trial.v, &trial.qdd, &lam, true, &mut self.r, Some(&mut self.c), None);
                let (res, reference) = self.r.iter().zip(&self.sys.absr).zip(&self.scales).fold((0.0f64, 0.0f64), |(m, f), ((r, a), s)| {
                    (if r.is_nan() { f64::INFINITY } else { m.max((r * s).abs()) }, f.max(a * s))
                });
                let res_c = max_abs(&self.c);
                let err = (res / (self.opts.newton_tol * reference).max(1e-300)).max(res_c / self.opts.constraint_tol);
                if res <= self.opts.newton_tol * reference && res_c <= self.opts.constraint_tol {
                    self.stats.max_step_iterations = self.stats.max_step_iterations.max(iters);
                    break;
                }
                if !err.is_finite() || iters >= self.opts.max_iterations {
                    if !fresh && fresh_tries == 0 {
                        // Retry the step from the predictor with a new matrix.
                        fresh_tries += 1;
                        continue 'attempt;
                    }
                    return Err(SimError::NoConvergence { t: t1, iterations: iters, residual: res / reference.max(1e-300), constraint: res_c });
                }
                let rebuilt = iters > 0 && (err > 0.25 * last || self.opts.full_newton);
                if rebuilt {
                    self.build_scaled(t1, &mut trial)?;
                    fresh = true;
                }
                // Contraction of this iteration (or of the previous step's
                // last one); predicts the residual after the coming update.
                let theta = if iters > 0 { err / last } else { self.theta };
                let predicted = if rebuilt { f64::INFINITY } else { theta * err };
                last = err;
                for j in 0..nq {
                    self.rhs[j] = -bh2 * self.r[j];
                }
                for i in 0..nc {
                    self.rhs[nq + i] = -self.c[i];
                }
                self.lu.solve_in_place(&mut self.rhs);
                iters += 1;
                self.stats.iterations += 1;
                for j in 0..nq {
                    let d = self.rhs[j];
                    trial.q[j] += d;
                    trial.v[j] += gp * d;
                    trial.qdd[j] += bp * d;
                }
                for i in 0..nc {
                    trial.lambda[i] += self.rhs[nq + i];
                }
                if self.opts.estimate_convergence && predicted <= if iters > 1 { 0.5 } else { 0.1 } {
                    // Accept without evaluating the residual once more.
                    self.theta = theta;
                    self.stats.max_step_iterations = self.stats.max_step_iterations.max(iters);
                    break;
                }
                if iters > 1 {
                    self.theta = theta;
                }
            }
            // Accept.
            for j in 0..nq {
                a1[j] = (alpha_f * self.state.qdd[j] - alpha_m * self.acc[j] + (1.0 - alpha_f) * trial.qdd[j]) / (1.0 - alpha_m);
            }
            for l in trial.lambda.iter_mut() {
                *l /= bh2;
            }
            self.acc = a1;
            self.state = trial;
            self.state.t = t1;
            self.stats.steps = n_step;
            self.project_euler();
            return Ok(());
        }
    }

    /// Removes the radial parts of the Euler-parameter velocities and sets
    /// those of the accelerations to their hidden-constraint values,
    /// `θᵀθ̇ = 0`, `θᵀθ̈ = −|θ̇|²` (both `θ̈` and the generalised-α `a`). The
    /// radial direction carries no motion (`Ḡθ = 0`, so `ω̄`, `T` and the
    /// momenta are unchanged); without this the trapezoidal case ρ∞ = 1
    /// lets `θᵀθ̇` alternate and grow (the weak instability of the
    /// index-3 system at ρ∞ = 1).
    fn project_euler(&mut self) {
        for b in &self.sys.bodies {
            let o = b.offset + 3;
            let th = &self.state.q[o..o + 4];
            let n2: f64 = th.iter().map(|x| x * x).sum();
            let pv: f64 = (0..4).map(|k| th[k] * self.state.v[o + k]).sum::<f64>() / n2;
            for k in 0..4 {
                self.state.v[o + k] -= pv * th[k];
            }
            let vv: f64 = (0..4).map(|k| self.state.v[o + k] * self.state.v[o + k]).sum();
            for acc in [&mut self.state.qdd, &mut self.acc] {
                let pa: f64 = (0..4).map(|k| th[k] * acc[o + k]).sum::<f64>();
                let d = (-vv - pa) / n2;
                for k in 0..4 {
                    acc[o + k] += d * th[k];
                }
            }
        }
    }

    /// Builds the matrix with the multipliers of `trial` unscaled for the
    /// finite differences of `C_qᵀλ`.
    fn build_scaled(&mut self, t: f64, trial: &mut State) -> Result<(), SimError> {
        let (bh2, _, _) = self.coefficients();
        let saved = trial.lambda.clone();
        trial.lambda.iter_mut().for_each(|l| *l /= bh2);
        let r = self.build_matrix(t, trial);
        trial.lambda = saved;
        r
    }

    /// Steps until `t_end` (within a tenth of a step), calling `each` after
    /// every step.
    pub fn run<E: From<SimError>>(&mut self, t_end: f64, mut each: impl FnMut(&mut Integrator) -> Result<(), E>) -> Result<(), E> {
        let n = ((t_end - self.state.t) / self.opts.step + 0.1).floor().max(0.0) as usize;
        for _ in 0..n {
            self.step()?;
            each(self)?;
        }
        Ok(())
    }
}
