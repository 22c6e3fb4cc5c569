//! The placed body frame and the deformed nodal positions of an animated
//! body (TR05 eq. 5).

use crate::runtime::bodies::SimBody;
use crate::runtime::kinematics::{rotation, Quat, M3, V3};

/// Frame placement `(R, A)` of body `b` in `q`.
pub(crate) fn placed(b: &SimBody, q: &[f64]) -> (V3, M3) {
    let o = b.offset;
    (
        V3::new(q[o], q[o + 1], q[o + 2]),
        rotation(&Quat::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6])),
    )
}

/// Global nodal positions `r_i = R + A (x_i + s Φ_i q_f)` of body `b`
/// (which must have full modes).
pub(crate) fn nodal_positions(b: &SimBody, q: &[f64], scale: f64) -> Vec<V3> {
    let f = b
        .full_modes
        .as_ref()
        .expect("animated bodies have full modes");
    let (r, a) = placed(b, q);
    let qf = &q[b.offset + 7..b.offset + 7 + b.nm()];
    (0..f.node_count())
        .map(|i| {
            let mut u = V3::from(f.positions[i]);
            for (j, qj) in qf.iter().enumerate() {
                let d = f.displacement(i, j);
                u += scale * qj * V3::new(d[0], d[1], d[2]);
            }
            r + a * u
        })
        .collect()
}
