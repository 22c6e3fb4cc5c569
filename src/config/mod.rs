//! The configuration file (`ffr.toml`): materials, interfaces, reference
//! condition, reduction method and size, geometric stiffening, and — carried
//! for the next stage — damping and output.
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
//! [stiffening]
//! enabled = true                     # geometric stiffness of the unit load cases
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

// Each file uses only those below it: `load` reads the file through the
// layout of `raw` into the types of `schema`; `overrides`, `check` and
// `json` work on a loaded configuration; `error` is a leaf.
mod check;
mod error;
mod json;
mod load;
mod overrides;
mod raw;
mod schema;

pub use error::ConfigError;
pub use load::FILE_NAME;
pub use overrides::Overrides;
pub use schema::{Config, Damping, Output};
