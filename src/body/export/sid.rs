//! SID_FEM: the Standard Input Data of a flexible body (Wallrapp 1994,
//! "Standardization of flexible body modeling in multibody system codes";
//! Schwertassek & Wallrapp, *Dynamik flexibler Mehrkörpersysteme*, ch. 6),
//! the text format SIMPACK writes and reads and MBSim's `FlexibleBodyFFR`
//! uses in memory.
//!
//! # Layout
//!
//! ```text
//!     2   6    :No. nodes, No. modes:<free text>
//!  part
//!       new modal                                 =
//!            refmod  mass, nelastq, ielastq(i) = <name> : <f> Hz
//!            frame   one `new node` per interface: rframe, origin, phi, psi, AP
//!            mdCM, J, Ct, Cr, Me, Gr, Ge, Oe, ksigma, Ke, De
//!       end modal
//!  end part
//! ```
//!
//! Every object is a Taylor block `M(q) = M0 + Σ_j M1_j q_j` with header
//! `order, nrow, ncol, nq, nqn, structure` (structure 0 = zero, 2 =
//! symmetric, 3 = general) followed by its non-zero entries
//! `m0( r, c) = v` and `m1( r, j, c) = v` (1-based row, mode, column),
//! numbers in Fortran `D` notation (17 digits: exact round trip). The layout reproduces SID_FEM files
//! written by SIMPACK-compatible tools (EMBS_ModelicaLib's `beam.SID_FEM`).
//!
//! # Content (body frame, `R_j[a][b] = Ī_ab[j] = ∫ x_a φ_bj dm`, `S_kl = S̄_kl`)
//!
//! | object | size, order | value |
//! |---|---|---|
//! | `mdCM` | 3 × 1, 1 | `s̄ + S̄ q` |
//! | `J` | 6 × 1, 1 | `J₀ = ∫(|x|²1 − x xᵀ)`, first order `2 tr(R_j) 1 − (R_j + R_jᵀ)`; components xx, yy, zz, xy, xz, yz |
//! | `Ct` | m × 3, 0 | `S̄ᵀ` |
//! | `Cr` | m × 3, 1 | `Cr0[i] = ∫ x × φ_i`, `Cr1[i, j, k] = Kr_k[i, j]`, `Kr_x = S_zy − S_yz` (cyclic) |
//! | `Me` | m × m, 0 | `m_ff` |
//! | `Gr` | 3 × 3m, 1 | block j: `2 (tr(R_j) 1 − R_jᵀ)`; first order block l, mode k: `2 (δ_ab Σ_c S_cc − S_ba)[k, l]` |
//! | `Ge` | m × 3m, 0 | `Ge[i, 3j + k] = 2 Kr_k[i, j]` |
//! | `Oe` | m × 6, 1 | ω-products (xx, yy, zz, xy, yz, zx): `Oe0[i] = (−R₂₂−R₁₁, −R₂₂−R₀₀, −R₁₁−R₀₀, R₀₁+R₁₀, R₁₂+R₂₁, R₂₀+R₀₂)_i`, first order `−S₁₁−S₂₂, −S₂₂−S₀₀, −S₀₀−S₁₁, S₀₁+S₀₁ᵀ, S₁₂+S₁₂ᵀ, S₂₀+S₂₀ᵀ` |
//! | `ksigma` | m × 1, 0 | zero (no pre-stress) |
//! | `Ke`, `De` | m × m, 0 | `K_ff`, `D_ff` |
//!
//! These are the definitions MBSim's `FlexibleBodyFFR::determineSID` builds
//! from the same integrals (`rdm = s̄`, `rrdm = I`, `Pdm = S̄`,
//! `rPdm[a](b, j) = R_j[a][b]`, `PPdm[k][l] = S_kl`); the equations of
//! motion then read `h_ω = −Σ_j Gr_j q̇_j ω − ω̃Jω`, `h_e = −Σ_j Ge_j q̇_j ω −
//! Oe ω_q − Ke q − De q̇`.
//!
//! Frame node k (interface k, in body order): `origin = position +
//! translation·q`, `phi = translation`, `psi = rotation`, `AP = 1 + Σ_j
//! skew(psi_j) q_j`.

use super::super::types::{Body, Interface, Invariants};
use crate::reduce::ModeKind;
use std::io::{self, Write};

const OBJ: &str = "           "; // 11 spaces: modal objects
const NODE: &str = "                     "; // 21 spaces: frame-node objects
const FIELD: &str = "                          "; // 26 spaces: block fields

/// A Taylor block with dense storage.
struct Taylor {
    name: &'static str,
    indent: &'static str,
    order: u8,
    nrow: usize,
    ncol: usize,
    nq: usize,
    /// Structure code when not all zero (2 symmetric, 3 general).
    structure: u8,
    /// `nrow × ncol`, row-major.
    m0: Vec<f64>,
    /// `m1[(q * nrow + r) * ncol + c]`, empty for order 0.
    m1: Vec<f64>,
}

impl Taylor {
    fn new(
        name: &'static str,
        indent: &'static str,
        order: u8,
        nrow: usize,
        ncol: usize,
        nq: usize,
        structure: u8,
    ) -> Self {
        let m1 = if order == 1 {
            vec![0.0; nq * nrow * ncol]
        } else {
            Vec::new()
        };
        Taylor {
            name,
            indent,
            order,
            nrow,
            ncol,
            nq,
            structure,
            m0: vec![0.0; nrow * ncol],
            m1,
        }
    }

    fn set0(&mut self, r: usize, c: usize, v: f64) {
        self.m0[r * self.ncol + c] = v;
    }

    fn set1(&mut self, r: usize, q: usize, c: usize, v: f64) {
        self.m1[(q * self.nrow + r) * self.ncol + c] = v;
    }

    fn write(&self, w: &mut dyn Write) -> io::Result<()> {
        // Sums of finite invariants near the f64 range overflow; SID_FEM has
        // no notation for them.
        if let Some(v) = self.m0.iter().chain(&self.m1).find(|v| !v.is_finite()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "SID_FEM block {}: an entry overflows to {v} (the body's invariants are out of range)",
                    self.name
                ),
            ));
        }
        let zero = self.m0.iter().chain(&self.m1).all(|&v| v == 0.0);
        let structure = if zero { 0 } else { self.structure };
        writeln!(w, "{}{}", self.indent, self.name)?;
        for (key, v) in [
            ("order", self.order as usize),
            ("nrow", self.nrow),
            ("ncol", self.ncol),
            ("nq", self.nq),
            ("nqn", 0),
        ] {
            writeln!(w, "{FIELD}{key:<22}={v:>5}")?;
        }
        writeln!(w, "{FIELD}{:<22}={structure:>5}", "structure")?;
        for r in 0..self.nrow {
            for c in 0..self.ncol {
                let v = self.m0[r * self.ncol + c];
                if v != 0.0 {
                    writeln!(
                        w,
                        "{FIELD}{:<22}={}",
                        format!("m0( {}, {})", r + 1, c + 1),
                        fortran(v)
                    )?;
                }
            }
        }
        if self.order == 1 {
            for c in 0..self.ncol {
                for r in 0..self.nrow {
                    for q in 0..self.nq {
                        let v = self.m1[(q * self.nrow + r) * self.ncol + c];
                        if v != 0.0 {
                            writeln!(
                                w,
                                "{FIELD}{:<22}={}",
                                format!("m1( {}, {}, {})", r + 1, q + 1, c + 1),
                                fortran(v)
                            )?;
                        }
                    }
                }
            }
        }
        writeln!(w, "{}end {}", self.indent, self.name)
    }
}

/// `v` (finite) in Fortran D notation with 17 significant digits (exact
/// round trip), a space in place of the plus sign: ` 1.2345678901234567D-03`.
pub fn fortran(v: f64) -> String {
    let s = format!("{:.16e}", v.abs());
    let (mant, exp) = s.split_once('e').expect("exponent");
    let e: i32 = exp.parse().expect("integer exponent");
    let sign = if v < 0.0 { '-' } else { ' ' };
    format!(
        "{sign}{mant}D{}{:02}",
        if e < 0 { '-' } else { '+' },
        e.abs()
    )
}

/// Writes the SID_FEM file of `body`: the header line, `refmod`, the
/// frame nodes and the modal objects (see the module documentation).
pub fn write(body: &Body, w: &mut dyn Write) -> io::Result<()> {
    write_refmod(body, w)?;
    writeln!(w, "{OBJ}frame")?;
    for (k, i) in body.interfaces.iter().enumerate() {
        write_frame_node(k, i, body.mode_count(), w)?;
    }
    writeln!(w, "{OBJ}end frame")?;
    let mut modal = Modal::new(body.mode_count());
    modal.set_inertia(&body.invariants);
    modal.set_products(&body.invariants);
    modal.write(w)?;
    writeln!(w, "      end modal")?;
    writeln!(w, " end part")
}

/// The header line, `part`, `new modal` and the `refmod` object: mass and
/// the mode table.
fn write_refmod(body: &Body, w: &mut dyn Write) -> io::Result<()> {
    let inv = &body.invariants;
    let m = inv.mode_count();
    let md = &body.metadata;
    let names: Vec<String> = body
        .interfaces
        .iter()
        .enumerate()
        .map(|(k, i)| format!("{} = {}", k + 1, i.name))
        .collect();
    writeln!(
        w,
        "{:>5}{:>4}    :No. nodes, No. modes:ffr-reduce {} SID_FEM of {}; frame nodes: {}",
        body.interfaces.len(),
        m,
        md.tool_version,
        md.mesh_name,
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    )?;
    writeln!(w, " part")?;
    writeln!(w, "      new modal                                 =")?;
    writeln!(w, "{OBJ}refmod")?;
    writeln!(w, "                {:<32}={}", "mass", fortran(inv.mass))?;
    writeln!(w, "                {:<32}={m:>6}", "nelastq")?;
    for (j, mode) in md.modes.iter().enumerate() {
        // Short names (readers copy them into 20-character fields).
        let kind = match mode.kind {
            ModeKind::Elastic => "Eigen Mode",
            ModeKind::Constraint { .. } => "Static Mode",
            ModeKind::FixedInterface => "Fixed Mode",
        };
        writeln!(
            w,
            "                {:<32}= {kind} {:4} : {:12.3} Hz",
            format!("ielastq ({:4})", j + 1),
            j + 1,
            mode.frequency_hz
        )?;
    }
    writeln!(w, "{OBJ}end refmod")?;
    Ok(())
}

/// Frame node `k + 1` of interface `i`: `origin`, `phi`, `psi` and `AP`.
#[allow(clippy::needless_range_loop)]
fn write_frame_node(k: usize, i: &Interface, m: usize, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "                {:<32}={:>8}", "new node", k + 1)?;
    writeln!(w, "{NODE}{:<27}=    body ref", "rframe")?;
    let mut origin = Taylor::new("origin", NODE, 1, 3, 1, m, 3);
    let mut phi = Taylor::new("phi", NODE, 0, 3, m, m, 3);
    let mut psi = Taylor::new("psi", NODE, 0, 3, m, m, 3);
    let mut ap = Taylor::new("AP", NODE, 1, 3, 3, m, 3);
    for a in 0..3 {
        origin.set0(a, 0, i.position[a]);
        ap.set0(a, a, 1.0);
        for j in 0..m {
            origin.set1(a, j, 0, i.translation[(a, j)]);
            phi.set0(a, j, i.translation[(a, j)]);
            psi.set0(a, j, i.rotation[(a, j)]);
        }
    }
    for j in 0..m {
        let t = [i.rotation[(0, j)], i.rotation[(1, j)], i.rotation[(2, j)]];
        let sk = [[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]];
        for a in 0..3 {
            for b in 0..3 {
                ap.set1(a, j, b, sk[a][b]);
            }
        }
    }
    for t in [&origin, &phi, &psi, &ap] {
        t.write(w)?;
    }
    writeln!(w, "                end node")?;
    Ok(())
}

/// `R_j[a][b] = Ī_ab[j]`.
fn r(inv: &Invariants, j: usize, a: usize, b: usize) -> f64 {
    inv.i_kl(a, b)[j]
}

/// `S_kl[i, j]`.
fn s(inv: &Invariants, k: usize, l: usize, i: usize, j: usize) -> f64 {
    inv.s_kl(k, l)[(i, j)]
}

/// `Kr_k[i, j]`: `Kr_x = −S_yz + S_yzᵀ`, `Kr_y = −S_zx + S_zxᵀ`, `Kr_z = −S_xy + S_xyᵀ`.
fn kr(inv: &Invariants, k: usize, i: usize, j: usize) -> f64 {
    let (a, b) = [(1, 2), (2, 0), (0, 1)][k];
    -s(inv, a, b, i, j) + s(inv, a, b, j, i)
}

/// The modal objects of SID's `new modal`, in file order.
struct Modal {
    md_cm: Taylor,
    jt: Taylor,
    ct: Taylor,
    cr: Taylor,
    me: Taylor,
    gr: Taylor,
    ge: Taylor,
    oe: Taylor,
    ksigma: Taylor,
    ke: Taylor,
    de: Taylor,
}

#[allow(clippy::needless_range_loop)]
impl Modal {
    /// Empty objects for `m` modes.
    fn new(m: usize) -> Modal {
        Modal {
            md_cm: Taylor::new("mdCM", OBJ, 1, 3, 1, m, 3),
            jt: Taylor::new("J", OBJ, 1, 6, 1, m, 3),
            ct: Taylor::new("Ct", OBJ, 0, m, 3, m, 3),
            cr: Taylor::new("Cr", OBJ, 1, m, 3, m, 3),
            me: Taylor::new("Me", OBJ, 0, m, m, m, 2),
            gr: Taylor::new("Gr", OBJ, 1, 3, 3 * m, m, 3),
            ge: Taylor::new("Ge", OBJ, 0, m, 3 * m, m, 3),
            oe: Taylor::new("Oe", OBJ, 1, m, 6, m, 3),
            ksigma: Taylor::new("ksigma", OBJ, 0, m, 1, m, 3),
            ke: Taylor::new("Ke", OBJ, 0, m, m, m, 2),
            de: Taylor::new("De", OBJ, 0, m, m, m, 2),
        }
    }

    /// The terms of `s̄`, `J₀` and the `R_j`: `mdCM`, `J`, `Ct`, `Cr0`,
    /// `Gr0` and `Oe0`.
    fn set_inertia(&mut self, inv: &Invariants) {
        let m = inv.mode_count();
        let Modal {
            md_cm,
            jt,
            ct,
            cr,
            gr,
            oe,
            ..
        } = self;
        let j0 = inv.inertia_about_origin();
        let voigt = |a: [[f64; 3]; 3]| [a[0][0], a[1][1], a[2][2], a[0][1], a[0][2], a[1][2]];
        for (c, v) in voigt(j0).into_iter().enumerate() {
            jt.set0(c, 0, v);
        }
        for k in 0..3 {
            md_cm.set0(k, 0, inv.first_moment[k]);
        }
        for j in 0..m {
            let rj: [[f64; 3]; 3] =
                std::array::from_fn(|a| std::array::from_fn(|b| r(inv, j, a, b)));
            let tr = rj[0][0] + rj[1][1] + rj[2][2];
            let sym: [[f64; 3]; 3] = std::array::from_fn(|a| {
                std::array::from_fn(|b| if a == b { 2.0 * tr } else { 0.0 } - (rj[a][b] + rj[b][a]))
            });
            for (c, v) in voigt(sym).into_iter().enumerate() {
                jt.set1(c, j, 0, v);
            }
            for k in 0..3 {
                md_cm.set1(k, j, 0, inv.s_bar[(k, j)]);
                ct.set0(j, k, inv.s_bar[(k, j)]);
            }
            cr.set0(j, 0, rj[1][2] - rj[2][1]);
            cr.set0(j, 1, rj[2][0] - rj[0][2]);
            cr.set0(j, 2, rj[0][1] - rj[1][0]);
            for a in 0..3 {
                for b in 0..3 {
                    gr.set0(
                        a,
                        3 * j + b,
                        2.0 * (if a == b { tr } else { 0.0 } - rj[b][a]),
                    );
                }
            }
            let oe0 = [
                -rj[2][2] - rj[1][1],
                -rj[2][2] - rj[0][0],
                -rj[1][1] - rj[0][0],
                rj[0][1] + rj[1][0],
                rj[1][2] + rj[2][1],
                rj[2][0] + rj[0][2],
            ];
            for (c, v) in oe0.into_iter().enumerate() {
                oe.set0(j, c, v);
            }
        }
    }

    /// The terms of the `S_kl` and the matrices: `Me`, `Ke`, `De`, `Cr1`,
    /// `Ge`, `Oe1` and `Gr1`.
    fn set_products(&mut self, inv: &Invariants) {
        let m = inv.mode_count();
        let s = |k: usize, l: usize, i: usize, j: usize| s(inv, k, l, i, j);
        let kr = |k: usize, i: usize, j: usize| kr(inv, k, i, j);
        let Modal {
            cr,
            me,
            gr,
            ge,
            oe,
            ke,
            de,
            ..
        } = self;
        for i in 0..m {
            for j in 0..m {
                me.set0(i, j, inv.m_ff[(i, j)]);
                ke.set0(i, j, inv.k_ff[(i, j)]);
                de.set0(i, j, inv.d_ff[(i, j)]);
                for k in 0..3 {
                    cr.set1(i, j, k, kr(k, i, j));
                    ge.set0(i, 3 * j + k, 2.0 * kr(k, i, j));
                }
                let oe1 = [
                    -s(1, 1, i, j) - s(2, 2, i, j),
                    -s(2, 2, i, j) - s(0, 0, i, j),
                    -s(0, 0, i, j) - s(1, 1, i, j),
                    s(0, 1, i, j) + s(0, 1, j, i),
                    s(1, 2, i, j) + s(1, 2, j, i),
                    s(2, 0, i, j) + s(2, 0, j, i),
                ];
                for (c, v) in oe1.into_iter().enumerate() {
                    oe.set1(i, j, c, v);
                }
                // Gr first order: block l = j, expansion mode k = i.
                let trace = s(0, 0, i, j) + s(1, 1, i, j) + s(2, 2, i, j);
                for a in 0..3 {
                    for b in 0..3 {
                        let v = 2.0 * (if a == b { trace } else { 0.0 } - s(b, a, i, j));
                        gr.set1(a, i, 3 * j + b, v);
                    }
                }
            }
        }
    }

    /// Writes the objects in file order.
    fn write(&self, w: &mut dyn Write) -> io::Result<()> {
        for t in [
            &self.md_cm,
            &self.jt,
            &self.ct,
            &self.cr,
            &self.me,
            &self.gr,
            &self.ge,
            &self.oe,
            &self.ksigma,
            &self.ke,
            &self.de,
        ] {
            t.write(w)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::fortran;

    #[test]
    fn fortran_numbers() {
        assert_eq!(fortran(1.25604), " 1.2560400000000000D+00");
        assert_eq!(fortran(-0.25), "-2.5000000000000000D-01");
        assert_eq!(fortran(1e10), " 1.0000000000000000D+10");
        for v in [
            -0.1234567890123456,
            1.6773450405316601,
            std::f64::consts::PI * 1e-300,
            f64::MAX,
        ] {
            let back: f64 = fortran(v).trim().replace('D', "e").parse().unwrap();
            assert_eq!(back, v);
        }
    }
}
