//! The effective configuration as JSON, as the body file header records it.

use super::schema::{Config, Damping};
use crate::fem::Material;
use crate::reduce::{Coupling, Reference};
use serde_json::{json, Value};

impl Config {
    /// The effective configuration as JSON (for the body file header): the
    /// file's layout with every default filled in; `reduction.modes` is the
    /// count actually used (`0` = all below `fmax`).
    pub fn to_json(&self) -> Value {
        let mat = |m: &Material| json!({ "E": m.youngs_modulus, "nu": m.poisson_ratio, "rho": m.density });
        let mut materials = serde_json::Map::new();
        materials.insert("default".into(), mat(&self.materials.default));
        for (n, m) in &self.materials.groups {
            materials.insert(n.clone(), mat(m));
        }
        let reference = match &self.reference {
            Reference::Free => json!({ "condition": "free" }),
            Reference::Clamped { interface } => {
                json!({ "condition": "clamped", "interface": interface })
            }
            Reference::ThreePoint { points } => {
                json!({ "condition": "three-point", "points": points })
            }
        };
        let damping = match &self.damping {
            Damping::None => Value::Null,
            Damping::Ratio(r) => json!({ "ratio": r }),
            Damping::Ratios(r) => json!({ "ratios": r }),
            Damping::Rayleigh { alpha, beta } => json!({ "rayleigh": [alpha, beta] }),
        };
        json!({
            "mesh": { "length_unit": self.length_unit.symbol() },
            "material": materials,
            "interfaces": self.interfaces.iter().map(|i| json!({
                "name": i.name,
                "coupling": match i.coupling { Coupling::Rbe2 => "rbe2", Coupling::Rbe3 => "rbe3" },
                "master": i.master,
            })).collect::<Vec<_>>(),
            "reference": reference,
            "reduction": {
                "method": self.method.name(),
                "modes": self.reduction().mode_count(),
                "fmax": self.fmax,
                "orthonormalize": self.orthonormalize,
                "sturm_check": self.reduction().sturm_check(),
            },
            "stiffening": { "enabled": self.stiffening },
            "damping": damping,
            "output": { "file": self.output.file.as_ref().map(|p| p.display().to_string()), "store_full_modes": self.output.store_full_modes },
        })
    }
}
