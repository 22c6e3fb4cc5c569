//! Command-line overrides of the configuration file.

use super::error::ConfigError;
use super::schema::Config;
use crate::fem::Material;
use crate::mesh::LengthUnit;
use crate::reduce::{InterfaceSpec, Method, Reference};
use std::path::PathBuf;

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
    /// `--no-stiffening` (`Some(false)`).
    pub stiffening: Option<bool>,
    /// `--output FILE`.
    pub output_file: Option<PathBuf>,
}

impl Config {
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
        if o.stiffening.is_some() {
            set("stiffening".into());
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
        if let Some(b) = o.stiffening {
            self.stiffening = b;
        }
        if let Some(f) = o.output_file {
            self.output.file = Some(f);
        }
        self.validate("command line")
    }
}
