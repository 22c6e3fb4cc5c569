//! The resolved scenario: the system, its initial state, the integrator
//! options and the outputs.

use crate::runtime::integrator::{Options, State};
use crate::runtime::joints::Marker;
use crate::runtime::system::System;
use std::path::PathBuf;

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
