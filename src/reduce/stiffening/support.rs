//! The temporary statically determinate 3-2-1 support of a free body's
//! inertia-relief solve.
//!
//! Three well-separated nodes whose three translations are all retained
//! coordinates: `A` farthest from the body origin, `B` farthest from `A`,
//! `C` farthest from the line `AB`. All three DOFs of `A`, two of `B` and
//! one of `C` are fixed; of the nine choices of components at `B` and `C`
//! the one whose `6 × 6` restriction of the rigid modes `R` (rotation
//! columns divided by `|AB|`, so that all columns are dimensionless) has the
//! largest `|det|` is taken (first on ties). A non-singular restriction
//! is what makes the support statically determinate: it removes the six
//! rigid motions and nothing else, so a self-balanced load produces no
//! reactions.

use super::super::error::ReduceError;
use super::super::model::{ConstrainedModel, DofKind};
use crate::mesh::Mesh;
use faer::MatRef;
use nalgebra::Matrix6;

/// Smallest accepted `|det|` of the normalised restriction of `R`.
const MIN_DET: f64 = 1e-8;

/// The six retained coordinates of the support (see the module
/// documentation), ascending.
pub(crate) fn three_two_one(
    mesh: &Mesh,
    model: &ConstrainedModel,
    rigid: MatRef<'_, f64>,
) -> Result<[usize; 6], ReduceError> {
    let mut slots: Vec<[Option<usize>; 3]> = vec![[None; 3]; model.nodes];
    for (z, d) in model.dofs.iter().enumerate() {
        if let DofKind::Node { node, component } = *d {
            slots[node][component as usize] = Some(z);
        }
    }
    let candidates: Vec<(usize, [usize; 3], [f64; 3])> = (0..model.nodes)
        .filter_map(|node| {
            let [Some(x), Some(y), Some(z)] = slots[node] else {
                return None;
            };
            Some((node, [x, y, z], model.frame.to_body(mesh.nodes[node])))
        })
        .collect();
    let degenerate = || {
        ReduceError::Numerical(
            "inertia relief: no three well-separated free nodes for the temporary 3-2-1 support"
                .into(),
        )
    };
    let farthest = |score: &dyn Fn([f64; 3]) -> f64| {
        let mut best: Option<(usize, f64)> = None;
        for (k, c) in candidates.iter().enumerate() {
            let s = score(c.2);
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((k, s));
            }
        }
        best.map(|(k, _)| candidates[k])
    };
    let a = farthest(&|x| norm(x)).ok_or_else(degenerate)?;
    let b = farthest(&|x| norm(sub(x, a.2))).ok_or_else(degenerate)?;
    let ab = sub(b.2, a.2);
    let c = farthest(&|x| norm(cross(sub(x, a.2), ab))).ok_or_else(degenerate)?;
    let length = norm(ab);
    if !(length > 0.0) {
        return Err(degenerate());
    }
    let pairs = [[0, 1], [0, 2], [1, 2]];
    let mut best: Option<([usize; 6], f64)> = None;
    for p in pairs {
        for q in 0..3 {
            let rows = [a.1[0], a.1[1], a.1[2], b.1[p[0]], b.1[p[1]], c.1[q]];
            let s = Matrix6::from_fn(|i, j| {
                let scale = if j < 3 { 1.0 } else { 1.0 / length };
                rigid[(rows[i], j)] * scale
            });
            let det = s.determinant().abs();
            if best.is_none_or(|(_, d)| det > d) {
                best = Some((rows, det));
            }
        }
    }
    match best {
        Some((mut rows, det)) if det > MIN_DET => {
            rows.sort_unstable();
            Ok(rows)
        }
        _ => Err(degenerate()),
    }
}

fn sub(x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
}

fn cross(x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ]
}

fn norm(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}
