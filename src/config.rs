//! The configuration file (`ffr.toml`): materials, interfaces, reference
//! condition, reduction method and size, and — carried for the next stage —
//! damping and output.
//!
//! ```toml
//! [mesh]
//! length_unit = "mm"                 # m | cm | mm | in (default m)
//! [material.default]                 # elements of no listed group (default steel)
//! E = 210e9                          # Young's modulus [Pa]
//! nu = 0.3                           # Poisson's ratio
//! rho = 7850                         # density [kg/m³]
//! [material.housing]                 # a physical volume group; missing keys
//! E = 70e9                           # are taken from [material.default]
//! [interfaces.bolt]                  # a surface, curve or point group
//! coupling = "rbe2"                  # rbe2 | rbe3
//! master = [70, 30, 5]               # optional, mesh units (default: centroid)
//! [reference]
//! condition = "clamped"              # free | clamped | three-point
//! interface = "bolt"                 # clamped: the interface
//! # points = ["A", "B", "C"]         # three-point: interfaces or point groups
//! [reduction]
//! method = "craig-bampton"           # modal | craig-bampton | guyan
//! modes = 12                         # elastic / fixed-interface normal modes
//! # fmax = 2000                      # Hz: all modes below (with modes: at most that many)
//! orthonormalize = true
//! # sturm_check = true               # default: modal on, craig-bampton off
//! [damping]                          # one of:
//! ratio = 0.02                       # ratios = [..] | rayleigh = [alpha, beta]
//! [output]
//! file = "part.ffrb"
//! store_full_modes = false
//! ```
//!
//! Unknown keys and values are errors naming the key path and listing the
//! valid ones; group names are checked against the mesh by
//! [`Config::check_mesh`], which lists the valid names per dimension. With no
//! file: a free body (mean axes), 12 elastic modes, steel. Command-line
//! options override the file through [`Overrides`].

use crate::fem::{Material, MaterialAssignment};
use crate::mesh::LengthUnit;
use crate::reduce::{self, Coupling, InterfaceSpec, Method, ReductionConfig, Reference};
use serde_json::{json, Value};

mod check;
mod raw;
use raw::*;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Name of the configuration file looked for beside the mesh.
pub const FILE_NAME: &str = "ffr.toml";

/// Why a configuration is unusable.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, or a value of the wrong type.
    #[error("{origin}:{line}:{column}: {}{message}", if key.is_empty() { String::new() } else { format!("`{key}`: ") })]
    Parse {
        /// File name (or `<config>`).
        origin: String,
        /// 1-based line and column.
        line: usize,
        column: usize,
        /// Dotted key path of the offending item.
        key: String,
        /// What is wrong (lists the valid keys or values).
        message: String,
    },
    /// A value that parses but is not valid.
    #[error("{origin}: `{key}`: {message}")]
    Invalid {
        /// File name (or `<config>`, `command line`).
        origin: String,
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// Damping of the reduced body (parsed and validated here, applied by the body stage).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Damping {
    /// No damping given.
    #[default]
    None,
    /// One modal damping ratio for every mode.
    Ratio(f64),
    /// One ratio per mode (the last one repeats).
    Ratios(Vec<f64>),
    /// Rayleigh damping `D = α M + β K`.
    Rayleigh {
        /// Mass coefficient α [1/s].
        alpha: f64,
        /// Stiffness coefficient β \[s\].
        beta: f64,
    },
}

/// Output options (carried for the body stage).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Output {
    /// Body file to write.
    pub file: Option<PathBuf>,
    /// Store the full mode shapes in the body file.
    pub store_full_modes: bool,
}

/// The effective configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Where it was read from (`None`: defaults / string).
    pub source: Option<PathBuf>,
    /// Keys set by [`Config::apply`] (`interfaces.NAME`, `reference`,
    /// `reduction`, …): errors about them say `command line`.
    pub command_line: Vec<String>,
    /// Length unit of the mesh (and of interface master positions).
    pub length_unit: LengthUnit,
    /// Default material and materials per physical volume group (file order).
    pub materials: MaterialAssignment,
    /// Interfaces in file order; master positions in mesh units.
    pub interfaces: Vec<InterfaceSpec>,
    /// Reference condition.
    pub reference: Reference,
    /// Reduction method.
    pub method: Method,
    /// Number of (normal) modes; see [`ReductionConfig::modes`].
    pub modes: Option<usize>,
    /// Frequency cutoff \[Hz\].
    pub fmax: Option<f64>,
    /// Orthonormalise Craig–Bampton / Guyan bases.
    pub orthonormalize: bool,
    /// Sturm check of the eigen solve (`None`: modal on, Craig–Bampton off).
    pub sturm_check: Option<bool>,
    /// Damping.
    pub damping: Damping,
    /// Output.
    pub output: Output,
}

impl Default for Config {
    /// Free body (mean axes), 12 elastic modes, steel.
    fn default() -> Self {
        Config {
            source: None,
            command_line: Vec::new(),
            length_unit: LengthUnit::Metre,
            materials: MaterialAssignment::uniform(Material::STEEL),
            interfaces: Vec::new(),
            reference: Reference::Free,
            method: Method::Modal,
            modes: None,
            fmax: None,
            orthonormalize: true,
            sturm_check: None,
            damping: Damping::None,
            output: Output::default(),
        }
    }
}

/// Command-line overrides (`None` / empty: keep the file's value).
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--length-unit`.
    pub length_unit: Option<LengthUnit>,
    /// `--material GROUP=E,NU,RHO` (`default` for the default material).
    pub materials: Vec<(String, Material)>,
    /// `--interface GROUP=rbe2|rbe3`: replaces the coupling of a configured
    /// interface (its master stays) or adds one.
    pub interfaces: Vec<InterfaceSpec>,
    /// `--reference`.
    pub reference: Option<Reference>,
    /// `--method`.
    pub method: Option<Method>,
    /// `-n`: with `fmax`, replaces both of the file's size keys.
    pub modes: Option<usize>,
    /// `--fmax`.
    pub fmax: Option<f64>,
    /// `--orthonormalize true|false`.
    pub orthonormalize: Option<bool>,
    /// `--sturm-check true|false`.
    pub sturm_check: Option<bool>,
    /// `--output FILE`.
    pub output_file: Option<PathBuf>,
}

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
        let invalid = |key: &str, message: String| ConfigError::Invalid {
            origin: origin.into(),
            key: key.into(),
            message,
        };
        let mut c = Config::default();
        if let Some(u) = raw.mesh.length_unit {
            c.length_unit = u
                .get_ref()
                .parse()
                .map_err(|m| invalid("mesh.length_unit", m))?;
        }
        // Materials: the default first, then the groups in file order.
        let mut mats: Vec<(String, Spanned<RawMaterial>)> = raw.material.into_iter().collect();
        mats.sort_by_key(|(_, m)| m.span().start);
        let mut default = Material::STEEL;
        if let Some((_, m)) = mats.iter().find(|(n, _)| n == "default") {
            default = material(m.get_ref(), Material::STEEL)
                .map_err(|e| invalid("material.default", e))?;
        }
        c.materials = MaterialAssignment {
            default,
            groups: Vec::new(),
        };
        for (name, m) in mats.iter().filter(|(n, _)| n != "default") {
            let mat = material(m.get_ref(), default)
                .map_err(|e| invalid(&format!("material.{name}"), e))?;
            c.materials.groups.push((name.clone(), mat));
        }
        let mut ifs: Vec<(String, Spanned<RawInterface>)> = raw.interfaces.into_iter().collect();
        ifs.sort_by_key(|(_, i)| i.span().start);
        for (name, i) in ifs {
            let i = i.into_inner();
            if let Some(p) = i.master {
                if !p.iter().all(|v| v.is_finite()) {
                    return Err(invalid(
                        &format!("interfaces.{name}.master"),
                        format!("{p:?} is not a finite point"),
                    ));
                }
            }
            let coupling = match i.coupling {
                RawCoupling::Rbe2 => Coupling::Rbe2,
                RawCoupling::Rbe3 => Coupling::Rbe3,
            };
            c.interfaces.push(InterfaceSpec {
                name,
                coupling,
                master: i.master,
            });
        }
        let r = raw.reference;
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
        c.reference = match cond {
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
        };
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
        if let Some(d) = raw.damping {
            c.damping =
                damping(d.get_ref()).map_err(|(k, m)| invalid(&format!("damping{k}"), m))?;
        }
        c.output = Output {
            file: raw.output.file.map(PathBuf::from),
            store_full_modes: raw.output.store_full_modes.unwrap_or(false),
        };
        c.validate(origin)?;
        Ok(c)
    }

    /// Mesh-independent consistency checks (also after [`Config::apply`]).
    fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let invalid = |key: &str, message: String| ConfigError::Invalid {
            origin: origin.into(),
            key: key.into(),
            message,
        };
        if let Reference::Clamped { interface } = &self.reference {
            if !self.interfaces.iter().any(|i| &i.name == interface) {
                let valid: Vec<&str> = self.interfaces.iter().map(|i| i.name.as_str()).collect();
                return Err(invalid(
                    "reference.interface",
                    format!(
                        "'{interface}' is not an interface; configured interfaces: {} (add [interfaces.{interface}])",
                        if valid.is_empty() { "none".into() } else { valid.join(", ") }
                    ),
                ));
            }
        }
        reduce::validate(&self.reduction()).map_err(|e| {
            invalid(
                "reduction",
                e.to_string()
                    .trim_start_matches("invalid reduction configuration: ")
                    .to_string(),
            )
        })
    }

    /// Applies command-line overrides, then re-validates.
    pub fn apply(&mut self, o: Overrides) -> Result<(), ConfigError> {
        let mut set = |key: String| {
            if !self.command_line.contains(&key) {
                self.command_line.push(key);
            }
        };
        if o.length_unit.is_some() {
            set("mesh.length_unit".into());
        }
        for (name, _) in &o.materials {
            set(format!("material.{name}"));
        }
        for i in &o.interfaces {
            set(format!("interfaces.{}", i.name));
        }
        if o.reference.is_some() {
            set("reference".into());
        }
        if o.method.is_some()
            || o.modes.is_some()
            || o.fmax.is_some()
            || o.orthonormalize.is_some()
            || o.sturm_check.is_some()
        {
            set("reduction".into());
        }
        if o.output_file.is_some() {
            set("output.file".into());
        }
        if let Some(u) = o.length_unit {
            self.length_unit = u;
        }
        for (name, m) in o.materials {
            if name == "default" {
                self.materials.default = m;
            } else if let Some(slot) = self.materials.groups.iter_mut().find(|(n, _)| *n == name) {
                slot.1 = m;
            } else {
                self.materials.groups.push((name, m));
            }
        }
        for i in o.interfaces {
            match self.interfaces.iter_mut().find(|x| x.name == i.name) {
                Some(slot) => slot.coupling = i.coupling,
                None => self.interfaces.push(i),
            }
        }
        if let Some(r) = o.reference {
            self.reference = r;
        }
        if let Some(m) = o.method {
            self.method = m;
            if m == Method::Guyan {
                (self.modes, self.fmax) = (None, None);
            }
        }
        if o.modes.is_some() || o.fmax.is_some() {
            (self.modes, self.fmax) = (o.modes, o.fmax);
        }
        if let Some(b) = o.orthonormalize {
            self.orthonormalize = b;
        }
        if let Some(b) = o.sturm_check {
            self.sturm_check = Some(b);
        }
        if let Some(f) = o.output_file {
            self.output.file = Some(f);
        }
        self.validate("command line")
    }

    /// The reduction input, master positions converted to metres.
    pub fn reduction(&self) -> ReductionConfig {
        let s = self.length_unit.to_metres();
        ReductionConfig {
            interfaces: self
                .interfaces
                .iter()
                .map(|i| InterfaceSpec {
                    master: i.master.map(|p| p.map(|v| v * s)),
                    ..i.clone()
                })
                .collect(),
            reference: self.reference.clone(),
            method: self.method,
            modes: self.modes,
            fmax: self.fmax,
            orthonormalize: self.orthonormalize,
            sturm_check: self.sturm_check,
        }
    }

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
            "damping": damping,
            "output": { "file": self.output.file.as_ref().map(|p| p.display().to_string()), "store_full_modes": self.output.store_full_modes },
        })
    }

    /// A commented example configuration (parses as is).
    pub fn example() -> &'static str {
        EXAMPLE
    }
}

const EXAMPLE: &str = include_str!("config/example.toml");
