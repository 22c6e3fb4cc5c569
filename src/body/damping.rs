//! Modal damping `D_ff` of the reduced body (TR05 eq. 21).
//!
//! * **Rayleigh:** `D_ff = α m_ff + β K_ff`.
//! * **Modal ratios** `ζ_i`: the damping that gives the reduced mode `ψ_i`
//!   (with `K_ff ψ_i = ω_i² m_ff ψ_i`, `ψ_iᵀ m_ff ψ_j = δ_ij`) the ratio
//!   `ζ_i`, i.e. `Ψᵀ D_ff Ψ = diag(2 ζ_i ω_i)`:
//!
//!   ```text
//!   D_ff = m_ff Ψ diag(2 ζ_i ω_i) Ψᵀ m_ff.
//!   ```
//!
//!   When `m_ff` and `K_ff` are both diagonal (a modal or an orthonormalised
//!   Craig–Bampton basis) this is `D_ii = 2 ζ_i √(k_ii m_ii)` exactly, and
//!   ratio `i` belongs to basis vector `i`. Otherwise the reduced eigenproblem
//!   is solved (`m_ff = L Lᵀ`, `L⁻¹ K_ff L⁻ᵀ = Q Λ Qᵀ`, so
//!   `D_ff = L Q diag(2 ζ_i ω_i) Qᵀ Lᵀ`) and ratio `i` belongs to the i-th
//!   reduced mode in ascending frequency. Modes with `ω_i² ≤ 0` (rigid) get
//!   no damping.

use super::error::BodyError;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Mat, MatRef, Par, Side};

/// How the modal damping matrix is made.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Damping {
    /// `D_ff = 0`.
    #[default]
    None,
    /// The same ratio ζ for every mode.
    Uniform(f64),
    /// One ratio per modal coordinate (see the module documentation).
    Ratios(Vec<f64>),
    /// `D_ff = α m_ff + β K_ff` (α in 1/s, β in s).
    Rayleigh {
        /// Mass-proportional coefficient α [1/s].
        alpha: f64,
        /// Stiffness-proportional coefficient β \[s\].
        beta: f64,
    },
}

/// Off-diagonal entries below this fraction of `√(a_ii a_jj)` count as zero
/// when deciding whether the reduced matrices are diagonal.
const DIAGONAL_TOLERANCE: f64 = 1e-10;

impl Damping {
    /// Checks the parameters (finite, non-negative ratios, one ratio per mode).
    pub fn validate(&self, modes: usize) -> Result<(), BodyError> {
        let bad = |what: String| Err(BodyError::Invalid(format!("damping: {what}")));
        match self {
            Damping::None => Ok(()),
            Damping::Uniform(z) if !(z.is_finite() && *z >= 0.0) => {
                bad(format!("ratio {z} must be finite and ≥ 0"))
            }
            Damping::Uniform(_) => Ok(()),
            Damping::Ratios(r) if r.len() != modes => bad(format!(
                "{} ratios given for {modes} modal coordinates",
                r.len()
            )),
            Damping::Ratios(r) => match r.iter().position(|z| !(z.is_finite() && *z >= 0.0)) {
                Some(i) => bad(format!(
                    "ratio {} of mode {} must be finite and ≥ 0",
                    r[i],
                    i + 1
                )),
                None => Ok(()),
            },
            Damping::Rayleigh { alpha, beta } if !(alpha.is_finite() && beta.is_finite()) => bad(
                format!("Rayleigh coefficients α = {alpha}, β = {beta} must be finite"),
            ),
            Damping::Rayleigh { .. } => Ok(()),
        }
    }

    /// `D_ff` for the reduced mass `m_ff` and stiffness `K_ff` (both m × m,
    /// symmetric). The result is exactly symmetric.
    pub fn matrix(
        &self,
        m_ff: MatRef<'_, f64>,
        k_ff: MatRef<'_, f64>,
    ) -> Result<Mat<f64>, BodyError> {
        let m = m_ff.nrows();
        self.validate(m)?;
        let ratios: Vec<f64> = match self {
            Damping::None => return Ok(Mat::zeros(m, m)),
            Damping::Rayleigh { alpha, beta } => {
                return Ok(symmetric(m, |i, j| {
                    alpha * m_ff[(i, j)] + beta * k_ff[(i, j)]
                }));
            }
            Damping::Uniform(z) => vec![*z; m],
            Damping::Ratios(r) => r.clone(),
        };
        if is_diagonal(m_ff) && is_diagonal(k_ff) {
            let mut d = Mat::zeros(m, m);
            for i in 0..m {
                d[(i, i)] = 2.0 * ratios[i] * (k_ff[(i, i)].max(0.0) * m_ff[(i, i)]).sqrt();
            }
            return Ok(d);
        }
        // m_ff = L Lᵀ, C = L⁻¹ K L⁻ᵀ = Q Λ Qᵀ, D = (L Q) diag(2ζω) (L Q)ᵀ.
        let ms = symmetric(m, |i, j| m_ff[(i, j)]);
        let llt = ms.llt(Side::Lower).map_err(|_| {
            BodyError::Invalid("damping: the reduced mass matrix is not positive definite".into())
        })?;
        let l = llt.L();
        let mut c = symmetric(m, |i, j| k_ff[(i, j)]);
        solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
        let mut ct = c.transpose().to_owned();
        solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
        let c = symmetric(m, |i, j| ct[(i, j)]);
        let eig = c.self_adjoint_eigen(Side::Lower).map_err(|e| {
            BodyError::Invalid(format!("damping: reduced eigenproblem failed: {e:?}"))
        })?;
        // L as a dense lower-triangular matrix (only that triangle is the factor).
        let lower = Mat::from_fn(m, m, |i, j| if i >= j { l[(i, j)] } else { 0.0 });
        let lq = &lower * eig.U();
        let mut scaled = lq.clone();
        for i in 0..m {
            let w = 2.0 * ratios[i] * eig.S()[i].max(0.0).sqrt();
            for r in 0..m {
                scaled[(r, i)] *= w;
            }
        }
        let d = &scaled * lq.transpose();
        Ok(symmetric(m, |i, j| d[(i, j)]))
    }

    /// The JSON description stored in body-file headers.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        match self {
            Damping::None => json!({"kind": "none"}),
            Damping::Uniform(z) => json!({"kind": "uniform", "ratio": z}),
            Damping::Ratios(r) => json!({"kind": "ratios", "ratios": r}),
            Damping::Rayleigh { alpha, beta } => {
                json!({"kind": "rayleigh", "alpha": alpha, "beta": beta})
            }
        }
    }

    /// Inverse of [`Damping::to_json`].
    pub fn from_json(v: &serde_json::Value) -> Result<Damping, String> {
        let num = |k: &str| {
            v.get(k)
                .and_then(|x| x.as_f64())
                .ok_or_else(|| format!("damping: missing number '{k}'"))
        };
        match v.get("kind").and_then(|k| k.as_str()) {
            Some("none") => Ok(Damping::None),
            Some("uniform") => Ok(Damping::Uniform(num("ratio")?)),
            Some("rayleigh") => Ok(Damping::Rayleigh {
                alpha: num("alpha")?,
                beta: num("beta")?,
            }),
            Some("ratios") => {
                let r = v
                    .get("ratios")
                    .and_then(|r| r.as_array())
                    .ok_or("damping: missing 'ratios'")?;
                r.iter()
                    .map(|x| {
                        x.as_f64()
                            .ok_or_else(|| "damping: ratios must be numbers".to_string())
                    })
                    .collect::<Result<_, _>>()
                    .map(Damping::Ratios)
            }
            other => Err(format!("damping: unknown kind {other:?}")),
        }
    }

    /// One-line description (`rayleigh α=… β=…`).
    pub fn describe(&self) -> String {
        match self {
            Damping::None => "none".into(),
            Damping::Uniform(z) => format!("modal ratio {z} for every mode"),
            Damping::Ratios(r) => format!("modal ratios {r:?}"),
            Damping::Rayleigh { alpha, beta } => {
                format!("Rayleigh alpha = {alpha} 1/s, beta = {beta} s")
            }
        }
    }
}

/// `½ (f(i, j) + f(j, i))`, exactly symmetric.
fn symmetric(m: usize, f: impl Fn(usize, usize) -> f64) -> Mat<f64> {
    let mut out = Mat::zeros(m, m);
    for j in 0..m {
        for i in j..m {
            let v = if i == j {
                f(i, i)
            } else {
                0.5 * (f(i, j) + f(j, i))
            };
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

fn is_diagonal(a: MatRef<'_, f64>) -> bool {
    let m = a.nrows();
    (0..m).all(|j| {
        (0..m).all(|i| {
            i == j || a[(i, j)].abs() <= DIAGONAL_TOLERANCE * (a[(i, i)] * a[(j, j)]).abs().sqrt()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_ratios_give_two_zeta_omega() {
        let m = Mat::<f64>::identity(2, 2);
        let k = Mat::from_fn(2, 2, |i, j| if i == j { [4.0, 9.0][i] } else { 0.0 });
        let d = Damping::Ratios(vec![0.1, 0.2])
            .matrix(m.as_ref(), k.as_ref())
            .unwrap();
        assert_eq!(d[(0, 0)], 2.0 * 0.1 * 2.0);
        assert_eq!(d[(1, 1)], 2.0 * 0.2 * 3.0);
        assert_eq!(d[(0, 1)], 0.0);
    }

    #[test]
    fn full_matrices_give_the_ratios_of_the_reduced_modes() {
        // m = [[2, 0.5], [0.5, 1]], k = [[5, -1], [-1, 3]]
        let m = Mat::from_fn(2, 2, |i, j| [[2.0, 0.5], [0.5, 1.0]][i][j]);
        let k = Mat::from_fn(2, 2, |i, j| [[5.0, -1.0], [-1.0, 3.0]][i][j]);
        let z = [0.03, 0.07];
        let d = Damping::Ratios(z.to_vec())
            .matrix(m.as_ref(), k.as_ref())
            .unwrap();
        // reduced modes: solve with a dense generalised eigensolver by hand
        let ms = m.llt(Side::Lower).unwrap();
        let l = ms.L();
        let mut c = k.clone();
        solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
        let mut ct = c.transpose().to_owned();
        solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
        let e = ct.self_adjoint_eigen(Side::Lower).unwrap();
        let mut psi = e.U().to_owned();
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(
            l.transpose(),
            psi.as_mut(),
            Par::Seq,
        );
        let modal = psi.transpose() * &d * &psi;
        for i in 0..2 {
            let w = e.S()[i].sqrt();
            assert!((modal[(i, i)] - 2.0 * z[i] * w).abs() < 1e-12, "{modal:?}");
        }
        assert!(modal[(0, 1)].abs() < 1e-12);
        assert_eq!(d[(0, 1)], d[(1, 0)]);
    }

    #[test]
    fn rayleigh_and_json_round_trip() {
        let m = Mat::<f64>::identity(2, 2);
        let k = Mat::from_fn(2, 2, |i, j| (1 + i + j) as f64);
        let r = Damping::Rayleigh {
            alpha: 0.5,
            beta: 1e-3,
        };
        let d = r.matrix(m.as_ref(), k.as_ref()).unwrap();
        assert_eq!(d[(0, 1)], 1e-3 * 2.0);
        assert_eq!(d[(0, 0)], 0.5 + 1e-3);
        for x in [
            Damping::None,
            Damping::Uniform(0.02),
            Damping::Ratios(vec![0.1, 0.2]),
            r,
        ] {
            assert_eq!(Damping::from_json(&x.to_json()).unwrap(), x);
        }
        assert!(Damping::Ratios(vec![0.1]).validate(2).is_err());
        assert!(Damping::Uniform(-1.0).validate(2).is_err());
    }
}
