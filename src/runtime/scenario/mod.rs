//! Scenario files (TOML) for `ffr-sim`: bodies, joints, forces, initial
//! conditions, time span and outputs.
//!
//! ```toml
//! [simulation]
//! end_time = 2.0            # [s]
//! step = 1e-3               # [s]
//! rho_inf = 0.8             # spectral radius at infinite frequency, 0..1
//! gravity = [0, 0, -9.81]   # [m/s²], default none
//!
//! [[body]]                  # flexible: a body file, path relative to this file
//! name = "beam"
//! file = "beam.ffrb"
//! position = [0, 0, 0]                       # frame origin R [m]
//! orientation = { axis = [0, 1, 0], angle = 0.0 }   # or { euler_parameters = [...] } / { matrix = [[...]] }
//! angular_velocity = [0, 0, 0]               # global axes [rad/s]
//! modal_coordinates = [0.0, 0.0]             # one per mode (default 0)
//!
//! [[body]]                  # rigid: mass, centre of mass and inertia about it (body axes)
//! name = "weight"
//! mass = 1.0
//! center_of_mass = [0, 0, 0]
//! inertia = [[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 1e-3]]
//!
//! [[joint]]
//! name = "hinge"
//! type = "revolute"          # fixed | spherical | revolute | prismatic
//! a = { body = "beam", interface = "fixed" }   # or point = [x, y, z] in the body frame
//! b = { body = "ground" }    # default; a ground point defaults to a's position at t = 0
//! axis = [0, 1, 0]           # revolute / prismatic axis, global, at t = 0
//! angle = { type = "sine", amplitude = 0.5, frequency = 1.0 }   # revolute only: rotation driver
//!
//! [[force]]
//! type = "point"             # point | spring_damper
//! at = { body = "beam", interface = "tip" }
//! force = [0, 0, -10]        # [N]; or force_table = [[t, fx, fy, fz], ...]
//! scale = { type = "table", points = [[0, 0], [0.1, 1]] }   # optional factor f(t)
//!
//! [output]
//! file = "pendulum.csv"
//! interval = 0.01
//! sensors = [ { type = "position", body = "beam" }, { type = "energy" } ]
//!
//! [animation]                 # needs full modes in the body file
//! file = "pendulum.msh"       # gmsh views; or "pendulum.pvd": VTU series + ParaView index
//! interval = 0.05
//! ```
//!
//! Time functions (`angle`, `scale`) are a number or a table
//! `{ type = "constant" | "table" | "sine" | "polynomial" | "smooth_step", ... }`.
//! Unknown keys are errors; every error names the key path (e.g.
//! `joint[0].a.interface`) and what was expected.

mod build;
mod keypath;
mod outputs;
mod raw;
mod values;

pub use keypath::key_path_at;

use super::integrator::{Options, State};
use super::joints::Marker;
use super::system::System;
use crate::body::Body;
use keypath::line_col;
use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a scenario file: the key path and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// Key path such as `joint[0].axis` (empty for the whole file).
    pub key: String,
    /// Line and column (1-based) when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong / what was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.location {
            write!(f, ":{l}:{c}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

// ------------------------------------------------------- resolved scenario

/// What a CSV column group records.
#[derive(Clone, Debug)]
pub enum Sensor {
    /// Frame origin R of body i.
    Position(usize),
    /// Euler parameters of body i.
    Orientation(usize),
    /// Ṙ of body i.
    Velocity(usize),
    /// Angular velocity (global) of body i.
    AngularVelocity(usize),
    /// Global position of a marker (interface master node or body point).
    Marker(Marker),
    /// Modal coordinates (0-based indices) of body i.
    Modal(usize, Vec<usize>),
    /// Constraint violation: one column per joint, then the largest
    /// Euler-parameter normalisation error.
    ConstraintViolation,
    /// Kinetic, strain, potential and total energy.
    Energy,
    /// Linear momentum and angular momentum about the origin.
    Momentum,
    /// Rotation angle of a revolute joint (index): `atan2(x_a·y_b, x_a·x_b)`,
    /// marker a about the joint axis relative to marker b, in (−π, π].
    JointAngle(usize),
}

/// The CSV output.
#[derive(Clone, Debug)]
pub struct OutputSpec {
    /// CSV path.
    pub file: PathBuf,
    /// Write every this many steps.
    pub every: usize,
    /// Column groups.
    pub sensors: Vec<Sensor>,
}

/// The deformed-mesh animation.
#[derive(Clone, Debug)]
pub struct AnimationSpec {
    /// Output path (`.msh`: gmsh, `.pvd`: VTU series); one file per body,
    /// `<stem>_<body>.<ext>`, when several bodies are animated.
    pub file: PathBuf,
    /// Write every this many steps.
    pub every: usize,
    /// Bodies (indices) to draw.
    pub bodies: Vec<usize>,
    /// Deformation amplification (1 = true scale).
    pub scale: f64,
}

/// A scenario ready to run.
pub struct Scenario {
    /// The system.
    pub system: System,
    /// Initial state (before projection onto the constraints).
    pub state: State,
    /// Integrator options.
    pub options: Options,
    /// End time \[s\].
    pub end_time: f64,
    /// CSV output.
    pub output: OutputSpec,
    /// Optional animation.
    pub animation: Option<AnimationSpec>,
}

pub(crate) struct Ctx<'a> {
    pub(crate) file: &'a Path,
}

impl Ctx<'_> {
    pub(crate) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_path_buf(),
            key: key.into(),
            location: None,
            message: message.into(),
        }
    }
}

impl Scenario {
    /// Reads and builds a scenario file; body files are read with
    /// [`Body::load`], relative to the scenario's directory.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.into(),
            key: String::new(),
            location: None,
            message: format!("cannot read the scenario: {e}"),
        })?;
        Self::from_str(&text, path, &mut |p: &Path| {
            Body::load(p).map_err(|e| e.to_string())
        })
    }

    /// Builds a scenario from its text; `path` names it in errors and is the
    /// base of relative paths; `loader` reads body files.
    pub fn from_str(
        text: &str,
        path: &Path,
        loader: &mut dyn FnMut(&Path) -> Result<Body, String>,
    ) -> Result<Scenario, ScenarioError> {
        let raw: raw::RawScenario = toml::from_str(text).map_err(|e| {
            let span = e.span();
            let key = span
                .clone()
                .map(|s| key_path_at(text, s.start))
                .unwrap_or_default();
            ScenarioError {
                file: path.into(),
                key,
                location: span.map(|s| line_col(text, s.start)),
                message: e.message().to_string(),
            }
        })?;
        let ctx = Ctx { file: path };
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        build::build(&ctx, raw, &base, loader)
    }
}
