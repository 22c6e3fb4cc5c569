//! Reading a configuration file: the TOML text through the file layout of
//! `raw` into a validated [`Config`].

use super::error::ConfigError;
use super::raw::*;
use super::schema::{Config, Output};
use crate::fem::{Material, MaterialAssignment};
use crate::reduce::{Coupling, InterfaceSpec, Method, Reference};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Name of the configuration file looked for beside the mesh.
pub const FILE_NAME: &str = "ffr.toml";

impl Config {
    /// Reads and validates a configuration file.
    pub fn load(path: impl AsRef<Path>) -> Result<Config, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut c = Self::parse(&text, &path.display().to_string())?;
        c.source = Some(path.to_path_buf());
        Ok(c)
    }

    /// Parses and validates configuration text (messages say `<config>`).
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Config, ConfigError> {
        Self::parse(text, "<config>")
    }

    /// `ffr.toml` in the mesh file's directory, if there is one.
    pub fn find_beside(mesh: impl AsRef<Path>) -> Option<PathBuf> {
        let dir = mesh.as_ref().parent().map_or_else(
            || PathBuf::from("."),
            |d| {
                if d.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    d.to_path_buf()
                }
            },
        );
        let p = dir.join(FILE_NAME);
        p.is_file().then_some(p)
    }

    /// Parses and validates configuration text; `origin` (the file name or
    /// `<config>`) names it in messages. The sections are read in file
    /// layout order, so the first error is the same whatever follows it.
    fn parse(text: &str, origin: &str) -> Result<Config, ConfigError> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let (line, column) = line_column(text, span.start);
            ConfigError::Parse {
                origin: origin.into(),
                line,
                column,
                key: key_path(text, span),
                message: e.message().to_string(),
            }
        })?;
        let mut c = Config::default();
        if let Some(u) = raw.mesh.length_unit {
            c.length_unit = u
                .get_ref()
                .parse()
                .map_err(|m| ConfigError::invalid(origin, "mesh.length_unit", m))?;
        }
        c.materials = materials(raw.material, origin)?;
        c.interfaces = interfaces(raw.interfaces, origin)?;
        c.reference = reference(raw.reference, origin)?;
        let red = raw.reduction;
        c.method = match red.method.unwrap_or(RawMethod::Modal) {
            RawMethod::Modal => Method::Modal,
            RawMethod::CraigBampton => Method::CraigBampton,
            RawMethod::Guyan => Method::Guyan,
        };
        c.modes = red.modes;
        c.fmax = red.fmax;
        c.orthonormalize = red.orthonormalize.unwrap_or(true);
        c.sturm_check = red.sturm_check;
        c.stiffening = raw.stiffening.enabled.unwrap_or(true);
        if let Some(d) = raw.damping {
            c.damping = damping(d.get_ref())
                .map_err(|(k, m)| ConfigError::invalid(origin, &format!("damping{k}"), m))?;
        }
        c.output = Output {
            file: raw.output.file.map(PathBuf::from),
            store_full_modes: raw.output.store_full_modes.unwrap_or(false),
        };
        c.validate(origin)?;
        Ok(c)
    }

    /// A commented example configuration (parses as is).
    pub fn example() -> &'static str {
        EXAMPLE
    }
}

const EXAMPLE: &str = include_str!("example.toml");

/// `[material.*]`: the default first (missing keys from steel), then the
/// groups in file order (missing keys from the default).
fn materials(
    raw: BTreeMap<String, Spanned<RawMaterial>>,
    origin: &str,
) -> Result<MaterialAssignment, ConfigError> {
    let mut mats: Vec<(String, Spanned<RawMaterial>)> = raw.into_iter().collect();
    mats.sort_by_key(|(_, m)| m.span().start);
    let mut default = Material::STEEL;
    if let Some((_, m)) = mats.iter().find(|(n, _)| n == "default") {
        default = material(m.get_ref(), Material::STEEL)
            .map_err(|e| ConfigError::invalid(origin, "material.default", e))?;
    }
    let mut materials = MaterialAssignment {
        default,
        groups: Vec::new(),
    };
    for (name, m) in mats.iter().filter(|(n, _)| n != "default") {
        let mat = material(m.get_ref(), default)
            .map_err(|e| ConfigError::invalid(origin, &format!("material.{name}"), e))?;
        materials.groups.push((name.clone(), mat));
    }
    Ok(materials)
}

/// `[interfaces.*]` in file order; a master point must be finite.
fn interfaces(
    raw: BTreeMap<String, Spanned<RawInterface>>,
    origin: &str,
) -> Result<Vec<InterfaceSpec>, ConfigError> {
    let mut ifs: Vec<(String, Spanned<RawInterface>)> = raw.into_iter().collect();
    ifs.sort_by_key(|(_, i)| i.span().start);
    let mut interfaces = Vec::with_capacity(ifs.len());
    for (name, i) in ifs {
        let i = i.into_inner();
        if let Some(p) = i.master {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(ConfigError::invalid(
                    origin,
                    &format!("interfaces.{name}.master"),
                    format!("{p:?} is not a finite point"),
                ));
            }
        }
        let coupling = match i.coupling {
            RawCoupling::Rbe2 => Coupling::Rbe2,
            RawCoupling::Rbe3 => Coupling::Rbe3,
        };
        interfaces.push(InterfaceSpec {
            name,
            coupling,
            master: i.master,
        });
    }
    Ok(interfaces)
}

/// `[reference]`: the condition and the keys it uses (and only those).
fn reference(r: RawReference, origin: &str) -> Result<Reference, ConfigError> {
    let invalid = |key: &str, message: String| ConfigError::invalid(origin, key, message);
    let cond = r.condition.unwrap_or(RawCondition::Free);
    if cond != RawCondition::Clamped && r.interface.is_some() {
        return Err(invalid(
            "reference.interface",
            "is used by condition = \"clamped\" only".into(),
        ));
    }
    if cond != RawCondition::ThreePoint && r.points.is_some() {
        return Err(invalid(
            "reference.points",
            "is used by condition = \"three-point\" only".into(),
        ));
    }
    Ok(match cond {
        RawCondition::Free => Reference::Free,
        RawCondition::Clamped => Reference::Clamped {
            interface: r.interface.ok_or_else(|| {
                invalid(
                    "reference.interface",
                    "condition = \"clamped\" needs the interface to clamp".into(),
                )
            })?,
        },
        RawCondition::ThreePoint => {
            let p = r.points.ok_or_else(|| {
                invalid(
                    "reference.points",
                    "condition = \"three-point\" needs points = [\"A\", \"B\", \"C\"]".into(),
                )
            })?;
            let points: [String; 3] = p.try_into().map_err(|p: Vec<String>| {
                invalid(
                    "reference.points",
                    format!("needs exactly 3 names (A, B, C), got {}", p.len()),
                )
            })?;
            Reference::ThreePoint { points }
        }
    })
}
