//! Coordinates and titles shared by the mesh exports (`msh`, `vtu`).

use super::super::types::Body;
use super::options::OutputFrame;

/// Position and displacement maps of an [`OutputFrame`].
pub(crate) struct FrameMap {
    origin: [f64; 3],
    /// `Aᵀ` (columns = body axes in mesh coordinates) or identity.
    at: [[f64; 3]; 3],
}

impl FrameMap {
    pub(crate) fn new(body: &Body, frame: OutputFrame) -> FrameMap {
        match frame {
            OutputFrame::Body => FrameMap {
                origin: [0.0; 3],
                at: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            },
            OutputFrame::Mesh => {
                let a = body.metadata.frame_axes;
                FrameMap {
                    origin: body.metadata.frame_origin,
                    at: std::array::from_fn(|i| std::array::from_fn(|j| a[j][i])),
                }
            }
        }
    }

    pub(crate) fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.at[i][0] * v[0] + self.at[i][1] * v[1] + self.at[i][2] * v[2])
    }

    pub(crate) fn point(&self, x: [f64; 3]) -> [f64; 3] {
        let r = self.vector(x);
        [
            self.origin[0] + r[0],
            self.origin[1] + r[1],
            self.origin[2] + r[2],
        ]
    }
}

/// Name of mode `j` (0-based) in views: `mode 1 (123.456 Hz)`.
pub(crate) fn mode_title(body: &Body, j: usize) -> String {
    let f = body
        .metadata
        .modes
        .get(j)
        .map(|m| m.frequency_hz)
        .unwrap_or(f64::NAN);
    format!("mode {} ({f:.6} Hz)", j + 1)
}
