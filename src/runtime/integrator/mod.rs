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
//!
//! Geometric stiffening (`(Σ_j p_j K̄_G^j) q_f`, [`super::stiffening`]) is
//! part of `g`: the differences in `q` and `q̇` see how the loads `p_j`
//! depend on the orientation and the angular velocity. Its loads also
//! depend on `q̈` (frame and angular accelerations) and on `λ` (joint
//! reactions at interfaces), which the differences do not see; these
//! derivatives are added analytically (`K̄_G^j q_f` times `A` or `Ḡ`, and
//! times the reaction wrench of each constraint row;
//! [`Options::stiffening_tangent`]). Measured with
//! `examples/runtime_bench.rs` (the 20-mode pendulum body of
//! `tools/bench/runtime.py`, synthetic `K̄_G` for its 18 load cases whose
//! `p_j K̄_G^j` at typical loads is a fraction s of `√(k_a k_b)`; 10⁴ steps
//! of 0.1 ms; Newton iterations per step / factorisations):
//!
//! | case | no stiffening | s = 1e-4, with / without the derivatives | s = 1e-3, with / without |
//! |---|---|---|---|
//! | pendulum (gravity, hinge reaction) | 2.13 / 400 | 2.17 / 407, 2.52 / 356 | 3.31 / 274, 3.70 / 182 |
//! | spin-up 0 → 20 rad/s in 0.5 s | 4.81 / 43 | 4.83 / 43, 4.83 / 43 | both stall at t = 0.69 s |
//!
//! With the derivatives, stiffening at strain-like levels (s = 1e-4) costs
//! 2 % more Newton iterations; without them the pendulum needs 18 % more. (An
//! earlier synthetic set without decay away from the diagonal, s = 1e-3,
//! failed to converge at t = 4 ms without them.) At s = 1e-3 the extra
//! iterations come from the modified Newton's kept matrix, whose
//! `Σ p_j K̄_G^j` ages with the loads.

mod init;
mod newton;

use super::linalg::DenseLu;
use super::system::System;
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
        GenAlpha {
            alpha_m,
            alpha_f,
            beta: 0.25 * (gamma + 0.5) * (gamma + 0.5),
            gamma,
        }
    }
}

/// Integrator options.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Time step h \[s\].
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
    /// Add the analytic derivatives of the stiffening forces with respect
    /// to `q̈` and `λ` to the Newton matrix (module documentation); off
    /// only to measure what they bring.
    pub stiffening_tangent: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            step: 1e-3,
            rho_inf: 0.8,
            newton_tol: 1e-8,
            constraint_tol: 1e-12,
            max_iterations: 25,
            full_newton: false,
            estimate_convergence: true,
            stiffening_tangent: true,
        }
    }
}

/// Simulation state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time \[s\].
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
        /// Time of the step that failed \[s\].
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
        /// Time \[s\].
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
    prev_qdd: Vec<f64>,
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

pub(crate) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| {
        if x.is_nan() {
            f64::INFINITY
        } else {
            m.max(x.abs())
        }
    })
}

impl Integrator {
    /// Prepares the integration from `state.q`, `state.v` at `state.t`:
    /// normalises the Euler parameters, projects positions and velocities
    /// onto the constraints (least weighted change; velocities in the
    /// kinetic-energy metric) and solves for consistent accelerations and
    /// multipliers.
    pub fn new(sys: System, mut state: State, opts: Options) -> Result<Self, SimError> {
        if !(opts.step > 0.0 && opts.step.is_finite()) {
            return Err(SimError::Initial(format!(
                "step {} must be positive",
                opts.step
            )));
        }
        if !(0.0..=1.0).contains(&opts.rho_inf) {
            return Err(SimError::Initial(format!(
                "rho_inf {} must be in [0, 1]",
                opts.rho_inf
            )));
        }
        let nq = sys.nq();
        let nc = sys.nc();
        if state.q.len() != nq || state.v.len() != nq {
            return Err(SimError::Initial(format!(
                "state has {} coordinates, the system {nq}",
                state.q.len()
            )));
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
            prev_qdd: Vec::new(),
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

    fn coefficients(&self) -> (f64, f64, f64) {
        let h = self.opts.step;
        let GenAlpha {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        } = self.coef;
        let bp = (1.0 - alpha_m) / (beta * h * h * (1.0 - alpha_f));
        let gp = gamma / (beta * h);
        (beta * h * h, bp, gp)
    }

    /// Advances one step of size h.
    pub fn step(&mut self) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let h = self.opts.step;
        let GenAlpha {
            alpha_m,
            alpha_f,
            beta,
            gamma,
        } = self.coef;
        let (bh2, bp, gp) = self.coefficients();
        let t1 = self.t0 + (self.stats.steps + 1) as f64 * h;
        let n_step = self.stats.steps + 1;
        // Predictor: q̈_{n+1} = 2 q̈_n − q̈_{n−1} (q̈_n on the first step).
        let mut pred = self.state.clone();
        pred.t = t1;
        let mut a1 = vec![0.0; nq];
        for j in 0..nq {
            if let Some(p) = self.prev_qdd.get(j) {
                pred.qdd[j] = 2.0 * self.state.qdd[j] - p;
            }
            a1[j] = (alpha_f * self.state.qdd[j] - alpha_m * self.acc[j]
                + (1.0 - alpha_f) * pred.qdd[j])
                / (1.0 - alpha_m);
            pred.q[j] = self.state.q[j]
                + h * self.state.v[j]
                + h * h * ((0.5 - beta) * self.acc[j] + beta * a1[j]);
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
                self.sys.residual(
                    t1,
                    &trial.q,
                    &trial.v,
                    &trial.qdd,
                    &lam,
                    true,
                    &mut self.r,
                    Some(&mut self.c),
                    None,
                );
                let (res, reference) = self.r.iter().zip(&self.sys.absr).zip(&self.scales).fold(
                    (0.0f64, 0.0f64),
                    |(m, f), ((r, a), s)| {
                        (
                            if r.is_nan() {
                                f64::INFINITY
                            } else {
                                m.max((r * s).abs())
                            },
                            f.max(a * s),
                        )
                    },
                );
                let res_c = max_abs(&self.c);
                let err = (res / (self.opts.newton_tol * reference).max(1e-300))
                    .max(res_c / self.opts.constraint_tol);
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
                    return Err(SimError::NoConvergence {
                        t: t1,
                        iterations: iters,
                        residual: res / reference.max(1e-300),
                        constraint: res_c,
                    });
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
                if self.opts.estimate_convergence && predicted <= if iters > 1 { 0.5 } else { 0.1 }
                {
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
                a1[j] = (alpha_f * self.state.qdd[j] - alpha_m * self.acc[j]
                    + (1.0 - alpha_f) * trial.qdd[j])
                    / (1.0 - alpha_m);
            }
            for l in trial.lambda.iter_mut() {
                *l /= bh2;
            }
            self.acc = a1;
            self.prev_qdd = std::mem::take(&mut self.state.qdd);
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
            let vv: f64 = (0..4)
                .map(|k| self.state.v[o + k] * self.state.v[o + k])
                .sum();
            for acc in [&mut self.state.qdd, &mut self.acc] {
                let pa: f64 = (0..4).map(|k| th[k] * acc[o + k]).sum::<f64>();
                let d = (-vv - pa) / n2;
                for k in 0..4 {
                    acc[o + k] += d * th[k];
                }
            }
        }
    }

    /// Steps until `t_end` (within a tenth of a step), calling `each` after
    /// every step.
    pub fn run<E: From<SimError>>(
        &mut self,
        t_end: f64,
        mut each: impl FnMut(&mut Integrator) -> Result<(), E>,
    ) -> Result<(), E> {
        let n = ((t_end - self.state.t) / self.opts.step + 0.1)
            .floor()
            .max(0.0) as usize;
        for _ in 0..n {
            self.step()?;
            each(self)?;
        }
        Ok(())
    }
}
