//! The energies of a state of the system (measured in `measures`).

/// Energies of the system \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// `Σ ½ q̇ᵀ M q̇`.
    pub kinetic: f64,
    /// `Σ ½ q_fᵀ K_ff q_f`.
    pub strain: f64,
    /// Gravity `−gᵀ ∫ρ r dV` plus spring potentials.
    pub potential: f64,
}

impl Energies {
    /// Kinetic + strain + potential.
    pub fn total(&self) -> f64 {
        self.kinetic + self.strain + self.potential
    }
}
