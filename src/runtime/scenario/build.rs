//! From the raw scenario to a [`System`], initial state, options and
//! outputs, with key-path errors, in the steps of the file's tables.

use super::body::add_body;
use super::error::{Ctx, ScenarioError};
use super::force::add_force;
use super::joint::add_joint;
use super::outputs::outputs;
use super::raw::RawScenario;
use super::simulation::options;
use super::types::Scenario;
use crate::body::Body;
use crate::runtime::bodies::BodyInit;
use crate::runtime::integrator::State;
use crate::runtime::system::System;
use std::path::Path;

/// Builds the scenario; `base` resolves relative paths, `loader` reads body files.
///
/// The steps follow the file: `[simulation]` (options), the `[[body]]`
/// tables and their initial state, then `[[joint]]` and `[[force]]`, whose
/// markers are placed in that initial state, and `[output]` /
/// `[animation]`. The first error found is returned.
pub(crate) fn build(
    ctx: &Ctx,
    raw: RawScenario,
    base: &Path,
    loader: &mut dyn FnMut(&Path) -> Result<Body, String>,
) -> Result<Scenario, ScenarioError> {
    let s = &raw.simulation;
    let options = options(ctx, s)?;
    let mut sys = System::new(s.gravity);
    if raw.body.is_empty() {
        return Err(ctx.err("body", "expected at least one [[body]]"));
    }
    let mut inits = Vec::new();
    for (i, b) in raw.body.iter().enumerate() {
        inits.push(add_body(ctx, &mut sys, i, b, base, loader)?);
    }
    let (q, v) = initial_state(ctx, &sys, &inits)?;
    for (i, j) in raw.joint.iter().enumerate() {
        add_joint(ctx, &mut sys, &q, i, j)?;
    }
    for (i, f) in raw.force.iter().enumerate() {
        add_force(ctx, &mut sys, &q, i, f)?;
    }
    let (output, animation) = outputs(ctx, &sys, &q, s.step, base, raw.output, raw.animation)?;
    Ok(Scenario {
        system: sys,
        state: State {
            t: s.start_time,
            q,
            v,
            qdd: Vec::new(),
            lambda: Vec::new(),
        },
        options,
        end_time: s.end_time,
        output,
        animation,
    })
}

/// The generalised positions `q` and velocities `v` of every body at the
/// start (frame origin, Euler parameters, modal coordinates; TR05 eq. 1–8),
/// before projection onto the constraints.
fn initial_state(
    ctx: &Ctx,
    sys: &System,
    inits: &[BodyInit],
) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
    let n = sys.nq();
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    for (i, init) in inits.iter().enumerate() {
        sys.set_initial(i, init, &mut q, &mut v)
            .map_err(|e| ctx.err(format!("body[{i}]"), e))?;
    }
    Ok((q, v))
}
