//! Runtime benchmark: one flexible body with 20 modes on a revolute joint
//! under gravity, 10⁵ generalised-α steps (DESIGN.md "Runtime"; issue 6).
//!
//! ```sh
//! cargo run --release --example runtime_bench                 # synthetic 20-mode beam
//! cargo run --release --example runtime_bench -- BODY.ffrb IFACE [STEPS] [STEP] [RHO]
//! ```
//!
//! The synthetic body is a 1 m steel-like beam (10 kg) of lumped nodes with
//! 20 made-up, M-orthonormal bending/torsion shapes clamped at x = 0 and
//! frequencies 40 Hz … 4 kHz; the hinge (axis y) is at the clamped end. With
//! a body file, the hinge is at interface IFACE. Prints one JSON line.

#![allow(clippy::needless_range_loop)]

use faer::Mat;
use ffr_reduce::body::Body;
use ffr_reduce::runtime::kinematics::{frame_from_axis, V3};
use ffr_reduce::runtime::{
    BodyInit, Integrator, Joint, JointKind, Marker, Options, SimBody, State, System,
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

/// User CPU time of this process [s] (Linux `/proc/self/stat`, 10 ms ticks).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<f64>().ok()? / 100.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (body, iface) = match args.get(1) {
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
    let nm = body.nm();
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(body);
    let axes = frame_from_axis(&V3::y());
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
        kind: JointKind::Revolute,
        a,
        b: Marker::ground(p0, axes),
    })
    .unwrap();
    let opts = Options {
        step: h,
        rho_inf: rho,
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
        "{{\"modes\": {nm}, \"steps\": {steps}, \"step\": {h}, \"rho_inf\": {rho}, \"seconds\": {wall:.4}, \"cpu_seconds\": {cpu}, \"us_per_step\": {:.3}, \"newton_iterations\": {}, \"factorisations\": {}, \"final_angle\": {angle:.9}, \"final_q2\": {:.6e}}}",
        1e6 * wall / steps as f64,
        it.stats.iterations,
        it.stats.jacobians,
        it.state.q[o + 8]
    );
}
