//! Bodies of a simulated system: flexible (from a [`Body`]) or rigid (mass,
//! centre of mass, inertia), both represented by their inertia invariants.

use super::inertia::{rigid_invariants, BodyInertia};
use super::kinematics::{from_axis_angle, Quat, V3};
use super::stiffening::BodyStiffening;
use crate::body::{Body, FullModes, Interface, Invariants, Stiffening};

/// Why a flexible body without stiffening has none.
pub const NO_TENSORS: &str =
    "the body file has no stiffening tensors (format 2, or reduced without stiffening)";

/// One body of a [`super::System`].
#[derive(Clone, Debug)]
pub struct SimBody {
    /// Name (unique in the system).
    pub name: String,
    /// Invariants in runtime layout.
    pub inertia: BodyInertia,
    /// `K_ff` (m × m, column-major: entry (r, c) at `c·m + r`).
    pub k_ff: Vec<f64>,
    /// `D_ff` (m × m, column-major).
    pub d_ff: Vec<f64>,
    /// Interface master nodes.
    pub interfaces: Vec<Interface>,
    /// Full modes for animation, if the body file has them.
    pub full_modes: Option<FullModes>,
    /// Offset of this body's coordinates in the system vector.
    pub offset: usize,
    /// Characteristic length `√(tr I_kl / m)` (at least 1 mm) \[m\].
    pub length: f64,
    /// Displacement per unit modal coordinate, `√(m_ff,ii / m)` \[m\].
    pub mode_scale: Vec<f64>,
    /// Geometric stiffening of the unit load cases, if the body has it and
    /// it is on ([`super::stiffening`]).
    pub stiffening: Option<BodyStiffening>,
    /// Stiffening was turned off (`stiffening = false`) although present.
    pub stiffening_disabled: bool,
}

fn cols(m: &faer::Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

impl SimBody {
    /// A body from invariants and interfaces.
    pub fn from_invariants(
        name: &str,
        inv: &Invariants,
        interfaces: Vec<Interface>,
    ) -> Result<Self, String> {
        let inertia = BodyInertia::from_invariants(inv)?;
        let nm = inertia.nm;
        for i in &interfaces {
            let ok = |m: &faer::Mat<f64>| m.nrows() == 3 && m.ncols() == nm;
            if !ok(&i.translation) || !ok(&i.rotation) {
                return Err(format!(
                    "interface '{}' has shapes {}×{} / {}×{}, expected 3×{nm}",
                    i.name,
                    i.translation.nrows(),
                    i.translation.ncols(),
                    i.rotation.nrows(),
                    i.rotation.ncols()
                ));
            }
        }
        let length = ((inertia.i0.trace() - inertia.s0.norm_squared() / inertia.mass)
            / inertia.mass)
            .max(0.0)
            .sqrt()
            .max(1e-3);
        let mode_scale = (0..nm)
            .map(|i| (inertia.m_ff[i * nm + i] / inertia.mass).max(0.0).sqrt())
            .collect::<Vec<_>>();
        if mode_scale.iter().any(|s| !(*s > 0.0)) {
            return Err("m_ff has a non-positive diagonal entry".into());
        }
        Ok(SimBody {
            name: name.to_string(),
            k_ff: cols(&inv.k_ff),
            d_ff: cols(&inv.d_ff),
            inertia,
            interfaces,
            full_modes: None,
            offset: 0,
            length,
            mode_scale,
            stiffening: None,
            stiffening_disabled: false,
        })
    }

    /// A flexible body from a body file's [`Body`].
    pub fn flexible(name: &str, body: &Body) -> Result<Self, String> {
        let mut b = Self::from_invariants(name, &body.invariants, body.interfaces.clone())?;
        b.full_modes = body.full_modes.clone();
        if let Some(st) = body.stiffening.as_ref().filter(|s| !s.is_empty()) {
            b.set_stiffening(st)?;
        }
        Ok(b)
    }

    /// Attaches the geometric stiffening `st` (load cases resolved against
    /// the body's interfaces; `K̄_G^j` must be m × m).
    pub fn set_stiffening(&mut self, st: &Stiffening) -> Result<(), String> {
        self.stiffening = Some(BodyStiffening::resolve(st, &self.interfaces, self.nm())?);
        self.stiffening_disabled = false;
        Ok(())
    }

    /// Turns the geometric stiffening off (if the body has it).
    pub fn disable_stiffening(&mut self) {
        if self.stiffening.take().is_some() {
            self.stiffening_disabled = true;
        }
    }

    /// One line on the body's stiffening, e.g. `stiffened, 24 load cases`.
    pub fn stiffening_summary(&self) -> String {
        match &self.stiffening {
            Some(s) => format!("stiffened, {} load cases", s.len()),
            None if self.nm() == 0 => "rigid".into(),
            None if self.stiffening_disabled => "not stiffened: stiffening = false".into(),
            None => format!("not stiffened: {NO_TENSORS}"),
        }
    }

    /// A rigid body: mass \[kg\], centre of mass and inertia tensor about the
    /// centre of mass, both in body axes.
    pub fn rigid(
        name: &str,
        mass: f64,
        com: [f64; 3],
        inertia: [[f64; 3]; 3],
    ) -> Result<Self, String> {
        Self::from_invariants(name, &rigid_invariants(mass, com, inertia), Vec::new())
    }

    /// Number of modal coordinates.
    pub fn nm(&self) -> usize {
        self.inertia.nm
    }

    /// Number of coordinates `7 + m`.
    pub fn nq(&self) -> usize {
        7 + self.inertia.nm
    }

    /// Multiplies `K_ff` (and, to keep modal damping ratios, `D_ff` by the
    /// square root), e.g. to study the rigid limit (Young's modulus × s).
    pub fn scale_stiffness(&mut self, s: f64) {
        self.k_ff.iter_mut().for_each(|k| *k *= s);
        self.d_ff.iter_mut().for_each(|d| *d *= s.sqrt());
    }

    /// Replaces `D_ff` by modal damping `2 ζ √(k_ii m_ii)` on the diagonal.
    pub fn set_modal_damping(&mut self, zeta: f64) {
        let nm = self.nm();
        self.d_ff.fill(0.0);
        for i in 0..nm {
            self.d_ff[i * nm + i] = 2.0
                * zeta
                * (self.k_ff[i * nm + i] * self.inertia.m_ff[i * nm + i])
                    .max(0.0)
                    .sqrt();
        }
    }

    /// Index of the interface called `name`.
    pub fn interface(&self, name: &str) -> Option<usize> {
        self.interfaces.iter().position(|i| i.name == name)
    }
}

/// Initial conditions of one body.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyInit {
    /// Frame origin R \[m\].
    pub position: V3,
    /// Orientation (normalised on use).
    pub orientation: Quat,
    /// Frame origin velocity Ṙ \[m/s\].
    pub velocity: V3,
    /// Angular velocity in global axes ω \[rad/s\].
    pub angular_velocity: V3,
    /// Modal coordinates q_f (empty = zero).
    pub modal: Vec<f64>,
    /// Modal velocities q̇_f (empty = zero).
    pub modal_velocity: Vec<f64>,
}

impl Default for BodyInit {
    fn default() -> Self {
        BodyInit {
            position: V3::zeros(),
            orientation: from_axis_angle(&V3::z(), 0.0),
            velocity: V3::zeros(),
            angular_velocity: V3::zeros(),
            modal: Vec::new(),
            modal_velocity: Vec::new(),
        }
    }
}
