//! The scenario file as serde reads it (unknown keys are errors).

use serde::Deserialize;
use std::fmt;
use std::path::PathBuf;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub(crate) simulation: RawSimulation,
    #[serde(default)]
    pub(crate) body: Vec<RawBody>,
    #[serde(default)]
    pub(crate) joint: Vec<RawJoint>,
    #[serde(default)]
    pub(crate) force: Vec<RawForce>,
    pub(crate) output: Option<RawOutput>,
    pub(crate) animation: Option<RawAnimation>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSimulation {
    pub(crate) end_time: f64,
    pub(crate) step: f64,
    #[serde(default)]
    pub(crate) start_time: f64,
    pub(crate) rho_inf: Option<f64>,
    #[serde(default)]
    pub(crate) gravity: [f64; 3],
    pub(crate) newton_tolerance: Option<f64>,
    pub(crate) constraint_tolerance: Option<f64>,
    pub(crate) max_iterations: Option<usize>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBody {
    pub(crate) name: String,
    pub(crate) file: Option<PathBuf>,
    pub(crate) mass: Option<f64>,
    pub(crate) center_of_mass: Option<[f64; 3]>,
    pub(crate) inertia: Option<[[f64; 3]; 3]>,
    #[serde(default)]
    pub(crate) position: [f64; 3],
    pub(crate) orientation: Option<RawOrientation>,
    #[serde(default)]
    pub(crate) velocity: [f64; 3],
    #[serde(default)]
    pub(crate) angular_velocity: [f64; 3],
    #[serde(default)]
    pub(crate) modal_coordinates: Vec<f64>,
    #[serde(default)]
    pub(crate) modal_velocities: Vec<f64>,
    pub(crate) stiffness_scale: Option<f64>,
    pub(crate) damping_ratio: Option<f64>,
    pub(crate) stiffening: Option<bool>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOrientation {
    pub(crate) axis: Option<[f64; 3]>,
    pub(crate) angle: Option<f64>,
    pub(crate) euler_parameters: Option<[f64; 4]>,
    pub(crate) matrix: Option<[[f64; 3]; 3]>,
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMarker {
    pub(crate) body: Option<String>,
    pub(crate) interface: Option<String>,
    pub(crate) point: Option<[f64; 3]>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawJointType {
    Fixed,
    Spherical,
    Revolute,
    Prismatic,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawJoint {
    pub(crate) name: Option<String>,
    #[serde(rename = "type")]
    pub(crate) kind: RawJointType,
    pub(crate) a: RawMarker,
    pub(crate) b: Option<RawMarker>,
    pub(crate) axis: Option<[f64; 3]>,
    pub(crate) angle: Option<RawTimeFn>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawForceType {
    Point,
    SpringDamper,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Default)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawFrame {
    #[default]
    Global,
    Body,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawForce {
    pub(crate) name: Option<String>,
    #[serde(rename = "type")]
    pub(crate) kind: RawForceType,
    pub(crate) at: Option<RawMarker>,
    pub(crate) force: Option<[f64; 3]>,
    pub(crate) torque: Option<[f64; 3]>,
    pub(crate) force_table: Option<Vec<[f64; 4]>>,
    pub(crate) torque_table: Option<Vec<[f64; 4]>>,
    pub(crate) scale: Option<RawTimeFn>,
    pub(crate) frame: Option<RawFrame>,
    pub(crate) a: Option<RawMarker>,
    pub(crate) b: Option<RawMarker>,
    pub(crate) stiffness: Option<f64>,
    pub(crate) damping: Option<f64>,
    pub(crate) length: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub(crate) file: Option<PathBuf>,
    pub(crate) interval: Option<f64>,
    #[serde(default)]
    pub(crate) sensors: Vec<RawSensor>,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawSensorType {
    Position,
    Orientation,
    Velocity,
    AngularVelocity,
    NodePosition,
    ModalCoordinates,
    ConstraintViolation,
    Energy,
    Momentum,
    JointAngle,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensor {
    #[serde(rename = "type")]
    pub(crate) kind: RawSensorType,
    pub(crate) body: Option<String>,
    pub(crate) interface: Option<String>,
    pub(crate) point: Option<[f64; 3]>,
    pub(crate) modes: Option<Vec<usize>>,
    pub(crate) joint: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAnimation {
    pub(crate) file: PathBuf,
    pub(crate) interval: Option<f64>,
    pub(crate) bodies: Option<Vec<String>>,
    #[serde(default = "one")]
    pub(crate) scale: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(crate) enum RawTimeFnType {
    Constant,
    Table,
    Sine,
    Polynomial,
    SmoothStep,
    SpinUp,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTimeFnTable {
    #[serde(rename = "type")]
    pub(crate) kind: RawTimeFnType,
    pub(crate) value: Option<f64>,
    pub(crate) points: Option<Vec<[f64; 2]>>,
    pub(crate) amplitude: Option<f64>,
    pub(crate) frequency: Option<f64>,
    pub(crate) phase: Option<f64>,
    pub(crate) offset: Option<f64>,
    pub(crate) coefficients: Option<Vec<f64>>,
    pub(crate) t0: Option<f64>,
    pub(crate) t1: Option<f64>,
    pub(crate) v0: Option<f64>,
    pub(crate) v1: Option<f64>,
    pub(crate) omega: Option<f64>,
    pub(crate) duration: Option<f64>,
}

/// A number or a table: custom so that errors inside the table keep serde's
/// precise messages (an untagged enum would only say "did not match").
#[derive(Debug, Clone)]
pub(crate) enum RawTimeFn {
    Number(f64),
    Table(Box<RawTimeFnTable>),
}

impl<'de> Deserialize<'de> for RawTimeFn {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RawTimeFn;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a table { type = \"constant\" | \"table\" | \"sine\" | \"polynomial\" | \"smooth_step\" | \"spin_up\", ... }")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawTimeFn, E> {
                Ok(RawTimeFn::Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawTimeFn, E> {
                Ok(RawTimeFn::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawTimeFn, E> {
                Ok(RawTimeFn::Number(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<RawTimeFn, A::Error> {
                RawTimeFnTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(|t| RawTimeFn::Table(Box::new(t)))
            }
        }
        d.deserialize_any(V)
    }
}
