//! Semantic checks of a body: what every correct body file satisfies. Run on
//! load after the content digests (naming the tensor and what is wrong) and
//! before save (so that no file is written that loading would refuse).
//!
//! * every value finite;
//! * `m = 1ᵀ M_s 1 > 0`;
//! * `m_ff`, `K_ff`, `D_ff` and `I_kl = x_kᵀ M_s x_l` symmetric, and
//!   `S̄_lk = S̄_klᵀ` (so each `S̄_kk` symmetric): `|A_ij − A_ji| ≤ τ max|A|`
//!   with `τ =` [`SYMMETRY_TOLERANCE`];
//! * the inertia tensor about the centre of mass `J = tr(I') 1 − I'`,
//!   `I' = I − m c cᵀ` ([`Invariants::mass_properties`]; TR05 §2.2)
//!   positive definite (a body of volume elements is never a line);
//! * the stiffening cases (format 3): valid load cases, each
//!   once, interface cases naming an interface of the body, and each
//!   `K̄_G^j = Φᵀ K_G(σ_j) Φ` m × m and symmetric like `K_ff` (`K_G(σ)` is
//!   symmetric for any σ, so is its projection).
//!
//! The tolerance: [`Invariants::compute`] and [`Damping`](super::Damping)
//! symmetrise as `½(A_ij + A_ji)`, which is exactly symmetric in IEEE
//! arithmetic (addition commutes), so a file written by `Body::save` has no
//! asymmetry at all. τ = 256 ulps of the largest entry also admits a writer
//! that forms both triangles of an m × m product in the reduced space
//! independently (rounding differences ≲ 2mε·max|A| for m ≲ 128 with
//! normalised factors). These checks catch a writer's mistakes (and damaged
//! version-1 files where they show); changed bytes are the digests' job
//! ([`super::integrity`]).

use super::types::{Invariants, LoadCase, Stiffening};
use faer::MatRef;

/// Relative symmetry tolerance τ = 256 ε ≈ 5.7e-14.
pub const SYMMETRY_TOLERANCE: f64 = 256.0 * f64::EPSILON;

/// `Err` naming the first non-finite value of tensor `name`.
pub(crate) fn finite(name: &str, values: impl IntoIterator<Item = f64>) -> Result<(), String> {
    match values.into_iter().enumerate().find(|(_, x)| !x.is_finite()) {
        None => Ok(()),
        Some((i, x)) => Err(format!(
            "tensor '{name}' holds a non-finite value ({x}) at flat index {i}"
        )),
    }
}

/// The largest `|a − b|` of `pairs` (difference, index) and its index.
fn worst<I: Copy>(pairs: impl Iterator<Item = (f64, I)>) -> Option<(f64, I)> {
    pairs.fold(None, |w, (d, i)| match w {
        Some((wd, _)) if wd >= d => w,
        _ => Some((d, i)),
    })
}

fn too_large(diff: f64, scale: f64) -> bool {
    diff > SYMMETRY_TOLERANCE * scale
}

/// `A_ij = A_ji` within the tolerance; `symbol` names `A` in the message.
fn symmetric(name: &str, symbol: &str, a: MatRef<'_, f64>) -> Result<(), String> {
    let m = a.nrows();
    let scale = (0..m)
        .flat_map(|i| (0..m).map(move |j| a[(i, j)].abs()))
        .fold(0.0, f64::max);
    let pairs =
        (0..m).flat_map(|i| (i + 1..m).map(move |j| ((a[(i, j)] - a[(j, i)]).abs(), (i, j))));
    match worst(pairs) {
        Some((d, (i, j))) if too_large(d, scale) => Err(format!(
            "{name} is not symmetric: |{symbol}[{i},{j}] − {symbol}[{j},{i}]| = {d:e} > \
             {SYMMETRY_TOLERANCE:.2e}·max|{symbol}| = {:e}",
            SYMMETRY_TOLERANCE * scale
        )),
        _ => Ok(()),
    }
}

/// `S̄_lk = S̄_klᵀ`: `S_kl[k,l,i,j] = S_kl[l,k,j,i]` (tensor indices).
fn s_kl_mirrored(s: &[faer::Mat<f64>; 9]) -> Result<(), String> {
    let m = s[0].nrows();
    let scale = s
        .iter()
        .flat_map(|b| (0..m).flat_map(move |i| (0..m).map(move |j| b[(i, j)].abs())))
        .fold(0.0, f64::max);
    let blocks = (0..3).flat_map(|k| (k..3).map(move |l| (k, l)));
    let pairs = blocks.flat_map(|(k, l)| {
        (0..m).flat_map(move |i| {
            let j0 = if k == l { i + 1 } else { 0 };
            (j0..m).map(move |j| {
                let d = (s[3 * k + l][(i, j)] - s[3 * l + k][(j, i)]).abs();
                (d, (k, l, i, j))
            })
        })
    });
    match worst(pairs) {
        Some((d, (k, l, i, j))) if too_large(d, scale) => Err(format!(
            "invariants/S_kl is not symmetric (S̄_lk = S̄_klᵀ): \
             |S_kl[{k},{l},{i},{j}] − S_kl[{l},{k},{j},{i}]| = {d:e} > \
             {SYMMETRY_TOLERANCE:.2e}·max|S_kl| = {:e}",
            SYMMETRY_TOLERANCE * scale
        )),
        _ => Ok(()),
    }
}

/// The checks of the module documentation on `inv` (values already finite).
pub(crate) fn invariants(inv: &Invariants) -> Result<(), String> {
    if !(inv.mass > 0.0) {
        return Err(format!("invariants/mass is {} kg, not positive", inv.mass));
    }
    let sm = faer::Mat::from_fn(3, 3, |k, l| inv.second_moment[k][l]);
    symmetric("invariants/second_moment", "I", sm.as_ref())?;
    symmetric("invariants/m_ff", "m_ff", inv.m_ff.as_ref())?;
    symmetric("invariants/K_ff", "K_ff", inv.k_ff.as_ref())?;
    symmetric("invariants/D_ff", "D_ff", inv.d_ff.as_ref())?;
    s_kl_mirrored(&inv.s_kl)?;
    let j = inv.mass_properties().inertia;
    let eig = nalgebra::Matrix3::from_fn(|r, c| j[r][c]).symmetric_eigenvalues();
    let mut eig: Vec<f64> = eig.iter().copied().collect();
    eig.sort_by(f64::total_cmp);
    if !(eig[0] > 0.0) {
        return Err(format!(
            "the inertia tensor about the centre of mass (from invariants/mass, \
             invariants/first_moment and invariants/second_moment) is not positive \
             definite: eigenvalues [{:e}, {:e}, {:e}] kg m²",
            eig[0], eig[1], eig[2]
        ));
    }
    Ok(())
}

/// True when `c` is one of the cases of [`LoadCase::all`] for some
/// interface names (axes < 3, `i ≤ j`, DOF < 6, a non-empty interface name
/// that survives [`LoadCase::name`] → [`LoadCase::from_name`]).
fn valid_case(c: &LoadCase) -> bool {
    let in_range = match c {
        LoadCase::Acceleration { axis } | LoadCase::AngularAcceleration { axis } => *axis < 3,
        LoadCase::Centrifugal { i, j } => i <= j && *j < 3,
        LoadCase::Interface { interface, dof } => !interface.is_empty() && *dof < 6,
    };
    in_range && LoadCase::from_name(&c.name()).as_ref() == Some(c)
}

/// The stiffening checks of the module documentation for a body with
/// `interfaces` (names) and `m` modal coordinates (values already finite).
pub(crate) fn stiffening(s: &Stiffening, interfaces: &[&str], m: usize) -> Result<(), String> {
    for (k, case) in s.cases.iter().enumerate() {
        if !valid_case(&case.load) {
            return Err(format!(
                "stiffening case {} ({:?}) is not a valid load case",
                k + 1,
                case.load
            ));
        }
        let name = format!("stiffening/{}", case.load.name());
        if s.cases[..k].iter().any(|c| c.load == case.load) {
            return Err(format!("{name} is listed twice"));
        }
        if let LoadCase::Interface { interface, .. } = &case.load {
            if !interfaces.contains(&interface.as_str()) {
                return Err(format!(
                    "{name} is a load case of interface '{interface}', which the body does \
                     not have (interfaces: {})",
                    if interfaces.is_empty() {
                        "none".to_string()
                    } else {
                        interfaces.join(", ")
                    }
                ));
            }
        }
        let a = &case.matrix;
        if a.nrows() != m || a.ncols() != m {
            return Err(format!(
                "{name} is {} × {}, expected {m} × {m} (the mode count)",
                a.nrows(),
                a.ncols()
            ));
        }
        symmetric(&name, "K_G", a.as_ref())?;
    }
    Ok(())
}
