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
//! stiffening = false        # geometric stiffening off (default: on if the body file has it)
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
//! # angle = { type = "spin_up", omega = 6.0, duration = 15.0 }  # spin-up to 6 rad/s in 15 s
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
//! `{ type = "constant" | "table" | "sine" | "polynomial" | "smooth_step" | "spin_up", ... }`
//! ([`crate::runtime::TimeFn`]; `spin_up` takes `omega` \[rad/s\] and
//! `duration` \[s\]: the angle of the Kane–Ryan–Banerjee spin-up).
//! Unknown keys are errors; every error names the key path (e.g.
//! `joint[0].a.interface`) and what was expected.

// Each file uses only those below it: `build` makes a scenario in steps
// (`simulation`, `body`, `joint`, `force`, `outputs`) from the file layout of
// `raw`, with the value readers of `values`, into the types of `types`;
// `error` and `keypath` are leaves.
mod body;
mod build;
mod error;
mod force;
mod joint;
mod keypath;
mod outputs;
mod raw;
mod simulation;
mod types;
mod values;

pub use error::ScenarioError;
pub use keypath::key_path_at;
pub use types::{AnimationSpec, OutputSpec, Scenario, Sensor};

use crate::body::Body;
use error::Ctx;
use keypath::line_col;
use std::path::Path;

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
