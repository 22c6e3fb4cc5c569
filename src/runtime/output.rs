//! CSV output of the sensors of a scenario (one row per output time).

use super::integrator::State;
use super::kinematics::{g_global, Quat, V3};
use super::outfile::StagedStream;
use super::scenario::Sensor;
use super::system::System;
use std::io::{self, Write};
use std::path::Path;

/// Column names of `sensors`, after the time column `t`.
pub fn header(sensors: &[Sensor], sys: &System) -> Vec<String> {
    let mut h = vec!["t".to_string()];
    let name = |i: usize| sys.bodies[i].name.clone();
    for s in sensors {
        match s {
            Sensor::Position(i) => h.extend(["x", "y", "z"].map(|c| format!("{}.{c}", name(*i)))),
            Sensor::Orientation(i) => {
                h.extend(["e0", "e1", "e2", "e3"].map(|c| format!("{}.{c}", name(*i))))
            }
            Sensor::Velocity(i) => {
                h.extend(["vx", "vy", "vz"].map(|c| format!("{}.{c}", name(*i))))
            }
            Sensor::AngularVelocity(i) => {
                h.extend(["wx", "wy", "wz"].map(|c| format!("{}.{c}", name(*i))))
            }
            Sensor::Marker(m) => h.extend(["x", "y", "z"].map(|c| format!("{}.{c}", m.label))),
            Sensor::Modal(i, modes) => {
                h.extend(modes.iter().map(|k| format!("{}.q{}", name(*i), k + 1)))
            }
            Sensor::ConstraintViolation => {
                h.extend(sys.joints.iter().map(|j| format!("{}.violation", j.name)));
                h.push("euler.violation".into());
            }
            Sensor::Energy => {
                h.extend(["kinetic", "strain", "potential", "total"].map(String::from))
            }
            Sensor::Momentum => h.extend(["px", "py", "pz", "hx", "hy", "hz"].map(String::from)),
            Sensor::JointAngle(j) => h.push(format!("{}.angle", sys.joints[*j].name)),
        }
    }
    h
}

/// Sensor values at `state` (same order as [`header`], including `t`).
pub fn values(sensors: &[Sensor], sys: &mut System, st: &State) -> Vec<f64> {
    let mut v = vec![st.t];
    for s in sensors {
        match s {
            Sensor::Position(i) | Sensor::Velocity(i) => {
                let o = sys.bodies[*i].offset;
                let src = if matches!(s, Sensor::Position(_)) {
                    &st.q
                } else {
                    &st.v
                };
                v.extend_from_slice(&src[o..o + 3]);
            }
            Sensor::Orientation(i) => {
                let o = sys.bodies[*i].offset;
                v.extend_from_slice(&st.q[o + 3..o + 7]);
            }
            Sensor::AngularVelocity(i) => {
                let o = sys.bodies[*i].offset;
                let th = Quat::new(st.q[o + 3], st.q[o + 4], st.q[o + 5], st.q[o + 6]);
                let w: V3 =
                    g_global(&th) * Quat::new(st.v[o + 3], st.v[o + 4], st.v[o + 5], st.v[o + 6]);
                v.extend_from_slice(w.as_slice());
            }
            Sensor::Marker(m) => v.extend_from_slice(sys.marker(m, &st.q, &st.v).p.as_slice()),
            Sensor::Modal(i, modes) => {
                let o = sys.bodies[*i].offset + 7;
                v.extend(modes.iter().map(|k| st.q[o + k]));
            }
            Sensor::ConstraintViolation => {
                let (j, b) = sys.violations(st.t, &st.q);
                v.extend(j);
                v.push(b.iter().fold(0.0, |m: f64, x| m.max(*x)));
            }
            Sensor::Energy => {
                let e = sys.energies(&st.q, &st.v);
                v.extend([e.kinetic, e.strain, e.potential, e.total()]);
            }
            Sensor::Momentum => {
                let (p, h) = sys.momenta(&st.q, &st.v);
                v.extend(p.iter().chain(h.iter()));
            }
            Sensor::JointAngle(j) => {
                let joint = sys.joints[*j].clone();
                let ea = sys.marker(&joint.a, &st.q, &st.v);
                let eb = sys.marker(&joint.b, &st.q, &st.v);
                let xa = ea.axes.column(0);
                v.push(xa.dot(&eb.axes.column(1)).atan2(xa.dot(&eb.axes.column(0))));
            }
        }
    }
    v
}

/// A CSV file being written (under a temporary name until
/// [`CsvOutput::commit`]).
pub struct CsvOutput {
    w: StagedStream,
    sensors: Vec<Sensor>,
}

impl CsvOutput {
    /// Creates the (temporary) file and writes the header.
    pub fn create(path: &Path, sensors: &[Sensor], sys: &System) -> io::Result<Self> {
        let mut w = StagedStream::create(path)?;
        writeln!(w, "{}", header(sensors, sys).join(","))?;
        Ok(CsvOutput {
            w,
            sensors: sensors.to_vec(),
        })
    }

    /// Writes the row of `state` (numbers in shortest round-trip form).
    pub fn row(&mut self, sys: &mut System, st: &State) -> io::Result<()> {
        let vals = values(&self.sensors, sys, st);
        let line: Vec<String> = vals.iter().map(|x| format!("{x:e}")).collect();
        writeln!(self.w, "{}", line.join(","))
    }

    /// Writes the buffered rows and renames the file to its target name.
    pub fn commit(&mut self) -> io::Result<()> {
        self.w.commit()
    }
}
