//! Isotropic linear elastic materials and their assignment to elements.

use super::error::FemError;
use crate::mesh::Mesh;

/// Isotropic linear elastic material, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus `E` \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio `ν` [-], in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Density `ρ` [kg/m³].
    pub density: f64,
}

impl Material {
    /// Structural steel: E = 210 GPa, ν = 0.3, ρ = 7850 kg/m³ (the default).
    pub const STEEL: Material = Material {
        youngs_modulus: 210e9,
        poisson_ratio: 0.3,
        density: 7850.0,
    };

    /// A material after checking `E > 0`, `−1 < ν < 0.5`, `ρ > 0` (all finite).
    pub fn try_new(
        youngs_modulus: f64,
        poisson_ratio: f64,
        density: f64,
    ) -> Result<Self, FemError> {
        let bad = |m: String| {
            Err(FemError::InvalidMaterial {
                group: None,
                message: m,
            })
        };
        if !(youngs_modulus.is_finite() && youngs_modulus > 0.0) {
            return bad(format!(
                "Young's modulus must be a positive number of Pa, got {youngs_modulus}"
            ));
        }
        if !(poisson_ratio.is_finite() && poisson_ratio > -1.0 && poisson_ratio < 0.5) {
            return bad(format!(
                "Poisson's ratio must lie in (-1, 0.5), got {poisson_ratio}"
            ));
        }
        if !(density.is_finite() && density > 0.0) {
            return bad(format!(
                "density must be a positive number of kg/m^3, got {density}"
            ));
        }
        Ok(Material {
            youngs_modulus,
            poisson_ratio,
            density,
        })
    }

    /// Lamé parameters `(λ, μ)`:
    /// `λ = E ν / ((1 + ν)(1 − 2ν))`, `μ = E / (2(1 + ν))`.
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }
}

impl Default for Material {
    fn default() -> Self {
        Material::STEEL
    }
}

/// Materials by physical volume group, with a default for elements of no named group.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialAssignment {
    /// Material of elements not in any group listed in `groups`.
    pub default: Material,
    /// `(physical volume group name, material)` pairs.
    pub groups: Vec<(String, Material)>,
}

impl MaterialAssignment {
    /// One material for the whole mesh.
    pub fn uniform(material: Material) -> Self {
        MaterialAssignment {
            default: material,
            groups: Vec::new(),
        }
    }

    /// The material table and, per block and element, an index into it.
    ///
    /// Index 0 is the default material, index `g + 1` the `g`-th group's.
    /// Errors on group names that are no physical volume group of the mesh and on
    /// elements claimed by two groups with different materials.
    pub fn resolve(&self, mesh: &Mesh) -> Result<(Vec<Material>, Vec<Vec<u16>>), FemError> {
        let volume_groups: Vec<_> = mesh.groups.iter().filter(|g| g.dim == 3).collect();
        let mut table = vec![self.default];
        // (entity tag → material index, owning group name)
        let mut by_entity: Vec<(i32, u16, &str)> = Vec::new();
        for (gi, (name, mat)) in self.groups.iter().enumerate() {
            let group = volume_groups
                .iter()
                .find(|g| &g.name == name)
                .ok_or_else(|| FemError::UnknownGroup {
                    path: mesh.path.clone(),
                    name: name.clone(),
                    valid: volume_groups.iter().map(|g| g.name.clone()).collect(),
                })?;
            Material::try_new(mat.youngs_modulus, mat.poisson_ratio, mat.density).map_err(|e| {
                match e {
                    FemError::InvalidMaterial { message, .. } => FemError::InvalidMaterial {
                        group: Some(name.clone()),
                        message,
                    },
                    other => other,
                }
            })?;
            table.push(*mat);
            let index = u16::try_from(gi + 1).expect("fewer than 65535 materials");
            for &ent in &group.entities {
                by_entity.push((ent, index, name.as_str()));
            }
        }
        by_entity.sort_by_key(|&(ent, index, _)| (ent, index));
        let mut per_block = Vec::with_capacity(mesh.blocks.len());
        for block in &mesh.blocks {
            let mut ids = Vec::with_capacity(block.len());
            for (e, &ent) in block.entities.iter().enumerate() {
                let start = by_entity.partition_point(|&(x, _, _)| x < ent);
                let mut chosen: Option<(u16, &str)> = None;
                for &(x, index, name) in &by_entity[start..] {
                    if x != ent {
                        break;
                    }
                    match chosen {
                        None => chosen = Some((index, name)),
                        Some((ci, cname)) if table[ci as usize] != table[index as usize] => {
                            return Err(FemError::ConflictingMaterials {
                                path: mesh.path.clone(),
                                tag: block.tags[e],
                                first: cname.to_string(),
                                second: name.to_string(),
                            })
                        }
                        Some(_) => {}
                    }
                }
                ids.push(chosen.map_or(0, |(i, _)| i));
            }
            per_block.push(ids);
        }
        Ok((table, per_block))
    }
}
