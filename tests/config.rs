//! The configuration file: parsing, defaults, error messages, overrides,
//! mesh checks, the effective JSON.

mod reduce_support;

use ffr_reduce::config::{Config, ConfigError, Damping, Overrides};
use ffr_reduce::fem::Material;
use ffr_reduce::mesh::LengthUnit;
use ffr_reduce::reduce::{Coupling, InterfaceSpec, Method, Reference};

fn err(text: &str) -> String {
    Config::from_str(text).unwrap_err().to_string()
}

#[test]
fn example_parses_and_is_commented() {
    let text = Config::example();
    assert!(
        text.lines()
            .filter(|l| l.trim_start().starts_with('#'))
            .count()
            > 20
    );
    let c = Config::from_str(text).unwrap();
    assert_eq!(c.method, Method::CraigBampton);
    assert_eq!(
        c.reference,
        Reference::Clamped {
            interface: "fixed".into()
        }
    );
    assert_eq!(
        c.interfaces
            .iter()
            .map(|i| (i.name.as_str(), i.coupling))
            .collect::<Vec<_>>(),
        [("fixed", Coupling::Rbe2), ("tip", Coupling::Rbe3)]
    );
    assert_eq!(c.damping, Damping::Ratio(0.02));
    assert_eq!(
        c.output.file.as_deref(),
        Some(std::path::Path::new("part.ffrb"))
    );
    // The example fits the shipped beam mesh.
    let mesh = ffr_reduce::mesh::Mesh::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/meshes/beam_tet10.msh"
    ))
    .unwrap();
    c.check_mesh(&mesh).unwrap();
}

#[test]
fn defaults_free_body_twelve_modes_steel() {
    let c = Config::from_str("").unwrap();
    assert_eq!(c, Config::default());
    let r = c.reduction();
    assert_eq!(
        (r.method, r.reference.clone(), r.mode_count()),
        (Method::Modal, Reference::Free, 12)
    );
    assert_eq!(c.materials.default, Material::STEEL);
    let j = c.to_json();
    assert_eq!(j["reduction"]["modes"], 12);
    assert_eq!(j["reduction"]["sturm_check"], true);
    assert_eq!(j["reference"]["condition"], "free");
    assert_eq!(j["material"]["default"]["E"], 210e9);
    assert!(j["damping"].is_null());
}

#[test]
fn full_file() {
    let c = Config::from_str(
        r#"
[mesh]
length_unit = "mm"
[material.default]
rho = 2700
[material.housing]
E = 70e9
[interfaces.tip]
coupling = "rbe3"
master = [1000, 50, 25]
[interfaces.bolt]
coupling = "rbe2"
[reference]
condition = "three-point"
points = ["bolt", "tip", "corner"]
[reduction]
method = "modal"
fmax = 1500.0
sturm_check = false
[damping]
rayleigh = [0.1, 1e-5]
[output]
store_full_modes = true
"#,
    )
    .unwrap();
    assert_eq!(c.length_unit, LengthUnit::Millimetre);
    assert_eq!(c.materials.default.density, 2700.0);
    assert_eq!(c.materials.default.youngs_modulus, 210e9);
    assert_eq!(c.materials.groups[0].0, "housing");
    assert_eq!(
        (
            c.materials.groups[0].1.youngs_modulus,
            c.materials.groups[0].1.density
        ),
        (70e9, 2700.0)
    );
    // File order is kept (tip before bolt), masters scaled to metres for the reduction.
    assert_eq!(c.interfaces[0].name, "tip");
    assert_eq!(c.reduction().interfaces[0].master, Some([1.0, 0.05, 0.025]));
    assert_eq!(c.reduction().mode_count(), 0);
    assert_eq!(
        c.damping,
        Damping::Rayleigh {
            alpha: 0.1,
            beta: 1e-5
        }
    );
    let j = c.to_json();
    assert_eq!(j["interfaces"][0]["name"], "tip");
    assert_eq!(j["interfaces"][1]["master"], serde_json::Value::Null);
    assert_eq!(j["reference"]["points"][2], "corner");
    assert_eq!(j["reduction"]["fmax"], 1500.0);
    assert_eq!(j["reduction"]["sturm_check"], false);
    assert!(!c.reduction().sturm_check());
    assert_eq!(j["output"]["store_full_modes"], true);
}

#[test]
fn unknown_keys_and_values_name_the_path_and_the_valid_ones() {
    let e = err("[reduction]\nmodez = 3\n");
    assert!(
        e.contains("<config>:2:1")
            && e.contains("`reduction.modez`")
            && e.contains("`modes`")
            && e.contains("`orthonormalize`"),
        "{e}"
    );
    let e = err("[reduction]\nmethod = \"cb\"\n");
    assert!(
        e.contains("`reduction.method`") && e.contains("`craig-bampton`") && e.contains("`guyan`"),
        "{e}"
    );
    let e = err("[reductio]\n");
    assert!(
        e.contains("`reductio`") && e.contains("`reduction`") && e.contains("`interfaces`"),
        "{e}"
    );
    let e = err("[interfaces.tip]\ncoupling = \"rbe4\"\n");
    assert!(
        e.contains("`interfaces.tip.coupling`") && e.contains("`rbe2`") && e.contains("`rbe3`"),
        "{e}"
    );
    let e = err("[interfaces.tip]\ncoupling = \"rbe2\"\nmaster = [1, 2]\n");
    assert!(
        e.contains("`interfaces.tip.master`") && e.contains("length 3"),
        "{e}"
    );
    let e = err("[interfaces.tip]\ncouplin = \"rbe2\"\n");
    assert!(
        e.contains("`couplin`") && e.contains("`coupling`") && e.contains("`master`"),
        "{e}"
    );
    let e = err("[material.default]\nE = -1\n");
    assert!(
        e.contains("`material.default`") && e.contains("Young"),
        "{e}"
    );
    let e = err("[material.default]\nYoung = 1\n");
    assert!(
        e.contains("`E`") && e.contains("`nu`") && e.contains("`rho`"),
        "{e}"
    );
    let e = err("[reference]\ncondition = \"pinned\"\n");
    assert!(e.contains("`free`") && e.contains("`three-point`"), "{e}");
    let e = err("[mesh]\nlength_unit = \"km\"\n");
    assert!(
        e.contains("`mesh.length_unit`") && e.contains("m, cm, mm, in"),
        "{e}"
    );
    let e = err("x = [\n");
    assert!(e.contains("<config>:1:"), "{e}");
}

#[test]
fn semantic_errors() {
    let e = err("[reference]\ncondition = \"clamped\"\n");
    assert!(
        e.contains("`reference.interface`") && e.contains("needs"),
        "{e}"
    );
    let e = err("[reference]\ncondition = \"clamped\"\ninterface = \"fixed\"\n");
    assert!(
        e.contains("'fixed' is not an interface") && e.contains("none"),
        "{e}"
    );
    let e = err("[reference]\ncondition = \"three-point\"\npoints = [\"a\", \"b\"]\n");
    assert!(e.contains("exactly 3"), "{e}");
    let e = err("[reference]\ninterface = \"x\"\n");
    assert!(e.contains("clamped\" only"), "{e}");
    let e =
        err("[reduction]\nmethod = \"guyan\"\nmodes = 4\n[interfaces.a]\ncoupling = \"rbe2\"\n");
    assert!(e.contains("guyan has no normal modes"), "{e}");
    let e = err("[reduction]\nmethod = \"craig-bampton\"\n");
    assert!(e.contains("needs at least one interface"), "{e}");
    let e = err("[reduction]\nfmax = -3.0\n");
    assert!(e.contains("fmax"), "{e}");
    let e = err("[damping]\nratio = 0.1\nratios = [0.1]\n");
    assert!(e.contains("exactly one of ratio, ratios, rayleigh"), "{e}");
    let e = err("[damping]\nratio = 1.5\n");
    assert!(e.contains("`damping.ratio`"), "{e}");
}

#[test]
fn mesh_checks_list_the_valid_groups_per_dimension() {
    let mesh = reduce_support::beam_hex20([1.0, 0.1, 0.05], [2, 2, 2], 0.0);
    let c = Config::from_str("[interfaces.tipp]\ncoupling = \"rbe2\"\n").unwrap();
    let e = c.check_mesh(&mesh).unwrap_err().to_string();
    assert!(
        e.contains("`interfaces.tipp`")
            && e.contains("surface groups: fixed, tip")
            && e.contains("point groups: C, D")
            && e.contains("curve groups: none"),
        "{e}"
    );
    let c = Config::from_str("[material.steel]\nE = 1e9\n").unwrap();
    let e = c.check_mesh(&mesh).unwrap_err().to_string();
    assert!(
        e.contains("`material.steel`") && e.contains("volume groups: beam"),
        "{e}"
    );
    let c = Config::from_str("[interfaces.tip]\ncoupling = \"rbe3\"\n[interfaces.fixed]\ncoupling = \"rbe3\"\n[reference]\ncondition = \"three-point\"\npoints = [\"fixed\", \"tip\", \"E\"]\n").unwrap();
    let e = c.check_mesh(&mesh).unwrap_err().to_string();
    assert!(
        e.contains("'E'") && e.contains("tip, fixed") && e.contains("point groups: C, D"),
        "{e}"
    );
    let c = Config::from_str("[interfaces.tip]\ncoupling = \"rbe3\"\n[interfaces.fixed]\ncoupling = \"rbe3\"\n[reference]\ncondition = \"three-point\"\npoints = [\"fixed\", \"tip\", \"C\"]\n").unwrap();
    c.check_mesh(&mesh).unwrap();
}

#[test]
fn command_line_overrides() {
    let mut c = Config::from_str("[interfaces.tip]\ncoupling = \"rbe2\"\nmaster = [1, 0, 0]\n[reduction]\nmodes = 20\nfmax = 900\n").unwrap();
    c.apply(Overrides {
        interfaces: vec![
            InterfaceSpec {
                name: "tip".into(),
                coupling: Coupling::Rbe3,
                master: None,
            },
            InterfaceSpec {
                name: "fixed".into(),
                coupling: Coupling::Rbe2,
                master: None,
            },
        ],
        reference: Some(Reference::Clamped {
            interface: "fixed".into(),
        }),
        method: Some(Method::CraigBampton),
        modes: Some(8),
        materials: vec![(
            "default".into(),
            Material {
                density: 1000.0,
                ..Material::STEEL
            },
        )],
        length_unit: Some(LengthUnit::Millimetre),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(
        c.interfaces[0],
        InterfaceSpec {
            name: "tip".into(),
            coupling: Coupling::Rbe3,
            master: Some([1.0, 0.0, 0.0])
        }
    );
    assert_eq!(c.interfaces[1].name, "fixed");
    assert_eq!((c.modes, c.fmax), (Some(8), None));
    assert_eq!(c.method, Method::CraigBampton);
    assert_eq!(c.materials.default.density, 1000.0);
    assert_eq!(c.reduction().interfaces[0].master, Some([0.001, 0.0, 0.0]));
    // Guyan from the command line drops the file's mode count.
    c.apply(Overrides {
        method: Some(Method::Guyan),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(c.reduction().mode_count(), 0);
    // Overrides are validated like the file.
    let e = c
        .apply(Overrides {
            reference: Some(Reference::Clamped {
                interface: "nope".into(),
            }),
            ..Default::default()
        })
        .unwrap_err();
    assert!(
        matches!(e, ConfigError::Invalid { .. }) && e.to_string().contains("command line"),
        "{e}"
    );
}

#[test]
fn load_and_find_beside_the_mesh() {
    let dir = std::env::temp_dir().join(format!("ffr-config-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = dir.join("part.msh");
    assert_eq!(Config::find_beside(&mesh), None);
    std::fs::write(dir.join("ffr.toml"), "[reduction]\nmodes = 5\nmodez = 1\n").unwrap();
    assert_eq!(Config::find_beside(&mesh), Some(dir.join("ffr.toml")));
    let e = Config::load(dir.join("ffr.toml")).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}:3:1", dir.join("ffr.toml").display())),
        "{e}"
    );
    std::fs::write(dir.join("ffr.toml"), "[reduction]\nmodes = 5\n").unwrap();
    let c = Config::load(dir.join("ffr.toml")).unwrap();
    assert_eq!(
        (c.modes, c.source.clone()),
        (Some(5), Some(dir.join("ffr.toml")))
    );
    let e = Config::load(dir.join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cannot read") && e.contains("missing.toml"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
