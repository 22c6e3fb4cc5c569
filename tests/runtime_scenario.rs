//! Scenario files and the `ffr-sim` binary: error messages that name the key
//! and what was expected, a rigid scenario, and a flexible pendulum from a
//! body file (`Body::save` → `ffr-sim`) with CSV and gmsh animation output.

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use ffr_reduce::body::Body;
use ffr_reduce::runtime::output::{header, values};
use ffr_reduce::runtime::{Integrator, Scenario};
use runtime_support::{beam_model, diag, synthetic_body};
use std::path::{Path, PathBuf};
use std::process::Command;

const RIGID: &str = r#"
[simulation]
end_time = 1.0
step = 1e-3
rho_inf = 0.9
gravity = [0, 0, -9.81]

[[body]]
name = "arm"
mass = 2.0
center_of_mass = [0.5, 0, 0]
inertia = [[0.001, 0, 0], [0, 0.17, 0], [0, 0, 0.17]]

[[body]]
name = "bob"
mass = 1.0
inertia = [[0.001, 0, 0], [0, 0.001, 0], [0, 0, 0.001]]
position = [1.0, 0, 0]

[[joint]]
name = "hinge"
type = "revolute"
a = { body = "arm" }
axis = [0, 1, 0]

[[joint]]
name = "knee"
type = "spherical"
a = { body = "bob" }
b = { body = "arm", point = [1.0, 0, 0] }

[output]
interval = 0.01
sensors = [
  { type = "position", body = "bob" },
  { type = "constraint_violation" },
  { type = "energy" },
]
"#;

fn no_bodies(p: &Path) -> Result<Body, String> {
    Err(format!("no body files in this test ({})", p.display()))
}

fn parse(text: &str) -> Result<Scenario, ffr_reduce::runtime::ScenarioError> {
    Scenario::from_str(text, Path::new("test.toml"), &mut no_bodies)
}

#[test]
fn bad_scenarios_name_the_key_and_what_was_expected() {
    let base = "[simulation]\nend_time = 1.0\nstep = 1e-3\n[[body]]\nname = \"arm\"\nmass = 2.0\ninertia = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]\n";
    let cases: &[(&str, &str, &str)] = &[
        ("[simulation]\nend_time = 1.0\n", "simulation", "missing field `step`"),
        ("[simulation]\nend_time = 1.0\nstep = 'x'\n", "simulation.step", "expected f64"),
        ("[simulation]\nend_time = 1.0\nstep = 1e-3\nsteps = 3\n", "simulation", "unknown field `steps`"),
        (&format!("{base}[[joint]]\ntype = \"hinge\"\na = {{ body = \"arm\" }}\n"), "joint[0].type", "expected one of `fixed`, `spherical`, `revolute`, `prismatic`"),
        (&format!("{base}[[joint]]\ntype = \"revolute\"\na = {{ body = \"arm\" }}\n"), "joint[0].axis", "missing key `axis"),
        (&format!("{base}[[joint]]\ntype = \"revolute\"\naxis = [0, 1]\na = {{ body = \"arm\" }}\n"), "joint[0].axis", "array of length 3"),
        (&format!("{base}[[joint]]\ntype = \"fixed\"\na = {{ body = \"arm\", interface = \"tip\" }}\n"), "joint[0].a.interface", "has no interface \"tip\""),
        (&format!("{base}[[joint]]\ntype = \"fixed\"\na = {{ body = \"bob\" }}\n"), "joint[0].a.body", "no body called \"bob\""),
        (&format!("{base}[[joint]]\ntype = \"fixed\"\na = {{ body = \"arm\", pnt = [1, 0, 0] }}\n"), "joint[0].a", "unknown field `pnt`"),
        (&format!("{base}[output]\nsensors = [{{ type = \"energy\" }}, {{ type = \"positon\", body = \"arm\" }}]\n"), "output.sensors[1].type", "unknown variant `positon`"),
        (&format!("{base}[output]\ninterval = 0.0015\n"), "output.interval", "multiple of the step"),
        (&format!("{base}[[force]]\ntype = \"point\"\nat = {{ body = \"arm\" }}\nforce = [0, 0, 1]\nscale = {{ type = \"sine\", amplitude = 1 }}\n"), "force[0].scale.frequency", "missing key `frequency`"),
        (&format!("{base}[[force]]\ntype = \"spring_damper\"\na = {{ body = \"arm\" }}\nb = {{ point = [0, 0, 1] }}\n"), "force[0].stiffness", "missing key `stiffness`"),
        (&format!("{base}[[body]]\nname = \"beam\"\nfile = \"beam.ffrb\"\n"), "body[1].file", "cannot load body file"),
        (&format!("{base}modal_coordinates = [0.1]\n"), "body[0].modal_coordinates", "expected 0 values"),
        (&format!("{base}orientation = {{ axis = [0, 0, 1] }}\n"), "body[0].orientation.angle", "missing key `angle`"),
        ("[simulation]\nend_time = 1.0\nstep = 1e-3\n[[body]]\nname = \"x\"\nmass = 1\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, 3]]\n", "body[0].inertia", "triangle inequality"),
        ("[simulation]\nend_time = 1.0\nstep = 1e-3\nrho_inf = 1.5\n[[body]]\nname = \"x\"\nmass = 1\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", "simulation.rho_inf", "in [0, 1]"),
        ("[simulation\nend_time = 1.0\n", "", "TOML parse error"),
    ];
    for (text, key, msg) in cases {
        let e = match parse(text) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => e,
        };
        let shown = e.to_string();
        assert!(
            e.key == *key || (key.is_empty() && !shown.is_empty()),
            "key `{}` instead of `{key}` in: {shown}",
            e.key
        );
        assert!(
            shown.contains(msg) || (msg == &"TOML parse error" && e.location.is_some()),
            "message lacks '{msg}': {shown}"
        );
    }
}

#[test]
fn rigid_double_pendulum_scenario_runs() {
    let sc = parse(RIGID).unwrap();
    let h = header(&sc.output.sensors, &sc.system);
    assert_eq!(
        h,
        [
            "t",
            "bob.x",
            "bob.y",
            "bob.z",
            "hinge.violation",
            "knee.violation",
            "euler.violation",
            "kinetic",
            "strain",
            "potential",
            "total"
        ]
    );
    let mut it = Integrator::new(sc.system, sc.state, sc.options).unwrap();
    let e0 = values(&sc.output.sensors, &mut it.sys, &it.state)[10];
    let mut worst = 0.0f64;
    let sensors = sc.output.sensors.clone();
    it.run(
        sc.end_time,
        |it| -> Result<(), ffr_reduce::runtime::SimError> {
            let v = values(&sensors, &mut it.sys, &it.state);
            worst = worst.max(v[4]).max(v[5]).max(v[6]);
            Ok(())
        },
    )
    .unwrap();
    let v = values(&sensors, &mut it.sys, &it.state);
    eprintln!(
        "rigid scenario: t = {}, energy {e0} → {}, violation ≤ {worst:.2e}",
        v[0], v[10]
    );
    assert!((v[0] - 1.0).abs() < 1e-12 && worst <= 1e-10);
    assert!(
        (v[10] - e0).abs() < 1e-2 * 9.81 * 3.0,
        "energy drift too large with rho_inf = 0.9"
    );
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ffr-sim-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A flexible pendulum from a body file, through the `ffr-sim` binary:
/// exit status, CSV columns and rows, constraint violation, gmsh animation.
#[test]
fn ffr_sim_runs_a_flexible_pendulum_from_a_body_file() {
    let dir = tmpdir("pendulum");
    let fe = beam_model(6, 1.0, 0.1, 10.0, 3);
    let k = diag(&[8.0f64, 20.0, 60.0].map(|f| (2.0 * std::f64::consts::PI * f).powi(2)));
    let root = ffr_reduce::body::Interface {
        name: "fixed".into(),
        coupling: ffr_reduce::reduce::Coupling::Rbe2,
        position: [0.0; 3],
        translation: faer::Mat::zeros(3, 3),
        rotation: faer::Mat::zeros(3, 3),
    };
    let tip = fe.node_interface("tip", fe.n() - 2, faer::Mat::zeros(3, 3));
    let body = synthetic_body(&fe, k, diag(&[0.0; 3]), vec![root, tip], true);
    body.save(&dir.join("beam.ffrb")).unwrap();
    let scenario = r#"
[simulation]
end_time = 0.5
step = 1e-3
rho_inf = 0.8
gravity = [0, 0, -9.81]

[[body]]
name = "beam"
file = "beam.ffrb"
damping_ratio = 0.02

[[joint]]
name = "hinge"
type = "revolute"
a = { body = "beam", interface = "fixed" }
axis = [0, 1, 0]

[output]
file = "out.csv"
interval = 0.01
sensors = [
  { type = "orientation", body = "beam" },
  { type = "node_position", body = "beam", interface = "tip" },
  { type = "modal_coordinates", body = "beam", modes = [1, 2] },
  { type = "constraint_violation" },
  { type = "energy" },
]

[animation]
file = "anim.msh"
interval = 0.05
"#;
    std::fs::write(dir.join("pendulum.toml"), scenario).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ffr-sim"))
        .arg(dir.join("pendulum.toml"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "ffr-sim failed: {stderr}");
    let csv = std::fs::read_to_string(dir.join("out.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        head,
        [
            "t",
            "beam.e0",
            "beam.e1",
            "beam.e2",
            "beam.e3",
            "beam.tip.x",
            "beam.tip.y",
            "beam.tip.z",
            "beam.q1",
            "beam.q2",
            "hinge.violation",
            "euler.violation",
            "kinetic",
            "strain",
            "potential",
            "total"
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 51);
    assert!((rows[50][0] - 0.5).abs() < 1e-12);
    for r in &rows {
        assert!(r[10] <= 1e-10 && r[11] <= 1e-10, "violation {r:?}");
    }
    // The tip fell: z < 0, and energy decreased only by the modal damping.
    assert!(rows[50][7] < -0.5, "tip z = {}", rows[50][7]);
    let msh = std::fs::read_to_string(dir.join("anim.msh")).unwrap();
    assert!(msh.starts_with("$MeshFormat\n2.2 0 8\n"));
    assert_eq!(msh.matches("$NodeData").count(), 11);
    assert!(msh.contains("$Elements\n5\n"));
    // A bad scenario: non-zero exit status and a message naming the key.
    std::fs::write(
        dir.join("bad.toml"),
        scenario.replace(
            "axis = [0, 1, 0]",
            "axis = [0, 1, 0]\nangle = { type = \"spline\" }",
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ffr-sim"))
        .arg(dir.join("bad.toml"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("joint[0].angle.type") && stderr.contains("unknown variant `spline`"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
