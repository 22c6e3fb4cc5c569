//! Unit load cases of geometric stiffening and their projected geometric
//! stiffness matrices (DESIGN.md "Geometric stiffening and stresses").
//!
//! Each case is a unit load in the body frame. Inertial cases are the
//! d'Alembert body force `b = −ρ a(x̄)` of a rigid frame motion, with `x̄`
//! the undeformed position in the body frame (about the body origin):
//!
//! ```text
//! a(x̄) = a_O + α × x̄ + ω × (ω × x̄)
//!      = Σ_k a_O,k e_k + Σ_k α_k (e_k × x̄) + Σ_{i≤j} ω_i ω_j c_ij(x̄),
//! c_ii(x̄) = e_i x̄_i − x̄,      c_ij(x̄) = e_i x̄_j + e_j x̄_i   (i < j),
//! ```
//!
//! so that the body force of the angular velocity ω is
//! `−ρ ω × (ω × x̄) = −ρ Σ_{i≤j} ω_i ω_j c_ij(x̄)`. The coefficients `p_j` that
//! the runtime multiplies the cases with are, in body axes: the frame
//! origin's acceleration minus gravity `Aᵀ(R̈ − g)`, the angular
//! acceleration `ω̄̇`, the products `ω̄_i ω̄_j`, and the force and moment
//! (about the master) that act on the body at each interface master.
//!
//! With the static stress `σ_j` of case j, `K̄_G^j = Φᵀ (G(σ_j) ⊗ I₃) Φ`,
//! `G(σ)_ab = ∫ ∇N_aᵀ σ ∇N_b dV`, and the stiffened reduced stiffness is
//! `K_eff = K_ff + Σ_j p_j K̄_G^j`.

use faer::Mat;

/// Axis names, body axes.
const AXES: [&str; 3] = ["x", "y", "z"];

/// One unit load case in the body frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LoadCase {
    /// Unit acceleration of the frame origin along body axis `axis`
    /// (body force `−ρ e_axis`). Gravity `g` enters as `−g`.
    Acceleration {
        /// 0, 1, 2 = x̄, ȳ, z̄.
        axis: u8,
    },
    /// Unit angular acceleration about body axis `axis` (body force
    /// `−ρ e_axis × x̄`).
    AngularAcceleration {
        /// 0, 1, 2 = x̄, ȳ, z̄.
        axis: u8,
    },
    /// Unit product `ω_i ω_j` (`i ≤ j`) of the angular velocity (body force
    /// `−ρ c_ij(x̄)`, module documentation).
    Centrifugal {
        /// First axis.
        i: u8,
        /// Second axis, `j ≥ i`.
        j: u8,
    },
    /// Unit force along (`dof` 0–2) or moment about (`dof` 3–5) body axis
    /// `dof mod 3` on the master node of an interface.
    Interface {
        /// Interface name.
        interface: String,
        /// Master DOF, 0..6.
        dof: u8,
    },
}

impl LoadCase {
    /// The 12 inertial cases in storage order: accelerations x, y, z;
    /// angular accelerations x, y, z; products xx, xy, xz, yy, yz, zz.
    pub fn inertial() -> Vec<LoadCase> {
        let mut v: Vec<LoadCase> = (0..3).map(|axis| LoadCase::Acceleration { axis }).collect();
        v.extend((0..3).map(|axis| LoadCase::AngularAcceleration { axis }));
        for i in 0..3 {
            for j in i..3 {
                v.push(LoadCase::Centrifugal { i, j });
            }
        }
        v
    }

    /// All cases of a body with these interfaces, in storage order: the
    /// inertial cases, then per interface (configuration order) the forces
    /// x, y, z and moments x, y, z.
    pub fn all<'a>(interfaces: impl IntoIterator<Item = &'a str>) -> Vec<LoadCase> {
        let mut v = Self::inertial();
        for name in interfaces {
            v.extend((0..6).map(|dof| LoadCase::Interface {
                interface: name.to_string(),
                dof,
            }));
        }
        v
    }

    /// Name of the case, which is also the body-file tensor name after
    /// `stiffening/`: `acceleration_x`, `angular_acceleration_y`,
    /// `omega_xz`, `interfaces/<name>/force_x`, `interfaces/<name>/moment_z`.
    pub fn name(&self) -> String {
        match self {
            LoadCase::Acceleration { axis } => format!("acceleration_{}", AXES[*axis as usize]),
            LoadCase::AngularAcceleration { axis } => {
                format!("angular_acceleration_{}", AXES[*axis as usize])
            }
            LoadCase::Centrifugal { i, j } => {
                format!("omega_{}{}", AXES[*i as usize], AXES[*j as usize])
            }
            LoadCase::Interface { interface, dof } => {
                let what = if *dof < 3 { "force" } else { "moment" };
                format!(
                    "interfaces/{interface}/{what}_{}",
                    AXES[(*dof % 3) as usize]
                )
            }
        }
    }

    /// The case called `name` (inverse of [`LoadCase::name`]).
    pub fn from_name(name: &str) -> Option<LoadCase> {
        let axis = |s: &str| AXES.iter().position(|a| *a == s).map(|k| k as u8);
        if let Some(rest) = name.strip_prefix("interfaces/") {
            let (iface, what) = rest.rsplit_once('/')?;
            let (kind, ax) = what.split_once('_')?;
            let k = axis(ax)?;
            let dof = match kind {
                "force" => k,
                "moment" => 3 + k,
                _ => return None,
            };
            return (!iface.is_empty()).then(|| LoadCase::Interface {
                interface: iface.to_string(),
                dof,
            });
        }
        if let Some(ax) = name.strip_prefix("angular_acceleration_") {
            return axis(ax).map(|axis| LoadCase::AngularAcceleration { axis });
        }
        if let Some(ax) = name.strip_prefix("acceleration_") {
            return axis(ax).map(|axis| LoadCase::Acceleration { axis });
        }
        let pair = name.strip_prefix("omega_")?;
        let mut c = pair.chars();
        let (a, b) = (c.next()?, c.next()?);
        if c.next().is_some() {
            return None;
        }
        let (i, j) = (axis(&a.to_string())?, axis(&b.to_string())?);
        (i <= j).then_some(LoadCase::Centrifugal { i, j })
    }
}

/// One load case with its projected geometric stiffness.
#[derive(Clone, Debug, PartialEq)]
pub struct StiffeningCase {
    /// The unit load.
    pub load: LoadCase,
    /// `K̄_G^j = Φᵀ K_G(σ_j) Φ` (m × m, symmetric) [N/m per unit q_f² per
    /// unit load].
    pub matrix: Mat<f64>,
}

/// The geometric stiffness of a body's unit load cases, in
/// [`LoadCase::all`] order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Stiffening {
    /// The cases.
    pub cases: Vec<StiffeningCase>,
}

impl Stiffening {
    /// Number of load cases.
    pub fn len(&self) -> usize {
        self.cases.len()
    }

    /// True when there is no case.
    pub fn is_empty(&self) -> bool {
        self.cases.is_empty()
    }

    /// The case `load`, if stored.
    pub fn case(&self, load: &LoadCase) -> Option<&StiffeningCase> {
        self.cases.iter().find(|c| &c.load == load)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_in_storage_order() {
        let all = LoadCase::all(["hub", "tip/face"]);
        assert_eq!(all.len(), 12 + 12);
        assert_eq!(all[0].name(), "acceleration_x");
        assert_eq!(all[5].name(), "angular_acceleration_z");
        assert_eq!(all[7].name(), "omega_xy");
        assert_eq!(all[11].name(), "omega_zz");
        assert_eq!(all[12].name(), "interfaces/hub/force_x");
        assert_eq!(all[23].name(), "interfaces/tip/face/moment_z");
        for c in &all {
            assert_eq!(
                LoadCase::from_name(&c.name()).as_ref(),
                Some(c),
                "{}",
                c.name()
            );
        }
        for bad in [
            "omega_yx",
            "omega_x",
            "acceleration_w",
            "interfaces//force_x",
            "interfaces/a/torque_x",
        ] {
            assert_eq!(LoadCase::from_name(bad), None, "{bad}");
        }
    }
}
