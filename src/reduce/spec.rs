//! What to reduce and how: the typed input of [`reduce`](super::reduce).
//!
//! The configuration file (`crate::config`) produces a [`ReductionConfig`];
//! library users may build one directly. Lengths are in metres, in the mesh
//! frame (the mesh has already been scaled to SI when it was read).

use super::basis::Coupling;

/// The reduction method (TR05 §3.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The lowest elastic normal modes under the reference condition.
    Modal,
    /// Static constraint modes of the interface master DOFs plus
    /// fixed-interface normal modes.
    CraigBampton,
    /// Craig–Bampton without normal modes (static condensation).
    Guyan,
}

impl Method {
    /// The configuration-file spelling (`modal`, `craig-bampton`, `guyan`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Modal => "modal",
            Method::CraigBampton => "craig-bampton",
            Method::Guyan => "guyan",
        }
    }
}

/// The reference condition: how the body frame is attached to the part
/// (TR05 §3.3; the matrix `B_r` of eq. 27, `q_n = q_o + B_r q_f`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Reference {
    /// Mean axes: frame at the centre of mass along the principal axes;
    /// elastic shapes M-orthogonal to the six rigid-body modes.
    Free,
    /// The six DOFs of the named interface's master node are fixed; the
    /// frame sits on that node (mesh axes).
    Clamped {
        /// Interface name.
        interface: String,
    },
    /// 3-2-1 conditions: all translations fixed at point A, the two
    /// translations normal to AB at B, the translation normal to the plane
    /// ABC at C. Frame at A, x̄ toward B, z̄ normal to ABC.
    ThreePoint {
        /// A, B, C: interface names or physical point groups (one node).
        points: [String; 3],
    },
}

impl Reference {
    /// The configuration-file spelling (`free`, `clamped`, `three-point`).
    pub fn name(&self) -> &'static str {
        match self {
            Reference::Free => "free",
            Reference::Clamped { .. } => "clamped",
            Reference::ThreePoint { .. } => "three-point",
        }
    }
}

/// One interface: a physical group represented by a 6-DOF master node.
#[derive(Clone, Debug, PartialEq)]
pub struct InterfaceSpec {
    /// Physical group name (a surface, curve or point group).
    pub name: String,
    /// RBE2 (rigid) or RBE3 (weighted average).
    pub coupling: Coupling,
    /// Master node position [m, mesh frame]; `None`: the tributary-weighted
    /// centroid of the group's nodes.
    pub master: Option<[f64; 3]>,
}

/// Number of elastic modes when neither a count nor a cutoff is given.
pub const DEFAULT_MODES: usize = 12;

/// The input of the reduction stage.
#[derive(Clone, Debug, PartialEq)]
pub struct ReductionConfig {
    /// Interfaces, in configuration order (the order of the body file).
    pub interfaces: Vec<InterfaceSpec>,
    /// Reference condition.
    pub reference: Reference,
    /// Basis type.
    pub method: Method,
    /// Modal: number of elastic modes; Craig–Bampton: number of
    /// fixed-interface normal modes. `None` with no `fmax`:
    /// [`DEFAULT_MODES`]; `None` with `fmax`: all modes below the cutoff.
    /// With both, the count is an upper bound.
    pub modes: Option<usize>,
    /// Frequency cutoff \[Hz\] of the (normal) modes.
    pub fmax: Option<f64>,
    /// Craig–Bampton / Guyan: solve the reduced eigenproblem so that the
    /// final basis is M-orthonormal and K-diagonal.
    pub orthonormalize: bool,
    /// Run the eigen solver's Sturm check (one extra `LDLᵀ` factorisation
    /// proving that no mode below the last one was skipped). `None`: on for
    /// modal bases, where the modes are the result; off for the
    /// fixed-interface modes of Craig–Bampton, which only enrich a
    /// Rayleigh–Ritz basis (a skipped mode costs accuracy, never validity:
    /// the reduced frequencies stay upper bounds), see [`Self::sturm_check`].
    pub sturm_check: Option<bool>,
    /// Compute the geometric stiffness of the unit load cases
    /// ([`super::LoadCase`]); `[stiffening] enabled`, default `true`.
    pub stiffening: bool,
}

impl Default for ReductionConfig {
    /// Free body (mean axes), 12 elastic modes, no interfaces.
    fn default() -> Self {
        ReductionConfig {
            interfaces: Vec::new(),
            reference: Reference::Free,
            method: Method::Modal,
            modes: None,
            fmax: None,
            orthonormalize: true,
            sturm_check: None,
            stiffening: true,
        }
    }
}

impl ReductionConfig {
    /// The mode count passed to the eigen solver (`0` = all below `fmax`).
    pub fn mode_count(&self) -> usize {
        match (self.method, self.modes, self.fmax) {
            (Method::Guyan, _, _) => 0,
            (_, Some(n), _) => n,
            (_, None, Some(_)) => 0,
            (_, None, None) => DEFAULT_MODES,
        }
    }

    /// Whether the eigen solve of this method runs the Sturm check.
    pub fn sturm_check(&self) -> bool {
        self.sturm_check.unwrap_or(self.method == Method::Modal)
    }

    /// The interface with this name.
    pub fn interface(&self, name: &str) -> Option<(usize, &InterfaceSpec)> {
        self.interfaces
            .iter()
            .enumerate()
            .find(|(_, i)| i.name == name)
    }
}
