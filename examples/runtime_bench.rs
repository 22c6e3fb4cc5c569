//! Runtime benchmark: one flexible body with 20 modes on a revolute joint
//! under gravity, 10⁵ generalised-α steps (DESIGN.md "Runtime"; issue 6).
//!
//! ```sh
//! cargo run --release --example runtime_bench                 # synthetic 20-mode beam
//! cargo run --release --example runtime_bench -- BODY.ffrb IFACE [STEPS] [STEP] [RHO] [STIFFENING] [CASE]
//! ```
//!
//! BODY may be `synthetic`. STIFFENING is `off` (default) or `on`: the body
//! file's geometric stiffening, or, when it has none, synthetic `K̄_G^j`
//! for every load case of its interfaces (random symmetric, decaying as
//! `1/(1 + (a − b)²)` away from the diagonal, scaled so that
//! `p_j K̄_G^j` at typical loads — 10 m/s², 10 rad/s², 10 rad²/s², 100 N,
//! 50 N m — is 1e-4 of `√(k_a k_b)`, a strain-like level;
//! `STIFFENING_SCALE` sets another fraction). CASE is `pendulum` (default) or
//! `spinup`: the hinge becomes a rotation driver about the global z axis,
//! spinning the body up to 20 rad/s in 0.5 s (`TimeFn::SpinUp`).
//! `STIFFENING_TANGENT=off` leaves the `q̈` and `λ` derivatives of the
//! stiffening forces out of the Newton matrix (`Options::stiffening_tangent`).
//!
//! The synthetic body is a 1 m steel-like beam (10 kg) of lumped nodes with
//! 20 made-up, M-orthonormal bending/torsion shapes clamped at x = 0 and
//! frequencies 40 Hz … 4 kHz; the hinge (axis y) is at the clamped end. With
//! a body file, the hinge is at interface IFACE. Prints one JSON line.

#![allow(clippy::needless_range_loop)]

use faer::Mat;
use ffr_reduce::body::{Body, LoadCase, Stiffening, StiffeningCase};
use ffr_reduce::runtime::kinematics::{frame_from_axis, V3};
use ffr_reduce::runtime::{
    BodyInit, Integrator, Joint, JointKind, Marker, Options, SimBody, State, System, TimeFn,
};
use std::time::Instant;

fn synthetic(m: usize) -> SimBody {
    // 21 cross-sections of 4 nodes, lumped masses.
    let (len, w, mass, ns) = (1.0f64, 0.05f64, 10.0f64, 21usize);
    let mut x = Vec::new();
    for s in 0..ns {
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            x.push([len * s as f64 / (ns - 1) as f64, 0.5 * w * a, 0.5 * w * b]);
        }
    }
    let n = x.len();
    let mi: Vec<f64> = (0..n)
        .map(|i| {
            mass / (4.0 * (ns - 1) as f64)
                * if i / 4 == 0 || i / 4 == ns - 1 {
                    0.5
                } else {
                    1.0
                }
        })
        .collect();
    let mut phi = vec![vec![0.0; m]; 3 * n];
    for c in 0..m {
        let kk = (c / 3) as f64;
        let k = (2.0 * kk + 1.0) * std::f64::consts::PI / 2.0;
        for i in 0..n {
            let xi = x[i][0] / len;
            let wdef = 1.0 - (k * xi).cos() + 0.1 * (kk + 1.0) * xi * xi;
            match c % 3 {
                0 | 1 => {
                    let dir = 1 + c % 3;
                    phi[3 * i + dir][c] = wdef;
                    phi[3 * i][c] = -x[i][dir] * (k * (k * xi).sin() + 0.2 * (kk + 1.0) * xi) / len;
                }
                _ => {
                    phi[3 * i + 1][c] = -x[i][2] * wdef;
                    phi[3 * i + 2][c] = x[i][1] * wdef;
                }
            }
        }
    }
    // M-orthonormalise (Gram–Schmidt twice, lumped M).
    let dot = |a: &[f64], b: &[f64]| {
        (0..n)
            .map(|i| mi[i] * (0..3).map(|k| a[3 * i + k] * b[3 * i + k]).sum::<f64>())
            .sum::<f64>()
    };
    let mut cols: Vec<Vec<f64>> = (0..m).map(|c| phi.iter().map(|r| r[c]).collect()).collect();
    for c in 0..m {
        for _ in 0..2 {
            for d in 0..c {
                let p = dot(&cols[d], &cols[c]);
                let (a, b) = cols.split_at_mut(c);
                b[0].iter_mut().zip(&a[d]).for_each(|(x, y)| *x -= p * y);
            }
        }
        let nn = dot(&cols[c], &cols[c]).sqrt();
        cols[c].iter_mut().for_each(|x| *x /= nn);
    }
    let s = |k: usize, c: usize| (0..n).map(|i| cols[c][3 * i + k]).collect::<Vec<_>>();
    let q = |a: &[f64], b: &[f64]| (0..n).map(|i| mi[i] * a[i] * b[i]).sum::<f64>();
    let ones = vec![1.0; n];
    let xk = |k: usize| (0..n).map(|i| x[i][k]).collect::<Vec<_>>();
    let mut second = [[0.0; 3]; 3];
    for k in 0..3 {
        for l in 0..3 {
            second[k][l] = q(&xk(k), &xk(l));
        }
    }
    let freqs: Vec<f64> = (0..m).map(|c| 40.0 * (1.0 + c as f64).powf(1.5)).collect();
    let inv = ffr_reduce::body::Invariants {
        mass,
        first_moment: [q(&xk(0), &ones), q(&xk(1), &ones), q(&xk(2), &ones)],
        second_moment: second,
        s_bar: Mat::from_fn(3, m, |k, c| q(&ones, &s(k, c))),
        s_kl: std::array::from_fn(|kl| Mat::from_fn(m, m, |a, b| q(&s(kl / 3, a), &s(kl % 3, b)))),
        i_kl: std::array::from_fn(|kl| (0..m).map(|c| q(&xk(kl / 3), &s(kl % 3, c))).collect()),
        m_ff: Mat::from_fn(m, m, |a, b| (0..3).map(|k| q(&s(k, a), &s(k, b))).sum()),
        k_ff: Mat::from_fn(m, m, |a, b| {
            if a == b {
                (2.0 * std::f64::consts::PI * freqs[a]).powi(2)
            } else {
                0.0
            }
        }),
        d_ff: Mat::zeros(m, m),
    };
    let mut b = SimBody::from_invariants("beam", &inv, vec![]).unwrap();
    b.set_modal_damping(0.01);
    b
}

/// Size of the synthetic `p_j K̄_G^j` at typical loads relative to
/// `√(k_a k_b)` (environment `STIFFENING_SCALE` overrides).
fn scale() -> f64 {
    std::env::var("STIFFENING_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e-4)
}

/// Synthetic stiffening for every load case of `b`'s interfaces (module
/// documentation).
fn synthetic_stiffening(b: &SimBody) -> Stiffening {
    let nm = b.nm();
    let mut seed = 0x9e3779b97f4a7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let scale = scale();
    let names: Vec<&str> = b.interfaces.iter().map(|i| i.name.as_str()).collect();
    let cases = LoadCase::all(names)
        .into_iter()
        .map(|load| {
            let typical = match &load {
                LoadCase::Acceleration { .. }
                | LoadCase::AngularAcceleration { .. }
                | LoadCase::Centrifugal { .. } => 10.0,
                LoadCase::Interface { dof, .. } if *dof < 3 => 100.0,
                LoadCase::Interface { .. } => 50.0,
            };
            let r = Mat::from_fn(nm, nm, |_, _| next());
            let matrix = Mat::from_fn(nm, nm, |i, j| {
                let k = (b.k_ff[i * nm + i] * b.k_ff[j * nm + j]).sqrt();
                let decay = 1.0 + (i as f64 - j as f64).powi(2);
                scale * k * 0.5 * (r[(i, j)] + r[(j, i)]) / (typical * decay)
            });
            StiffeningCase { load, matrix }
        })
        .collect();
    Stiffening { cases }
}

/// User CPU time of this process [s] (Linux `/proc/self/stat`, 10 ms ticks).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<f64>().ok()? / 100.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (mut body, iface) = match args.get(1).filter(|a| *a != "synthetic") {
        Some(path) => {
            let b =
                Body::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
            let iface = args.get(2).cloned().unwrap_or_else(|| "fixed".into());
            (SimBody::flexible("beam", &b).unwrap(), Some(iface))
        }
        None => (synthetic(20), None),
    };
    let steps: usize = args.get(3).map_or(100_000, |s| s.parse().unwrap());
    let h: f64 = args.get(4).map_or(1e-4, |s| s.parse().unwrap());
    let rho: f64 = args.get(5).map_or(0.8, |s| s.parse().unwrap());
    let stiff = args.get(6).is_some_and(|s| s == "on");
    let spinup = args.get(7).is_some_and(|s| s == "spinup");
    if stiff && body.stiffening.is_none() {
        body.set_stiffening(&synthetic_stiffening(&body)).unwrap();
    } else if !stiff {
        body.disable_stiffening();
    }
    let cases = body.stiffening.as_ref().map_or(0, |s| s.len());
    let nm = body.nm();
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(body);
    let axes = frame_from_axis(&if spinup { V3::z() } else { V3::y() });
    let a = match &iface {
        Some(name) => {
            let i = sys.bodies[b]
                .interface(name)
                .unwrap_or_else(|| panic!("no interface {name}"));
            Marker::interface(b, &sys.bodies[b], i, axes)
        }
        None => Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes),
    };
    let nq = sys.nq();
    let (mut q, mut v) = (vec![0.0; nq], vec![0.0; nq]);
    sys.set_initial(b, &BodyInit::default(), &mut q, &mut v)
        .unwrap();
    let p0 = sys.marker(&a, &q, &v).p;
    sys.add_joint(Joint {
        name: "hinge".into(),
        kind: if spinup {
            JointKind::RotationDriver(TimeFn::SpinUp {
                omega: 20.0,
                duration: 0.5,
            })
        } else {
            JointKind::Revolute
        },
        a,
        b: Marker::ground(p0, axes),
    })
    .unwrap();
    let opts = Options {
        step: h,
        rho_inf: rho,
        stiffening_tangent: std::env::var("STIFFENING_TANGENT").map_or(true, |v| v != "off"),
        ..Default::default()
    };
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let mut it = Integrator::new(
        sys,
        State {
            t: 0.0,
            q,
            v,
            qdd: vec![],
            lambda: vec![],
        },
        opts,
    )
    .unwrap();
    for _ in 0..steps {
        it.step().unwrap();
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) => format!("{:.3}", b - a),
        _ => "null".into(),
    };
    let o = it.sys.bodies[0].offset;
    let th = &it.state.q[o + 3..o + 7];
    let a = ffr_reduce::runtime::kinematics::rotation(&ffr_reduce::runtime::kinematics::Quat::new(
        th[0], th[1], th[2], th[3],
    ));
    let angle = (-a[(2, 0)]).atan2(a[(0, 0)]); // rotation about y
    println!(
        "{{\"modes\": {nm}, \"stiffening_cases\": {cases}, \"case\": \"{}\", \"steps\": {steps}, \"step\": {h}, \"rho_inf\": {rho}, \"seconds\": {wall:.4}, \"cpu_seconds\": {cpu}, \"us_per_step\": {:.3}, \"newton_iterations\": {}, \"factorisations\": {}, \"final_angle\": {angle:.9}, \"final_q2\": {:.6e}}}",
        if spinup { "spinup" } else { "pendulum" },
        1e6 * wall / steps as f64,
        it.stats.iterations,
        it.stats.jacobians,
        it.state.q[o + 8]
    );
}
