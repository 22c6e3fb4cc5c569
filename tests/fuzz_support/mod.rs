//! The entry points of untrusted input, shared by the fuzz targets
//! (`fuzz/fuzz_targets/`), the replay of their findings (`tests/fuzz_replay.rs`)
//! and the mutation tests (`tests/mutation.rs`).
//!
//! Each entry takes bytes through a parser and then through what the
//! command-line tools do next with what it accepted, so that the fuzzers reach
//! every place a bad file gets to:
//!
//! | entry | parser | then, as |
//! |---|---|---|
//! | [`mesh`] | `Mesh::from_bytes` | `info` (assembly, mass properties), `reduce` (scaling, group checks), the body stage's element sets |
//! | [`body`] | `Body::from_bytes` | `inspect` (summary), `export` (every format), a re-serialisation that must give the same body, `ffr-sim` on a scenario of the body alone (initial conditions, one step) |
//! | [`config`] | `Config::from_str` | `ffr-reduce` on [`BASE_MESH`] (overrides, group checks, assembly, reduction, the body file) |
//! | [`scenario`] | `Scenario::from_str`, bodies from [`small_body`] | `ffr-sim --check` (initial conditions), the first CSV row and one step |
//!
//! `Ok` means the input was accepted, `Err` carries the message a user would
//! see; a panic anywhere is a bug.
#![allow(dead_code)]

use ffr_reduce::body::export::{self, json, ExportFormat, ExportOptions};
use ffr_reduce::body::{Body, BodySource, Damping, ElementSet};
use ffr_reduce::config::{Config, Damping as ConfigDamping, Overrides};
use ffr_reduce::fem::{self, MassProperties, Material, MaterialAssignment};
use ffr_reduce::mesh::Mesh;
use ffr_reduce::reduce::{self, Coupling, InterfaceSpec, Method};
use ffr_reduce::runtime::{output, Integrator, Scenario};
use std::path::Path;
use std::sync::OnceLock;

/// The mesh of [`small_body`]: 12 hex8 on a 2 × 1 × 1 m block, with the
/// physical groups `solid`, `fixed`, `tip`, `edge` and `corner`.
pub const BASE_MESH: &[u8] = include_bytes!("../data/hex8_41a.msh");

/// Configuration of [`small_body`]: clamped at `fixed`, an RBE3 `tip`,
/// 3 elastic modes, 2 % damping, full modes stored (about 10 kB).
pub const BODY_CONFIG: &str = include_str!("../data/config/body.toml");

/// File name under which scenarios find [`small_body`].
pub const BODY_FILE: &str = "beam.ffrb";

/// Largest mesh (elements) that [`mesh`] also assembles.
const MAX_ASSEMBLED: usize = 2000;

/// [`BASE_MESH`], read.
pub fn base_mesh() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| Mesh::from_bytes("hex8_41a.msh", BASE_MESH).expect("base mesh"))
}

/// A small valid body: [`BASE_MESH`] reduced with [`BODY_CONFIG`].
pub fn small_body() -> &'static Body {
    static BODY: OnceLock<Body> = OnceLock::new();
    BODY.get_or_init(|| {
        let config = Config::from_str(BODY_CONFIG).expect("body config");
        reduced_body(&config).expect("small body")
    })
}

/// What `ffr-reduce MESH --config CONFIG` makes of [`BASE_MESH`]: the mesh
/// in the configuration's length unit, its groups checked, assembled,
/// reduced, and the body with the configured damping and full modes.
fn reduced_body(config: &Config) -> Result<Body, Rejected> {
    let mut mesh = base_mesh().clone();
    mesh.scale(config.length_unit.to_metres());
    config.check_mesh(&mesh).map_err(at("check_mesh"))?;
    let asm = fem::assemble(&mesh, &config.materials).map_err(at("assemble"))?;
    let red = reduce::run(&mesh, &asm, &config.reduction(), &mut |_| {}).map_err(at("reduce"))?;
    let source = BodySource {
        mesh_name: "hex8_41a.msh".into(),
        mesh_sha256: ffr_reduce::body::sha256_hex(BASE_MESH),
        config: config.to_json(),
    };
    let damping = match &config.damping {
        ConfigDamping::None => Damping::None,
        ConfigDamping::Ratio(z) => Damping::Uniform(*z),
        ConfigDamping::Ratios(v) => {
            let mut v = v.clone();
            if let Some(&last) = v.last() {
                v.resize(v.len().max(red.basis.modes.ncols()), last);
            }
            Damping::Ratios(v)
        }
        &ConfigDamping::Rayleigh { alpha, beta } => Damping::Rayleigh { alpha, beta },
    };
    let elements = config
        .output
        .store_full_modes
        .then(|| ElementSet::from_mesh(&mesh));
    Body::from_basis(
        &red.basis,
        asm.scalar_mass.as_ref(),
        source,
        &damping,
        elements,
    )
    .map_err(at("body"))
}

/// The body file of [`small_body`].
pub fn small_body_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| small_body().to_bytes().expect("body bytes"))
}

/// Why an entry did not accept its input: the stage that refused it and the
/// message a user would see.
#[derive(Clone, Debug, PartialEq)]
pub struct Rejected {
    /// `parse` for the parser itself, else the later stage (`assemble`, ...).
    pub stage: &'static str,
    /// The error message.
    pub message: String,
}

/// Maps an error to a [`Rejected`] of `stage`.
fn at<E: std::fmt::Display>(stage: &'static str) -> impl Fn(E) -> Rejected {
    move |e| Rejected {
        stage,
        message: e.to_string(),
    }
}

/// The input as text, as `read_to_string` takes a file: an error naming `file`.
fn text<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, Rejected> {
    std::str::from_utf8(bytes).map_err(|e| at("parse")(format!("cannot read {file}: {e}")))
}

/// File name of the mesh in [`mesh`]'s messages.
pub const MESH_FILE: &str = "fuzz.msh";
/// File name of the body file in [`body`]'s messages.
pub const BODY_INPUT: &str = "fuzz.ffrb";
/// Name of the configuration in [`config`]'s messages.
pub const CONFIG_FILE: &str = "<config>";
/// Path of the scenario in [`scenario`]'s messages.
pub const SCENARIO_FILE: &str = "fuzz/scenario.toml";

/// A mesh file: read, then what `info` and `reduce` do with it (scaling,
/// group checks, assembly and mass properties, the body stage's element sets).
pub fn mesh(bytes: &[u8]) -> Result<Mesh, Rejected> {
    let mut mesh = Mesh::from_bytes(MESH_FILE, bytes).map_err(at("parse"))?;
    mesh.scale(1e-3);
    let _ = mesh.bounding_box();
    let config = Config::from_str(BODY_CONFIG).expect("body config");
    let _ = config.check_mesh(&mesh).map_err(|e| e.to_string());
    let _ = ElementSet::from_mesh(&mesh);
    if mesh.element_count() <= MAX_ASSEMBLED {
        let asm = fem::assemble(&mesh, &MaterialAssignment::default()).map_err(at("assemble"))?;
        let _ = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    }
    Ok(mesh)
}

/// A body file: read, then what `inspect`, `export` and `ffr-sim` do with it.
/// An accepted body must write back to bytes that read as the same body.
pub fn body(bytes: &[u8]) -> Result<Body, Rejected> {
    let body = Body::from_bytes(bytes, Path::new(BODY_INPUT)).map_err(at("parse"))?;
    let _ = json::summary(&body);
    let _ = (body.inertia(), body.center_of_mass());
    let full = body
        .full_modes
        .as_ref()
        .is_some_and(|f| !f.elements.is_empty());
    for format in ExportFormat::ALL {
        if !format.needs_full_modes() || full {
            export::write(
                &body,
                format,
                &ExportOptions::default(),
                &mut std::io::sink(),
            )
            .map_err(at("export"))?;
        }
    }
    write_and_read_back(&body)?;
    let _ = fly(&body);
    Ok(body)
}

/// `ffr-sim` on a scenario of `body` alone ([`FREE_BODY`]).
pub fn fly(body: &Body) -> Result<(), Rejected> {
    simulate(FREE_BODY, &mut |_| Ok(body.clone()))
}

/// A scenario of one free flexible body spinning under gravity.
const FREE_BODY: &str = "[simulation]\nend_time = 0.01\nstep = 1e-3\ngravity = [0, 0, -9.81]\n\
[[body]]\nname = \"b\"\nfile = \"beam.ffrb\"\nangular_velocity = [0.1, 0.2, 0.3]\n\
[output]\nsensors = [{ type = \"energy\" }, { type = \"momentum\" }]\n";

/// Writes `body` to bytes, which must read back as the same body (the same
/// bytes again): the tools never write a body file they cannot read.
fn write_and_read_back(body: &Body) -> Result<(), Rejected> {
    let bytes = body.to_bytes().map_err(at("write"))?;
    let back = Body::from_bytes(&bytes, Path::new("written.ffrb"))
        .unwrap_or_else(|e| panic!("a written body file does not read back: {e}"));
    assert!(
        back.to_bytes().ok().as_deref() == Some(&bytes[..]),
        "a written body file reads back as another body"
    );
    Ok(())
}

/// A configuration file: parsed, then what `ffr-reduce` does with it:
/// command-line overrides, and the whole run on [`BASE_MESH`] (groups checked,
/// assembly, reduction, body, body file, which must read back as the body).
pub fn config(bytes: &[u8]) -> Result<Config, Rejected> {
    let config = Config::from_str(text(bytes, CONFIG_FILE)?).map_err(at("parse"))?;
    let _ = serde_json::to_string(&config.to_json());
    let mut plain = config.clone();
    plain.apply(Overrides::default()).map_err(at("overrides"))?;
    let mut over = config.clone();
    let _ = over.apply(Overrides {
        materials: vec![("solid".into(), Material::STEEL)],
        interfaces: vec![InterfaceSpec {
            name: "tip".into(),
            coupling: Coupling::Rbe2,
            master: None,
        }],
        method: Some(Method::Guyan),
        modes: Some(4),
        ..Default::default()
    });
    write_and_read_back(&reduced_body(&config)?)?;
    Ok(config)
}

/// A scenario file: built with [`small_body`] as `beam.ffrb`, then what
/// `ffr-sim` does before writing output (initial conditions, the CSV header
/// and first row) and one step.
pub fn scenario(bytes: &[u8]) -> Result<(), Rejected> {
    let mut loader = |p: &Path| -> Result<Body, String> {
        match p.file_name() {
            Some(n) if n == BODY_FILE => Ok(small_body().clone()),
            _ => Err(format!("no body file {}", p.display())),
        }
    };
    simulate(text(bytes, SCENARIO_FILE)?, &mut loader)
}

/// What `ffr-sim` does with a scenario text (at [`SCENARIO_FILE`]) before
/// writing output, and one step.
fn simulate(
    text: &str,
    loader: &mut dyn FnMut(&Path) -> Result<Body, String>,
) -> Result<(), Rejected> {
    let sc = Scenario::from_str(text, Path::new(SCENARIO_FILE), loader).map_err(at("parse"))?;
    let _ = output::header(&sc.output.sensors, &sc.system);
    let mut it =
        Integrator::new(sc.system, sc.state, sc.options).map_err(at("initial conditions"))?;
    let _ = output::values(&sc.output.sensors, &mut it.sys, &it.state);
    it.step().map_err(at("step"))
}

/// An entry: whether it accepted the input.
pub type Accepts = fn(&[u8]) -> bool;

/// The entries by target name (the fuzz targets' and `tests/data/fuzz/<name>/`).
pub const TARGETS: [(&str, Accepts); 4] = [
    ("mesh", |b| mesh(b).is_ok()),
    ("body", |b| body(b).is_ok()),
    ("config", |b| config(b).is_ok()),
    ("scenario", |b| scenario(b).is_ok()),
];
