//! Runtime: simulates systems of reduced FFR bodies (TR05 eqs. 1–21).
//!
//! Depends only on the body file's content ([`crate::body::Body`]:
//! invariants, interfaces, optional full modes), never on meshes or the FE
//! code. Per body the coordinates are `q = [R, θ, q_f]` with Euler
//! parameters θ and their normalisation as a constraint (eqs. 1–8); the
//! mass matrix (eq. 12) and quadratic velocity vector (eqs. 14–16) come from
//! the invariants at the current `q_f` ([`inertia`]); applied forces by
//! eq. (20) ([`forces`]); joints by Lagrange multipliers (eq. 9,
//! [`joints`]); geometric stiffening `Σ_j p_j K̄_G^j q_f` of the current
//! loads ([`stiffening`]); generalised-α on the index-3 system
//! ([`integrator`]).
//! Scenario files ([`scenario`]) drive the `ffr-sim` binary.

// `!(x > 0.0)` is deliberate throughout: it also rejects NaN. Index loops
// mirror the formulas (several arrays per index).
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod animation;
pub mod bodies;
pub mod forces;
pub mod inertia;
pub mod integrator;
pub mod joints;
pub mod kinematics;
pub mod linalg;
pub mod outfile;
pub mod output;
pub mod scenario;
pub mod stiffening;
pub mod system;
pub mod timefn;

pub use bodies::{BodyInit, SimBody};
pub use forces::Force;
pub use inertia::{rigid_invariants, BodyInertia};
pub use integrator::{GenAlpha, Integrator, Options, SimError, State, Stats};
pub use joints::{Joint, JointKind, Marker, MarkerEval};
pub use scenario::{Scenario, ScenarioError, Sensor};
pub use stiffening::{BodyStiffening, LoadKind};
pub use system::{Energies, System};
pub use timefn::{TimeFn, VecFn};
