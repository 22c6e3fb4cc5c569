//! Checks of a configuration against the mesh and the reduction: group
//! names, and reduction errors located at the key they are about.

use super::error::ConfigError;
use super::schema::Config;
use crate::mesh::Mesh;
use crate::reduce::ReduceError;
use crate::reduce::Reference;

impl Config {
    /// Checks every group name against the mesh; errors list the valid
    /// names of the dimensions that would be accepted.
    pub fn check_mesh(&self, mesh: &Mesh) -> Result<(), ConfigError> {
        let names = |dims: &[u8]| -> String {
            let label = ["point", "curve", "surface", "volume"];
            dims.iter()
                .rev()
                .map(|&d| {
                    let v: Vec<&str> = mesh
                        .groups
                        .iter()
                        .filter(|g| g.dim == d)
                        .map(|g| g.name.as_str())
                        .collect();
                    format!(
                        "{} groups: {}",
                        label[d as usize],
                        if v.is_empty() {
                            "none".into()
                        } else {
                            v.join(", ")
                        }
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        let has = |name: &str, dims: &[u8]| {
            mesh.groups
                .iter()
                .any(|g| g.name == name && dims.contains(&g.dim))
        };
        let err = |key: String, message: String| ConfigError::Invalid {
            origin: self.origin_of(&key),
            key,
            message,
        };
        for (name, _) in &self.materials.groups {
            if !has(name, &[3]) {
                return Err(err(
                    format!("material.{name}"),
                    format!(
                        "the mesh has no physical volume group '{name}'; {}",
                        names(&[3])
                    ),
                ));
            }
        }
        for i in &self.interfaces {
            if !has(&i.name, &[0, 1, 2]) {
                return Err(err(
                    format!("interfaces.{}", i.name),
                    format!(
                        "the mesh has no surface, curve or point group '{}'; {}",
                        i.name,
                        names(&[0, 1, 2])
                    ),
                ));
            }
        }
        if let Reference::ThreePoint { points } = &self.reference {
            for p in points {
                if !self.interfaces.iter().any(|i| &i.name == p) && !has(p, &[0]) {
                    let ifs: Vec<&str> = self.interfaces.iter().map(|i| i.name.as_str()).collect();
                    return Err(err(
                        "reference.points".into(),
                        format!(
                            "'{p}' is neither an interface ({}) nor a physical point group ({})",
                            if ifs.is_empty() {
                                "none".into()
                            } else {
                                ifs.join(", ")
                            },
                            names(&[0])
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Where `key` was set: `command line` if [`Config::apply`] set it (or
    /// a key containing it), else the file (or `<config>`).
    pub fn origin_of(&self, key: &str) -> String {
        let from_cli = self
            .command_line
            .iter()
            .any(|p| key == p || key.starts_with(&format!("{p}.")));
        match (&self.source, from_cli) {
            (_, true) => "command line".into(),
            (Some(p), false) => p.display().to_string(),
            (None, false) => "<config>".into(),
        }
    }

    /// A reduction error about a configured item, as an error naming the
    /// file (or `command line`) and the key, e.g. `ffr.toml: `interfaces.edge`:
    /// its 41 nodes are collinear …`; `None` for errors that are not about
    /// the configuration (numerical failures).
    pub fn locate(&self, e: &ReduceError) -> Option<ConfigError> {
        let (key, message) = e.config_key()?;
        Some(ConfigError::Invalid {
            origin: self.origin_of(&key),
            key,
            message,
        })
    }
}
