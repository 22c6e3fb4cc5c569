//! Tributary weights of a physical group's nodes (RBE3 weights, master
//! centroids), from the volume mesh alone.
//!
//! The mesh keeps only the *node set* of a lower-dimensional physical group,
//! not its surface elements, so the group's facets are recovered from the
//! volume elements:
//!
//! * **surface groups** (dim 2): the boundary faces of the volume elements
//!   (faces used by exactly one element) all of whose nodes — corners and
//!   mid-side/face nodes — belong to the group;
//! * **curve groups** (dim 1): element edges all of whose nodes belong to the
//!   group (deduplicated);
//! * **point groups**, or a group where no facet is found: equal weights.
//!
//! A facet is integrated with the *volume* element's shape functions on the
//! reference face (those of nodes off the face vanish there), so no separate
//! face elements are needed: `dA = |J e₁ × J e₂| ds dt` with `J = ∂x/∂ξ` and
//! `e₁, e₂` the reference face's edge vectors. The facet's measure `A` is
//! shared among its nodes by HRZ lumping (Hinton, Rock & Zienkiewicz 1976):
//! `w_a = A ∫N_a² dA / Σ_b ∫N_b² dA`. The weights are positive for every
//! element order (consistent nodal areas `∫N_a dA` are zero or negative at
//! the corners of 6- and 8-node faces) and sum to the group's area (length).
//!
//! Limitation: a boundary face whose nodes all lie in the group but which is
//! not part of it (possible only where a group wraps around an edge with a
//! single element spanning both sides) is counted too. Exact group facets
//! would need the mesh to keep the lower-dimensional elements of physical
//! groups (their connectivity), which it currently drops.

use crate::fem::element;
use crate::mesh::{ElementKind, Mesh, PhysicalGroup};
use std::collections::HashMap;

/// How the weights of a group were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeightKind {
    /// Tributary area of the group's boundary faces.
    Area,
    /// Tributary length of the group's edges.
    Length,
    /// One per node (point groups, or no facet found).
    Equal,
}

/// Tributary weights of a group's nodes.
#[derive(Clone, Debug)]
pub struct Tributary {
    /// One weight per node of `PhysicalGroup::nodes` (same order).
    pub weights: Vec<f64>,
    /// Area, length or equal.
    pub kind: WeightKind,
    /// Number of facets (faces or edges) found.
    pub facets: usize,
}

/// Local corner lists of the faces of each element kind (cyclic order;
/// for quads, corners 1 and 3 are adjacent to corner 0).
fn faces(kind: ElementKind) -> &'static [&'static [usize]] {
    match kind {
        ElementKind::Tet4 | ElementKind::Tet10 => &[&[0, 1, 2], &[0, 1, 3], &[0, 2, 3], &[1, 2, 3]],
        ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => &[
            &[0, 1, 2, 3],
            &[4, 5, 6, 7],
            &[0, 1, 5, 4],
            &[1, 2, 6, 5],
            &[2, 3, 7, 6],
            &[3, 0, 4, 7],
        ],
        ElementKind::Wedge6 | ElementKind::Wedge15 => &[
            &[0, 1, 2],
            &[3, 4, 5],
            &[0, 1, 4, 3],
            &[1, 2, 5, 4],
            &[2, 0, 3, 5],
        ],
    }
}

/// Local nodes lying on the reference facet through the given corners.
fn facet_nodes(kind: ElementKind, corners: &[usize]) -> Vec<usize> {
    let r = element::reference_nodes(kind);
    let p0 = r[corners[0]];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let e1 = sub(r[corners[1]], p0);
    let on = |x: [f64; 3]| -> bool {
        let d = sub(x, p0);
        if corners.len() == 2 {
            // on the segment: d ∥ e1 and 0 ≤ t ≤ 1
            let c = cross(d, e1);
            let t = dot(d, e1) / dot(e1, e1);
            norm(c) < 1e-12 && (-1e-12..=1.0 + 1e-12).contains(&t)
        } else {
            let nrm = cross(e1, sub(r[corners[corners.len() - 1]], p0));
            dot(d, nrm).abs() < 1e-12 * norm(nrm)
        }
    };
    (0..kind.node_count()).filter(|&a| on(r[a])).collect()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// 7-point degree-5 rule on the unit triangle (Dunavant 1985): `(s, t, w)`, `Σw = 1/2`.
fn triangle_rule() -> Vec<(f64, f64, f64)> {
    let (a1, b1, w1) = (
        0.059_715_871_789_770,
        0.470_142_064_105_115,
        0.132_394_152_788_506,
    );
    let (a2, b2, w2) = (
        0.797_426_985_353_087,
        0.101_286_507_323_456,
        0.125_939_180_544_827,
    );
    let mut r = vec![(1.0 / 3.0, 1.0 / 3.0, 0.225 * 0.5)];
    for (a, b, w) in [(a1, b1, w1), (a2, b2, w2)] {
        r.push((a, b, 0.5 * w));
        r.push((b, a, 0.5 * w));
        r.push((b, b, 0.5 * w));
    }
    r
}

/// 3-point Gauss–Legendre rule on [−1, 1].
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// One facet's nodes (global) and HRZ weights.
fn facet_weights(
    mesh: &Mesh,
    kind: ElementKind,
    conn: &[usize],
    corners: &[usize],
    nodes: &[usize],
) -> Vec<f64> {
    let r = element::reference_nodes(kind);
    let p0 = r[corners[0]];
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    // Reference parametrisation ξ(s, t) = p0 + s e1 + t e2 and the rule in (s, t).
    let (e1, e2, rule): ([f64; 3], [f64; 3], Vec<(f64, f64, f64)>) = match corners.len() {
        2 => {
            let e = sub(r[corners[1]], p0);
            let half = [0.5 * e[0], 0.5 * e[1], 0.5 * e[2]];
            (
                half,
                [0.0; 3],
                GAUSS3.iter().map(|&(s, w)| (s + 1.0, 0.0, w)).collect(),
            )
        }
        3 => (
            sub(r[corners[1]], p0),
            sub(r[corners[2]], p0),
            triangle_rule(),
        ),
        _ => {
            let a = sub(r[corners[1]], p0);
            let b = sub(r[corners[3]], p0);
            let mut rule = Vec::with_capacity(9);
            for &(s, ws) in &GAUSS3 {
                for &(t, wt) in &GAUSS3 {
                    rule.push((s + 1.0, t + 1.0, ws * wt));
                }
            }
            (
                [0.5 * a[0], 0.5 * a[1], 0.5 * a[2]],
                [0.5 * b[0], 0.5 * b[1], 0.5 * b[2]],
                rule,
            )
        }
    };
    let nn = kind.node_count();
    let coords: Vec<[f64; 3]> = conn.iter().map(|&a| mesh.nodes[a]).collect();
    let mut n = [0.0; element::MAX_NODES];
    let mut dn = [[0.0; 3]; element::MAX_NODES];
    let mut diag = vec![0.0; nodes.len()];
    let mut measure = 0.0;
    for (s, t, w) in rule {
        let xi = [
            p0[0] + s * e1[0] + t * e2[0],
            p0[1] + s * e1[1] + t * e2[1],
            p0[2] + s * e1[2] + t * e2[2],
        ];
        element::shape(kind, xi, &mut n[..nn], &mut dn[..nn]);
        let j = element::jacobian(&dn[..nn], &coords);
        let jv = |e: [f64; 3]| [0, 1, 2].map(|r| j[r][0] * e[0] + j[r][1] * e[1] + j[r][2] * e[2]);
        let da = if corners.len() == 2 {
            norm(jv(e1))
        } else {
            norm(cross(jv(e1), jv(e2)))
        };
        measure += w * da;
        for (d, &a) in diag.iter_mut().zip(nodes) {
            *d += w * da * n[a] * n[a];
        }
    }
    let total: f64 = diag.iter().sum();
    if !(total > 0.0) {
        return vec![measure / nodes.len() as f64; nodes.len()];
    }
    diag.iter().map(|d| measure * d / total).collect()
}

/// Tributary weights of `group`'s nodes (see the module documentation).
pub fn tributary(mesh: &Mesh, group: &PhysicalGroup) -> Tributary {
    let equal = || Tributary {
        weights: vec![1.0; group.nodes.len()],
        kind: WeightKind::Equal,
        facets: 0,
    };
    if group.dim == 0 || group.dim > 2 || group.nodes.is_empty() {
        return equal();
    }
    let mut local = vec![usize::MAX; mesh.nodes.len()];
    for (k, &a) in group.nodes.iter().enumerate() {
        local[a] = k;
    }
    let inside = |a: usize| local[a] != usize::MAX;
    let mut weights = vec![0.0; group.nodes.len()];
    let mut facets = 0;
    if group.dim == 2 {
        // key (sorted corners) → (uses, block, element, face)
        let mut seen: HashMap<[usize; 4], (u32, usize, usize, usize)> = HashMap::new();
        for (bi, b) in mesh.blocks.iter().enumerate() {
            for e in 0..b.len() {
                let conn = b.element(e);
                for (fi, f) in faces(b.kind).iter().enumerate() {
                    if !f.iter().all(|&c| inside(conn[c])) {
                        continue;
                    }
                    let mut key = [usize::MAX; 4];
                    for (k, &c) in f.iter().enumerate() {
                        key[k] = conn[c];
                    }
                    key.sort_unstable();
                    seen.entry(key)
                        .and_modify(|v| v.0 += 1)
                        .or_insert((1, bi, e, fi));
                }
            }
        }
        let mut boundary: Vec<(usize, usize, usize)> = seen
            .values()
            .filter(|v| v.0 == 1)
            .map(|v| (v.1, v.2, v.3))
            .collect();
        boundary.sort_unstable();
        for (bi, e, fi) in boundary {
            let b = &mesh.blocks[bi];
            let conn = b.element(e);
            let corners = faces(b.kind)[fi];
            let fnodes = facet_nodes(b.kind, corners);
            if !fnodes.iter().all(|&a| inside(conn[a])) {
                continue;
            }
            facets += 1;
            for (&a, w) in fnodes
                .iter()
                .zip(facet_weights(mesh, b.kind, conn, corners, &fnodes))
            {
                weights[local[conn[a]]] += w;
            }
        }
    } else {
        let mut seen: HashMap<[usize; 2], (usize, usize, [usize; 2])> = HashMap::new();
        for (bi, b) in mesh.blocks.iter().enumerate() {
            for e in 0..b.len() {
                let conn = b.element(e);
                for f in faces(b.kind) {
                    for k in 0..f.len() {
                        let (c0, c1) = (f[k], f[(k + 1) % f.len()]);
                        if inside(conn[c0]) && inside(conn[c1]) {
                            let key = [conn[c0].min(conn[c1]), conn[c0].max(conn[c1])];
                            seen.entry(key).or_insert((bi, e, [c0, c1]));
                        }
                    }
                }
            }
        }
        let mut edges: Vec<(usize, usize, [usize; 2])> = seen.into_values().collect();
        edges.sort_unstable();
        for (bi, e, corners) in edges {
            let b = &mesh.blocks[bi];
            let conn = b.element(e);
            let enodes = facet_nodes(b.kind, &corners);
            if !enodes.iter().all(|&a| inside(conn[a])) {
                continue;
            }
            facets += 1;
            for (&a, w) in enodes
                .iter()
                .zip(facet_weights(mesh, b.kind, conn, &corners, &enodes))
            {
                weights[local[conn[a]]] += w;
            }
        }
    }
    if facets == 0 {
        return equal();
    }
    let kind = if group.dim == 2 {
        WeightKind::Area
    } else {
        WeightKind::Length
    };
    Tributary {
        weights,
        kind,
        facets,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn facet_node_sets() {
        assert_eq!(
            facet_nodes(ElementKind::Tet10, &[0, 1, 2]),
            vec![0, 1, 2, 4, 5, 6]
        );
        assert_eq!(facet_nodes(ElementKind::Hex20, &[0, 1, 2, 3]).len(), 8);
        assert_eq!(facet_nodes(ElementKind::Hex27, &[0, 1, 2, 3]).len(), 9);
        assert_eq!(facet_nodes(ElementKind::Wedge15, &[0, 1, 4, 3]).len(), 8);
        assert_eq!(facet_nodes(ElementKind::Wedge15, &[0, 1, 2]).len(), 6);
        assert_eq!(facet_nodes(ElementKind::Hex20, &[0, 1]).len(), 3);
        assert_eq!(facet_nodes(ElementKind::Tet4, &[2, 3]).len(), 2);
    }
}
