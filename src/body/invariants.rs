//! The inertia invariants of a reduced basis, exact through the scalar
//! consistent mass `M_s` (DESIGN.md, "Inertia invariants"; TR05 §2.2, §3.4;
//! Shabana, *Dynamics of Multibody Systems*, ch. 5).
//!
//! # Why `M_s` is enough
//!
//! Positions and displacements are interpolated with the same shape
//! functions `N_a` (isoparametric elements), and the vector mass is
//! `M = M_s ⊗ I₃`. With `x_k` the vector of nodal coordinates `k` (body
//! frame), `1` the vector of ones and `Φ_k` (n × m) the rows `k, k+3, …` of the
//! basis (displacement component `k` of every basis vector), every volume
//! integral of TR05 eq. (12), (14)–(16) is a quadratic form of `M_s`:
//!
//! ```text
//! m     = ∫ρ dV            = 1ᵀ M_s 1
//! s̄_k   = ∫ρ ū₀,k dV       = x_kᵀ M_s 1
//! I_kl  = ∫ρ ū₀,k ū₀,l dV  = x_kᵀ M_s x_l
//! S̄_k   = ∫ρ S_k dV        = 1ᵀ M_s Φ_k            (row k of S̄, 1 × m)
//! Ī_kl  = ∫ρ ū₀,k S_l dV   = x_kᵀ M_s Φ_l          (1 × m)
//! S̄_kl  = ∫ρ S_kᵀ S_l dV   = Φ_kᵀ M_s Φ_l          (m × m)
//! m_ff  = ∫ρ Sᵀ S dV       = Σ_k S̄_kk
//! ```
//!
//! where `S_k` is row `k` of the shape matrix `S` of TR05 eq. (4).
//!
//! # Computation
//!
//! All of them are blocks of one Gram matrix. With the n × w matrix
//! (`w = 4 + 3m`)
//!
//! ```text
//! P = [1  x₁  x₂  x₃  Φ₁  Φ₂  Φ₃],      G = Pᵀ (M_s P)   (w × w),
//! ```
//!
//! `m = G₀₀`, `s̄_k = G_{k,0}`, `I_kl = G_{k,l}`, `S̄_k = G_{0,Φ_k}`,
//! `Ī_kl = G_{x_k,Φ_l}`, `S̄_kl = G_{Φ_k,Φ_l}`. The rows of `P` are cut into
//! fixed stretches of [`CHUNK`] nodes; for each stretch (in parallel) the rows
//! of `Y = M_s P` are formed from the columns of the symmetric `M_s` and the
//! partial Gram `P_cᵀ Y_c` is multiplied with faer; the partials are summed in
//! stretch order. The result is therefore independent of the number of
//! threads, bit for bit. `G` is then symmetrised, so that `S̄_lk = S̄_klᵀ`,
//! `S̄_kk`, `m_ff` and `I` are exactly symmetric.

use super::damping::Damping;
use super::error::BodyError;
use super::types::Invariants;
use crate::reduce::ReducedBasis;
use faer::linalg::matmul::matmul;
use faer::sparse::SparseColMatRef;
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;

/// Nodes per stretch of the Gram product (fixed: results do not depend on the
/// thread count).
pub const CHUNK: usize = 1024;

impl Invariants {
    /// The invariants of `basis` (nodes and modes in the body frame of its
    /// reference condition) with the scalar mass `M_s` (n × n, symmetric,
    /// both triangles stored, node order of the basis), `K_ff` from the
    /// basis and `D_ff` from `damping` ([`Damping::matrix`]).
    pub fn compute(
        basis: &ReducedBasis,
        scalar_mass: SparseColMatRef<'_, usize, f64>,
        damping: &Damping,
    ) -> Result<Invariants, BodyError> {
        Self::from_parts(
            &basis.nodes,
            basis.modes.as_ref(),
            scalar_mass,
            basis.stiffness.as_ref(),
            damping,
        )
    }

    /// [`Invariants::compute`] from the pieces: body-frame nodal positions
    /// (n), the basis `Φ` (3n × m, node-major), `M_s` (n × n) and `K_ff`
    /// (m × m, symmetrised on the way in).
    pub fn from_parts(
        nodes: &[[f64; 3]],
        modes: MatRef<'_, f64>,
        scalar_mass: SparseColMatRef<'_, usize, f64>,
        stiffness: MatRef<'_, f64>,
        damping: &Damping,
    ) -> Result<Invariants, BodyError> {
        let n = nodes.len();
        let m = modes.ncols();
        if scalar_mass.nrows() != n || scalar_mass.ncols() != n {
            return Err(BodyError::Invalid(format!(
                "scalar mass is {}×{} but the basis has {n} nodes",
                scalar_mass.nrows(),
                scalar_mass.ncols()
            )));
        }
        if modes.nrows() != 3 * n {
            return Err(BodyError::Invalid(format!(
                "basis has {} rows, expected 3 × {n} nodes",
                modes.nrows()
            )));
        }
        if stiffness.nrows() != m || stiffness.ncols() != m {
            return Err(BodyError::Invalid(format!(
                "reduced stiffness is {}×{}, expected {m}×{m}",
                stiffness.nrows(),
                stiffness.ncols()
            )));
        }
        let w = 4 + 3 * m;
        let g = gram(nodes, modes, scalar_mass);
        let at = |r: usize, c: usize| 0.5 * (g[r * w + c] + g[c * w + r]);
        let mass = at(0, 0);
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(BodyError::Invalid(format!(
                "total mass 1ᵀ M_s 1 = {mass} is not positive"
            )));
        }
        let first_moment = [at(1, 0), at(2, 0), at(3, 0)];
        let mut second_moment = [[0.0; 3]; 3];
        for (k, row) in second_moment.iter_mut().enumerate() {
            for (l, v) in row.iter_mut().enumerate() {
                *v = at(1 + k, 1 + l);
            }
        }
        let phi = |k: usize| 4 + k * m;
        let s_bar = Mat::from_fn(3, m, |k, j| at(0, phi(k) + j));
        let i_kl: [Vec<f64>; 9] = std::array::from_fn(|kl| {
            let (k, l) = (kl / 3, kl % 3);
            (0..m).map(|j| at(1 + k, phi(l) + j)).collect()
        });
        let s_kl: [Mat<f64>; 9] = std::array::from_fn(|kl| {
            let (k, l) = (kl / 3, kl % 3);
            Mat::from_fn(m, m, |i, j| at(phi(k) + i, phi(l) + j))
        });
        let m_ff = Mat::from_fn(m, m, |i, j| {
            s_kl[0][(i, j)] + s_kl[4][(i, j)] + s_kl[8][(i, j)]
        });
        let k_ff = Mat::from_fn(m, m, |i, j| 0.5 * (stiffness[(i, j)] + stiffness[(j, i)]));
        let d_ff = damping.matrix(m_ff.as_ref(), k_ff.as_ref())?;
        Ok(Invariants {
            mass,
            first_moment,
            second_moment,
            s_bar,
            s_kl,
            i_kl,
            m_ff,
            k_ff,
            d_ff,
        })
    }
}

/// `G = Pᵀ M_s P` (w × w, row-major) for `P = [1 x₁ x₂ x₃ Φ₁ Φ₂ Φ₃]`.
fn gram(
    nodes: &[[f64; 3]],
    modes: MatRef<'_, f64>,
    ms: SparseColMatRef<'_, usize, f64>,
) -> Vec<f64> {
    let n = nodes.len();
    let m = modes.ncols();
    let w = 4 + 3 * m;
    // P, row-major: row i = [1, x_i, Φ(3i, :), Φ(3i+1, :), Φ(3i+2, :)].
    let mut p = vec![0.0; n * w];
    p.par_chunks_mut(w.max(1)).enumerate().for_each(|(i, row)| {
        row[0] = 1.0;
        row[1..4].copy_from_slice(&nodes[i]);
        for k in 0..3 {
            for j in 0..m {
                row[4 + k * m + j] = modes[(3 * i + k, j)];
            }
        }
    });
    let chunks = n.div_ceil(CHUNK);
    let partials: Vec<Mat<f64>> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let r0 = c * CHUNK;
            let len = CHUNK.min(n - r0);
            // Y_c = rows r0..r0+len of M_s P; row r of M_s is its column r.
            let mut y = vec![0.0; len * w];
            for (r, yr) in y.chunks_mut(w).enumerate() {
                let col = r0 + r;
                for (&i, &v) in ms.row_idx_of_col_raw(col).iter().zip(ms.val_of_col(col)) {
                    for (a, b) in yr.iter_mut().zip(&p[i * w..(i + 1) * w]) {
                        *a += v * b;
                    }
                }
            }
            let pc = MatRef::from_row_major_slice(&p[r0 * w..(r0 + len) * w], len, w);
            let yc = MatRef::from_row_major_slice(&y, len, w);
            let mut g = Mat::zeros(w, w);
            matmul(
                g.as_mut(),
                Accum::Replace,
                pc.transpose(),
                yc,
                1.0,
                Par::Seq,
            );
            g
        })
        .collect();
    let mut g = vec![0.0; w * w];
    for part in &partials {
        for r in 0..w {
            for c in 0..w {
                g[r * w + c] += part[(r, c)];
            }
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// Two nodes joined by a consistent "bar" mass, one translation mode.
    #[test]
    fn two_node_bar() {
        let ms = SparseColMat::<usize, f64>::try_new_from_triplets(
            2,
            2,
            &[
                Triplet::new(0, 0, 2.0),
                Triplet::new(1, 1, 2.0),
                Triplet::new(0, 1, 1.0),
                Triplet::new(1, 0, 1.0),
            ],
        )
        .unwrap();
        let nodes = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        // mode: node 1 moves in y by 1
        let modes = Mat::from_fn(6, 1, |r, _| if r == 4 { 1.0 } else { 0.0 });
        let k = Mat::from_fn(1, 1, |_, _| 5.0);
        let inv = Invariants::from_parts(
            &nodes,
            modes.as_ref(),
            ms.as_ref(),
            k.as_ref(),
            &Damping::None,
        )
        .unwrap();
        assert_eq!(inv.mass, 6.0);
        assert_eq!(inv.first_moment, [3.0, 0.0, 0.0]);
        assert_eq!(inv.second_moment[0][0], 2.0);
        assert_eq!(inv.s_bar[(1, 0)], 3.0); // 1ᵀ M_s e_1
        assert_eq!(inv.s_bar[(0, 0)], 0.0);
        assert_eq!(inv.i_kl(0, 1), &[2.0]); // x₀ᵀ M_s e_1
        assert_eq!(inv.s_kl(1, 1)[(0, 0)], 2.0);
        assert_eq!(inv.m_ff[(0, 0)], 2.0);
        assert_eq!(inv.k_ff[(0, 0)], 5.0);
        assert_eq!(inv.center_of_mass(), [0.5, 0.0, 0.0]);
    }
}
