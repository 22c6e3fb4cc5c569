//! Rigid-body mass properties, exact through the scalar consistent mass.
//!
//! Positions and displacements share the shape functions (isoparametric
//! elements), so with `x_k` the vector of nodal coordinates `k` and `1` the
//! vector of ones, every rigid-body inertia integral is a quadratic form of
//! `M_s` (DESIGN.md, "Inertia invariants"; TR05 §2.2):
//!
//! ```text
//! m = 1ᵀ M_s 1,   s̄_k = ∫ρ x_k dV = x_kᵀ M_s 1,   I_kl = ∫ρ x_k x_l dV = x_kᵀ M_s x_l.
//! ```
//!
//! The centre of mass is `c = s̄ / m`, the second moments about it
//! `I'_kl = I_kl − m c_k c_l`, and the inertia tensor about it
//! `J = tr(I') 1 − I'` (i.e. `∫ρ (|r|² 1 − r rᵀ) dV`).

use faer::sparse::SparseColMat;

/// Mass, centre of mass and inertia tensor of a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties {
    /// Total mass `m` \[kg\].
    pub mass: f64,
    /// First moment `s̄ = ∫ρ x dV` [kg m].
    pub first_moment: [f64; 3],
    /// Centre of mass `c = s̄ / m` \[m\].
    pub center_of_mass: [f64; 3],
    /// Second moments about the origin `I_kl = ∫ρ x_k x_l dV` [kg m²].
    pub second_moments: [[f64; 3]; 3],
    /// Inertia tensor about the centre of mass, global axes [kg m²].
    pub inertia: [[f64; 3]; 3],
}

impl MassProperties {
    /// Mass properties from the scalar mass `M_s` (n × n, both triangles) and
    /// the nodal coordinates.
    pub fn from_scalar_mass(scalar_mass: &SparseColMat<usize, f64>, nodes: &[[f64; 3]]) -> Self {
        let ms = scalar_mass.as_ref();
        let (col_ptr, row_idx, val) = (ms.symbolic().col_ptr(), ms.symbolic().row_idx(), ms.val());
        // Accumulate 1ᵀ M_s [1, x, y, z] and the 3 × 3 of x_kᵀ M_s x_l in one pass.
        let mut mass = 0.0;
        let mut first = [0.0; 3];
        let mut second = [[0.0; 3]; 3];
        for (j, xj) in nodes.iter().enumerate() {
            // column j of M_s times each nodal vector, then dotted with node j's values
            let mut col_one = 0.0;
            let mut col_x = [0.0; 3];
            for p in col_ptr[j]..col_ptr[j + 1] {
                let v = val[p];
                let xi = &nodes[row_idx[p]];
                col_one += v;
                for k in 0..3 {
                    col_x[k] += v * xi[k];
                }
            }
            mass += col_one;
            for k in 0..3 {
                first[k] += col_one * xj[k];
                for l in 0..3 {
                    second[k][l] += col_x[k] * xj[l];
                }
            }
        }
        let c = [first[0] / mass, first[1] / mass, first[2] / mass];
        // Symmetric by construction: computed for k ≤ l and mirrored.
        let mut about_c = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in k..3 {
                about_c[k][l] = 0.5 * (second[k][l] + second[l][k]) - mass * c[k] * c[l];
                about_c[l][k] = about_c[k][l];
            }
        }
        let trace = about_c[0][0] + about_c[1][1] + about_c[2][2];
        let mut inertia = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                inertia[k][l] = if k == l { trace } else { 0.0 } - about_c[k][l];
            }
        }
        MassProperties {
            mass,
            first_moment: first,
            center_of_mass: c,
            second_moments: second,
            inertia,
        }
    }
}
