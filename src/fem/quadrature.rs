//! Quadrature rules on gmsh's reference elements (see [`super::element`]).
//!
//! [`rule`]`(kind, degree)` integrates exactly, on the reference element:
//!
//! | kind | "degree d" means | rule |
//! |---|---|---|
//! | tet4, tet10 | total degree ≤ d | d ≤ 1: centroid; 2: 4-point; 3: 5-point; 4: 11-point Keast (scikit-fem's rules, full precision); d ≥ 5: collapsed (Stroud conical) Gauss–Legendre product |
//! | hex8/20/27 | degree ≤ d in each of ξ, η, ζ | tensor Gauss–Legendre, ⌊d/2⌋ + 1 points per direction |
//! | wedge6/15 | total degree ≤ d in (ξ, η) and degree ≤ d in ζ | triangle rule of degree d × Gauss–Legendre of degree d |
//!
//! Reference volumes: tet 1/6, hex 8, wedge 1.
//!
//! Triangle rules (reference triangle (0,0), (1,0), (0,1), area ½): d ≤ 1
//! centroid; 2: 3 interior points (1/6, 1/6) etc.; 3 and 4: Dunavant's
//! 6-point degree-4 rule (= Strang–Fix; scikit-fem's degree-4 rule); 5:
//! Radon's 7-point rule; d ≥ 6: collapsed Gauss–Legendre.
//!
//! The default degrees ([`default_mass_degree`], [`default_stiffness_degree`])
//! make the consistent mass `∫ N_a N_b` and the stiffness `∫ ∂N_a ∂N_b` exact
//! for affine elements (tetrahedra, wedges with parallel triangles and
//! parallelepiped hexahedra), and for tetrahedra reproduce scikit-fem's
//! default (`intorder = 2·maxdeg`), so that curved isoparametric tet10 meshes
//! agree with scikit-fem to rounding:
//!
//! | kind | mass | stiffness | points | note |
//! |---|---|---|---|---|
//! | tet4 | 2 | 2 | 4 | stiffness needs only 0; 2 = scikit-fem's |
//! | tet10 | 4 | 4 | 11 | stiffness of an affine tet10 needs 2; 4 = scikit-fem's |
//! | hex8 | 2 | 2 | 2×2×2 | |
//! | hex20 | 4 | 4 | 3×3×3 | full integration (not the reduced 2×2×2 of C3D20R) |
//! | hex27 | 4 | 4 | 3×3×3 | |
//! | wedge6 | 2 | 2 | 3 × 2 | |
//! | wedge15 | 4 | 4 | 6 × 3 | |
//!
//! scikit-fem integrates hexahedra and wedges with higher defaults (its
//! `intorder = 2·maxdeg`: Hex1 6, HexS2 8, Hex2 12, Wedge1 4, with the same
//! per-direction meaning as here); on distorted (non-affine) elements pass
//! those degrees to [`rule`] to reproduce its numbers.

use crate::mesh::ElementKind;

/// Points (reference coordinates) and weights of a quadrature rule.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadratureRule {
    /// Reference coordinates of the points (unused coordinates are 0).
    pub points: Vec<[f64; 3]>,
    /// Weights, summing to the reference volume.
    pub weights: Vec<f64>,
}

impl QuadratureRule {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True for a rule without points (never returned by [`rule`]).
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
    /// `(point, weight)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = ([f64; 3], f64)> + '_ {
        self.points
            .iter()
            .copied()
            .zip(self.weights.iter().copied())
    }
}

/// A rule on the reference element of `kind`, exact for polynomials of
/// `degree` in the sense of the module table.
pub fn rule(kind: ElementKind, degree: usize) -> QuadratureRule {
    match kind {
        ElementKind::Tet4 | ElementKind::Tet10 => tetrahedron(degree),
        ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => hexahedron(degree),
        ElementKind::Wedge6 | ElementKind::Wedge15 => wedge(degree),
    }
}

/// Degree of [`rule`] for the consistent mass matrix (see module table).
pub fn default_mass_degree(kind: ElementKind) -> usize {
    match kind {
        ElementKind::Tet4 | ElementKind::Hex8 | ElementKind::Wedge6 => 2,
        ElementKind::Tet10 | ElementKind::Hex20 | ElementKind::Hex27 | ElementKind::Wedge15 => 4,
    }
}

/// Degree of [`rule`] for the stiffness matrix (see module table).
pub fn default_stiffness_degree(kind: ElementKind) -> usize {
    // equal to the mass degree for every kind (see the module table)
    default_mass_degree(kind)
}

/// Degree of the one rule per kind that the element loops use: the assembly
/// of `K` and `M_s` together, the stress recovery and the geometric stiffness
/// (`max(`[`default_stiffness_degree`]`, `[`default_mass_degree`]`)`).
pub fn element_degree(kind: ElementKind) -> usize {
    default_stiffness_degree(kind).max(default_mass_degree(kind))
}

/// Degree of the rule of the geometric stiffness `∫ ∇N_aᵀ σ ∇N_b dV`
/// ([`super::geometric`]): the integrand's own degree on an affine tet10,
/// 3 (σ and both gradients linear; the 5-point rule instead of the
/// assembly's 11 points), else [`element_degree`]. Exact for straight
/// tetrahedra either way; on curved ones both rules are approximations.
pub fn geometric_degree(kind: ElementKind) -> usize {
    match kind {
        ElementKind::Tet10 => 3,
        _ => element_degree(kind),
    }
}

/// Number of Gauss–Legendre points exact for degree `d` in one direction.
pub(crate) fn gauss_points_for_degree(d: usize) -> usize {
    d / 2 + 1
}

/// `n`-point Gauss–Legendre rule on [−1, 1] (exact to degree 2n − 1), points
/// ascending. Newton iteration on the Legendre recurrence, symmetrised.
pub(crate) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1, "Gauss–Legendre rule needs at least one point");
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    // P_n(t) and P_n'(t)
    let legendre = |t: f64| -> (f64, f64) {
        let (mut p0, mut p1) = (1.0, t);
        for k in 2..=n {
            let kf = k as f64;
            let p2 = ((2.0 * kf - 1.0) * t * p1 - (kf - 1.0) * p0) / kf;
            p0 = p1;
            p1 = p2;
        }
        // p1 = P_n, p0 = P_{n-1} (P_0 = 1 when n = 1)
        (p1, n as f64 * (t * p1 - p0) / (t * t - 1.0))
    };
    for i in 0..n.div_ceil(2) {
        // i-th largest root
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        if n % 2 == 1 && i == n / 2 {
            t = 0.0;
        } else {
            for _ in 0..100 {
                let (p, dp) = legendre(t);
                let dt = p / dp;
                t -= dt;
                if dt.abs() < 1e-15 {
                    break;
                }
            }
        }
        let (_, dp) = legendre(t);
        let wi = 2.0 / ((1.0 - t * t) * dp * dp);
        x[n - 1 - i] = t;
        x[i] = -t;
        w[n - 1 - i] = wi;
        w[i] = wi;
    }
    (x, w)
}

/// Gauss–Legendre on [0, 1] exact for degree `d`.
fn gauss01(d: usize) -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre(gauss_points_for_degree(d));
    (
        x.iter().map(|t| 0.5 * (t + 1.0)).collect(),
        w.iter().map(|v| 0.5 * v).collect(),
    )
}

/// Rule on the reference triangle (0,0), (1,0), (0,1) (weights sum to ½),
/// exact for total degree `degree`.
pub(crate) fn triangle(degree: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    match degree {
        0 | 1 => (vec![[1.0 / 3.0, 1.0 / 3.0]], vec![0.5]),
        2 => {
            let (a, b) = (1.0 / 6.0, 2.0 / 3.0);
            (vec![[a, a], [b, a], [a, b]], vec![1.0 / 6.0; 3])
        }
        3 | 4 => {
            // Dunavant (1985) degree 4, closed forms
            let s10 = 10f64.sqrt();
            let r = (38.0 - 44.0 * (0.4f64).sqrt()).sqrt();
            let a1 = (8.0 - s10 + r) / 18.0;
            let a2 = (8.0 - s10 - r) / 18.0;
            let q = (213125.0 - 53320.0 * s10).sqrt();
            let w1 = (620.0 + q) / 3720.0 / 2.0;
            let w2 = (620.0 - q) / 3720.0 / 2.0;
            let mut p = Vec::with_capacity(6);
            let mut w = Vec::with_capacity(6);
            for (a, wa) in [(a1, w1), (a2, w2)] {
                let c = 1.0 - 2.0 * a;
                p.extend([[a, a], [c, a], [a, c]]);
                w.extend([wa; 3]);
            }
            (p, w)
        }
        5 => {
            // Radon's 7-point rule
            let s15 = 15f64.sqrt();
            let mut p = vec![[1.0 / 3.0, 1.0 / 3.0]];
            let mut w = vec![9.0 / 80.0];
            for (a, wa) in [
                ((6.0 - s15) / 21.0, (155.0 - s15) / 2400.0),
                ((6.0 + s15) / 21.0, (155.0 + s15) / 2400.0),
            ] {
                let c = 1.0 - 2.0 * a;
                p.extend([[a, a], [c, a], [a, c]]);
                w.extend([wa; 3]);
            }
            (p, w)
        }
        d => {
            // collapsed: x = u, y = v (1 − u), dA = (1 − u) du dv
            let (u, wu) = gauss01(d + 1);
            let (v, wv) = gauss01(d);
            let mut p = Vec::with_capacity(u.len() * v.len());
            let mut w = Vec::with_capacity(u.len() * v.len());
            for (&ui, &wi) in u.iter().zip(&wu) {
                for (&vj, &wj) in v.iter().zip(&wv) {
                    p.push([ui, vj * (1.0 - ui)]);
                    w.push(wi * wj * (1.0 - ui));
                }
            }
            (p, w)
        }
    }
}

/// Rule on the reference tetrahedron (weights sum to 1/6), exact for total
/// degree `degree`. Degrees 1–4 are scikit-fem's rules (`get_quadrature_tet`)
/// with constants from their closed forms; their point order is scikit-fem's.
fn tetrahedron(degree: usize) -> QuadratureRule {
    let (points, weights) = match degree {
        0 | 1 => (vec![[0.25; 3]], vec![1.0 / 6.0]),
        2 => {
            let s5 = 5f64.sqrt();
            let a = (5.0 + 3.0 * s5) / 20.0;
            let b = (5.0 - s5) / 20.0;
            (
                vec![[a, b, b], [b, b, b], [b, b, a], [b, a, b]],
                vec![1.0 / 24.0; 4],
            )
        }
        3 => {
            let (a, b) = (0.5, 1.0 / 6.0);
            (
                vec![[0.25; 3], [a, b, b], [b, b, b], [b, b, a], [b, a, b]],
                vec![-2.0 / 15.0, 3.0 / 40.0, 3.0 / 40.0, 3.0 / 40.0, 3.0 / 40.0],
            )
        }
        4 => {
            // Keast (1986) 11-point rule
            let (a, b) = (11.0 / 14.0, 1.0 / 14.0);
            let r = (5.0f64 / 14.0).sqrt();
            let (c, d) = ((1.0 - r) / 4.0, (1.0 + r) / 4.0);
            let mut w = vec![-74.0 / 5625.0];
            w.extend([343.0 / 45000.0; 4]);
            w.extend([56.0 / 2250.0; 6]);
            (
                vec![
                    [0.25; 3],
                    [a, b, b],
                    [b, b, b],
                    [b, b, a],
                    [b, a, b],
                    [c, d, d],
                    [d, c, d],
                    [d, d, c],
                    [d, c, c],
                    [c, d, c],
                    [c, c, d],
                ],
                w,
            )
        }
        d => {
            // collapsed: x = u, y = v (1 − u), z = w (1 − u)(1 − v),
            // dV = (1 − u)² (1 − v) du dv dw
            let (u, wu) = gauss01(d + 2);
            let (v, wv) = gauss01(d + 1);
            let (t, wt) = gauss01(d);
            let mut p = Vec::new();
            let mut w = Vec::new();
            for (&ui, &wi) in u.iter().zip(&wu) {
                for (&vj, &wj) in v.iter().zip(&wv) {
                    for (&tk, &wk) in t.iter().zip(&wt) {
                        p.push([ui, vj * (1.0 - ui), tk * (1.0 - ui) * (1.0 - vj)]);
                        w.push(wi * wj * wk * (1.0 - ui).powi(2) * (1.0 - vj));
                    }
                }
            }
            (p, w)
        }
    };
    QuadratureRule { points, weights }
}

/// Tensor Gauss–Legendre on [−1, 1]³, ξ fastest.
fn hexahedron(degree: usize) -> QuadratureRule {
    let (x, w) = gauss_legendre(gauss_points_for_degree(degree));
    let mut points = Vec::with_capacity(x.len().pow(3));
    let mut weights = Vec::with_capacity(x.len().pow(3));
    for k in 0..x.len() {
        for j in 0..x.len() {
            for i in 0..x.len() {
                points.push([x[i], x[j], x[k]]);
                weights.push(w[i] * w[j] * w[k]);
            }
        }
    }
    QuadratureRule { points, weights }
}

/// Triangle rule × Gauss–Legendre in ζ ∈ [−1, 1], triangle fastest.
fn wedge(degree: usize) -> QuadratureRule {
    let (tp, tw) = triangle(degree);
    let (z, zw) = gauss_legendre(gauss_points_for_degree(degree));
    let mut points = Vec::with_capacity(tp.len() * z.len());
    let mut weights = Vec::with_capacity(tp.len() * z.len());
    for (&zk, &wk) in z.iter().zip(&zw) {
        for (p, &w) in tp.iter().zip(&tw) {
            points.push([p[0], p[1], zk]);
            weights.push(w * wk);
        }
    }
    QuadratureRule { points, weights }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::element::{fixture, shape, MAX_NODES};
    use crate::mesh::ElementKind::{self, *};

    fn factorial(n: u32) -> f64 {
        (1..=n).map(f64::from).product()
    }

    /// ∫ over the unit tetrahedron of x^a y^b z^c.
    fn tet_exact(a: u32, b: u32, c: u32) -> f64 {
        factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3)
    }

    /// ∫ over the unit triangle of x^a y^b.
    fn tri_exact(a: u32, b: u32) -> f64 {
        factorial(a) * factorial(b) / factorial(a + b + 2)
    }

    /// ∫_{-1}^{1} t^a dt.
    fn line_exact(a: u32) -> f64 {
        if a % 2 == 1 {
            0.0
        } else {
            2.0 / f64::from(a + 1)
        }
    }

    fn mono(p: [f64; 3], e: [u32; 3]) -> f64 {
        p[0].powi(e[0] as i32) * p[1].powi(e[1] as i32) * p[2].powi(e[2] as i32)
    }

    fn integrate(r: &QuadratureRule, e: [u32; 3]) -> f64 {
        r.iter().map(|(p, w)| w * mono(p, e)).sum()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let (x, w) = gauss_legendre(n);
            assert!(x.windows(2).all(|p| p[0] < p[1]), "n = {n}");
            for a in 0..2 * n as u32 {
                let q: f64 = x.iter().zip(&w).map(|(t, v)| v * t.powi(a as i32)).sum();
                assert!(close(q, line_exact(a), 1e-14), "n = {n}, t^{a}: {q}");
            }
            let a = 2 * n as u32;
            let q: f64 = x.iter().zip(&w).map(|(t, v)| v * t.powi(a as i32)).sum();
            assert!(
                !close(q, line_exact(a), 1e-10),
                "n = {n} exact beyond 2n-1?"
            );
        }
        let (x, w) = gauss_legendre(3);
        assert!(close(x[2], (0.6f64).sqrt(), 1e-16) && close(w[1], 8.0 / 9.0, 1e-16));
    }

    #[test]
    fn triangle_rules_are_exact() {
        for d in 0..=10u32 {
            let (p, w) = triangle(d as usize);
            for a in 0..=d {
                for b in 0..=d - a {
                    let q: f64 = p
                        .iter()
                        .zip(&w)
                        .map(|(x, v)| v * x[0].powi(a as i32) * x[1].powi(b as i32))
                        .sum();
                    assert!(close(q, tri_exact(a, b), 1e-14), "deg {d}: x^{a} y^{b}");
                }
            }
            assert!(p
                .iter()
                .all(|x| x[0] > 0.0 && x[1] > 0.0 && x[0] + x[1] < 1.0));
            assert!(w.iter().all(|&v| v > 0.0), "deg {d}: negative weight");
        }
    }

    #[test]
    fn tet_rules_are_exact() {
        for d in 0..=10u32 {
            let r = rule(Tet4, d as usize);
            assert!(close(r.weights.iter().sum(), 1.0 / 6.0, 1e-15), "deg {d}");
            for a in 0..=d {
                for b in 0..=d - a {
                    for c in 0..=d - a - b {
                        let q = integrate(&r, [a, b, c]);
                        assert!(close(q, tet_exact(a, b, c), 1e-14), "deg {d}: {a} {b} {c}");
                    }
                }
            }
            for p in &r.points {
                assert!(p.iter().all(|&x| x > 0.0) && p[0] + p[1] + p[2] < 1.0);
            }
        }
    }

    #[test]
    fn hex_rules_are_exact_per_direction() {
        for d in 0..=9u32 {
            let r = rule(Hex20, d as usize);
            assert_eq!(r.len(), (d as usize / 2 + 1).pow(3));
            assert!(close(r.weights.iter().sum(), 8.0, 1e-14), "deg {d}");
            for a in 0..=d {
                for b in 0..=d {
                    for c in 0..=d {
                        let want = line_exact(a) * line_exact(b) * line_exact(c);
                        let q = integrate(&r, [a, b, c]);
                        assert!((q - want).abs() < 1e-13, "deg {d}: {a} {b} {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn wedge_rules_are_exact() {
        for d in 0..=8u32 {
            let r = rule(Wedge15, d as usize);
            assert!(close(r.weights.iter().sum(), 1.0, 1e-15));
            for a in 0..=d {
                for b in 0..=d - a {
                    for c in 0..=d {
                        let want = tri_exact(a, b) * line_exact(c);
                        let q = integrate(&r, [a, b, c]);
                        assert!((q - want).abs() < 1e-14, "deg {d}: {a} {b} {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn documented_point_counts() {
        let counts: Vec<usize> = ElementKind::ALL
            .iter()
            .map(|&k| rule(k, default_mass_degree(k)).len())
            .collect();
        assert_eq!(counts, [4, 11, 8, 27, 27, 6, 18]);
        for k in ElementKind::ALL {
            assert_eq!(default_mass_degree(k), default_stiffness_degree(k));
        }
        assert_eq!(rule(Tet10, 2).len(), 4);
        assert_eq!(rule(Tet10, 3).len(), 5);
    }

    /// Same point set (any order) and weights, to `tol`.
    fn same_rule(ours: &[[f64; 3]], ow: &[f64], theirs: &[[f64; 3]], tw: &[f64], tol: f64) {
        assert_eq!(ours.len(), theirs.len());
        let mut used = vec![false; theirs.len()];
        for (p, w) in ours.iter().zip(ow) {
            let k = (0..theirs.len())
                .find(|&k| !used[k] && (0..3).all(|r| (theirs[k][r] - p[r]).abs() < tol))
                .unwrap_or_else(|| panic!("point {p:?} not in the reference rule"));
            used[k] = true;
            assert!((tw[k] - w).abs() < tol, "weight {w} vs {}", tw[k]);
        }
    }

    #[test]
    fn tet_rules_equal_scikit_fem() {
        let fx = fixture::reference();
        for d in 1..=4 {
            let s = fx.get("skfem_tet_rules").get(&d.to_string());
            let r = rule(Tet10, d);
            let (sp, sw) = (s.get("points").points(), s.get("weights").f64s());
            same_rule(&r.points, &r.weights, &sp, &sw, 1e-15);
            // scikit-fem's point order too
            for (p, q) in r.points.iter().zip(&sp) {
                assert!((0..3).all(|k| (p[k] - q[k]).abs() < 1e-15), "deg {d}");
            }
        }
    }

    #[test]
    fn triangle_rules_equal_scikit_fem() {
        let fx = fixture::reference();
        for d in [2, 4] {
            let s = fx.get("skfem_tri_rules").get(&d.to_string());
            let (p, w) = triangle(d);
            let p3: Vec<[f64; 3]> = p.iter().map(|x| [x[0], x[1], 0.0]).collect();
            let (sp, sw) = (s.get("points").points(), s.get("weights").f64s());
            // scikit-fem's degree-4 constants have 15 significant digits
            same_rule(&p3, &w, &sp, &sw, 1e-14);
        }
    }

    /// Mass ∫N_a N_b and stiffness-type ∫∂_i N_a ∂_j N_b on the reference
    /// element (affine elements have the same polynomial integrands).
    fn element_integrals(kind: ElementKind, r: &QuadratureRule) -> (Vec<f64>, Vec<f64>) {
        let nn = kind.node_count();
        let mut n = [0.0; MAX_NODES];
        let mut dn = [[0.0; 3]; MAX_NODES];
        let mut m = vec![0.0; nn * nn];
        let mut k = vec![0.0; nn * nn * 9];
        for (p, w) in r.iter() {
            shape(kind, p, &mut n, &mut dn);
            for a in 0..nn {
                for b in 0..nn {
                    m[a * nn + b] += w * n[a] * n[b];
                    for i in 0..3 {
                        for j in 0..3 {
                            k[((a * nn + b) * 3 + i) * 3 + j] += w * dn[a][i] * dn[b][j];
                        }
                    }
                }
            }
        }
        (m, k)
    }

    #[test]
    fn default_degrees_integrate_mass_and_stiffness_exactly() {
        for kind in ElementKind::ALL {
            let (m_ref, _) = element_integrals(kind, &rule(kind, 10));
            let (_, k_ref) = element_integrals(kind, &rule(kind, 10));
            let (m, _) = element_integrals(kind, &rule(kind, default_mass_degree(kind)));
            let (_, k) = element_integrals(kind, &rule(kind, default_stiffness_degree(kind)));
            let err = |x: &[f64], y: &[f64]| {
                x.iter()
                    .zip(y)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            };
            assert!(err(&m, &m_ref) < 1e-14, "{kind}: mass");
            assert!(err(&k, &k_ref) < 1e-13, "{kind}: stiffness");
            // the next lower degree is not enough for the mass matrix
            let lower =
                default_mass_degree(kind) - if kind.name().starts_with("hex") { 2 } else { 1 };
            let (m_low, _) = element_integrals(kind, &rule(kind, lower));
            assert!(
                err(&m_low, &m_ref) > 1e-6,
                "{kind}: mass exact at degree {lower}?"
            );
        }
    }
}
