//! Shape values and reference gradients of an element kind at the points of
//! its element rule ([`quadrature::element_degree`]), computed once per kind
//! and shared by every element loop: the assembly, the stress recovery and the
//! geometric stiffness, so that all of them integrate with the same points.

use super::element;
use super::quadrature;
use crate::mesh::ElementKind;

/// Reference-element data of one kind at the points of its element rule.
#[derive(Clone, Debug)]
pub struct ElementRule {
    /// The element kind.
    pub kind: ElementKind,
    /// Nodes per element.
    pub nodes: usize,
    /// Reference coordinates `ξ_q` of the quadrature points.
    pub points: Vec<[f64; 3]>,
    /// Quadrature weights `w_q` (summing to the reference volume).
    pub weights: Vec<f64>,
    /// `N_a(ξ_q)`, point-major: `n[q * nodes + a]`.
    pub n: Vec<f64>,
    /// `∂N_a/∂ξ(ξ_q)`, point-major: `dn[q * nodes + a]`.
    pub dn: Vec<[f64; 3]>,
}

impl ElementRule {
    /// The rule of degree [`quadrature::element_degree`] for `kind` and the
    /// shape functions at its points.
    pub fn new(kind: ElementKind) -> Self {
        Self::with_degree(kind, quadrature::element_degree(kind))
    }

    /// The rule of `degree` for `kind` and the shape functions at its points.
    pub fn with_degree(kind: ElementKind, degree: usize) -> Self {
        let rule = quadrature::rule(kind, degree);
        let nodes = kind.node_count();
        let nq = rule.weights.len();
        let mut n = vec![0.0; nq * nodes];
        let mut dn = vec![[0.0; 3]; nq * nodes];
        for (q, xi) in rule.points.iter().enumerate() {
            element::shape(
                kind,
                *xi,
                &mut n[q * nodes..(q + 1) * nodes],
                &mut dn[q * nodes..(q + 1) * nodes],
            );
        }
        ElementRule {
            kind,
            nodes,
            points: rule.points,
            weights: rule.weights,
            n,
            dn,
        }
    }

    /// Number of quadrature points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// True for a rule without points (never the case).
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Mesh-axes gradients `∇N_a = J⁻ᵀ ∂N_a/∂ξ` at point `q` of the element
    /// with node coordinates `coords` (`nodes` entries), written to
    /// `grad[..nodes]`; returns `w_q det J_q`, or `None` if `det J_q ≤ 0`
    /// (inverted or degenerate element; `grad` is then left unspecified).
    #[inline]
    pub fn gradients(&self, q: usize, coords: &[[f64; 3]], grad: &mut [[f64; 3]]) -> Option<f64> {
        let nn = self.nodes;
        let dn = &self.dn[q * nn..(q + 1) * nn];
        let (inv, det) = element::inverse_and_det(element::jacobian(dn, &coords[..nn]));
        if !(det > 0.0) {
            return None;
        }
        for (g, d) in grad[..nn].iter_mut().zip(dn) {
            for i in 0..3 {
                g[i] = d[0] * inv[0][i] + d[1] * inv[1][i] + d[2] * inv[2][i];
            }
        }
        Some(self.weights[q] * det)
    }

    /// Mesh coordinates `x(ξ_q) = Σ_a N_a(ξ_q) x_a` of point `q`.
    pub fn position(&self, q: usize, coords: &[[f64; 3]]) -> [f64; 3] {
        let nn = self.nodes;
        let mut x = [0.0; 3];
        for (na, xa) in self.n[q * nn..(q + 1) * nn].iter().zip(coords) {
            for i in 0..3 {
                x[i] += na * xa[i];
            }
        }
        x
    }
}
