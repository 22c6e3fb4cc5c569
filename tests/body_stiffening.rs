//! The geometric stiffening of format 3: `stiffening/<case>` tensors (m × m)
//! and the ordered case list of the header document. An exact round trip of
//! a hand-made stiffening; every inconsistent file refused with its own
//! message (the tests update the content digests, `body_edit::redigest`, so
//! that the check under test is the one that fires); bodies that would not
//! load are not written; files of formats 1 and 2 load without stiffening.
//!
//! `tests/data/body_v2_tet10.ffrb` (141 kB) was written by the format-2
//! build (before stiffening), with the configuration beside it:
//!
//! ```text
//! ffr-reduce tests/data/tet10_41a.msh --config tests/data/body_v2_tet10.toml -o tests/data/body_v2_tet10.ffrb
//! ```

mod body_common;
mod body_edit;
mod common;

use body_edit::{
    assert_written_again, corrupt_msg, file_range, get_f64, load, redigest, reduce_with_cli,
    rewrite, sample_body, set_f64, split,
};
use faer::Mat;
use ffr_reduce::body::{
    Body, BodyError, FileInfo, HashAlgorithm, Integrity, LoadCase, LoadOptions, Stiffening,
    StiffeningCase,
};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Mode count of `sample_body`.
const M: usize = 5;

/// A symmetric m × m matrix for case `k`: entries depend on `i + j` and
/// `i j` only, scaled over several decades, with a −0.0 on the diagonal of
/// every third case (kept bit for bit).
fn case_matrix(k: usize, m: usize) -> Mat<f64> {
    Mat::from_fn(m, m, |i, j| {
        if k % 3 == 0 && i == j && i == 1 {
            return -0.0;
        }
        let x = ((k * 31 + i * j) as f64 * 0.731 + (i + j) as f64).sin();
        x * 10f64.powi(k as i32 % 7 - 3)
    })
}

fn stiffening(cases: Vec<LoadCase>) -> Stiffening {
    Stiffening {
        cases: cases
            .into_iter()
            .enumerate()
            .map(|(k, load)| StiffeningCase {
                load,
                matrix: case_matrix(k, M),
            })
            .collect(),
    }
}

/// The sample body (interfaces `root`, `tip`) with all 24 load cases.
fn stiff_body(full: bool) -> Body {
    let mut b = sample_body(full);
    b.stiffening = Some(stiffening(LoadCase::all(["root", "tip"])));
    b
}

/// The header document of a file.
fn doc(bytes: &[u8]) -> Value {
    let (head, _) = split(bytes);
    serde_json::from_str(head["__metadata__"]["ffrb"].as_str().unwrap()).unwrap()
}

/// The file with an edited header document and renamed tensors (old, new),
/// digests updated.
fn edit(bytes: &[u8], f: impl FnOnce(&mut Value), renames: &[(&str, &str)]) -> Vec<u8> {
    redigest(&rewrite(bytes, |h| {
        let md = h["__metadata__"].as_object_mut().unwrap();
        let mut d: Value = serde_json::from_str(md["ffrb"].as_str().unwrap()).unwrap();
        f(&mut d);
        md.insert("ffrb".into(), d.to_string().into());
        for (old, new) in renames {
            let v = h.remove(*old).unwrap_or_else(|| panic!("no tensor {old}"));
            h.insert(new.to_string(), v);
        }
    }))
}

/// Replaces case name `old` by `new` in the header's list.
fn rename_case(d: &mut Value, old: &str, new: &str) {
    let list = d["stiffening"].as_array_mut().unwrap();
    let at = list.iter().position(|v| v == old).unwrap();
    list[at] = new.into();
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn round_trip_is_exact_bit_for_bit() {
    for full in [false, true] {
        let b = stiff_body(full);
        let bytes = b.to_bytes().unwrap();
        let (back, info) = load(&bytes).unwrap();
        assert_eq!(
            info,
            FileInfo {
                format_version: 3,
                integrity: Integrity::Verified(HashAlgorithm::Blake3)
            }
        );
        assert_eq!(back, b);
        let (s, t) = (b.stiffening.unwrap(), back.stiffening.unwrap());
        assert_eq!(t.len(), 24);
        for (a, c) in s.cases.iter().zip(&t.cases) {
            assert_eq!(a.load, c.load);
            for i in 0..M {
                for j in 0..M {
                    assert_eq!(a.matrix[(i, j)].to_bits(), c.matrix[(i, j)].to_bits());
                }
            }
        }
        assert_eq!(t.cases[0].matrix[(1, 1)].to_bits(), (-0.0f64).to_bits());
        // deterministic, and reading and writing again changes nothing
        assert_eq!(stiff_body(full).to_bytes().unwrap(), bytes);
        assert_eq!(back_bytes(&bytes), bytes);
    }
}

fn back_bytes(bytes: &[u8]) -> Vec<u8> {
    load(bytes).unwrap().0.to_bytes().unwrap()
}

#[test]
fn layout_names_the_cases_in_order_and_digests_them() {
    let b = stiff_body(false);
    let bytes = b.to_bytes().unwrap();
    let names: Vec<String> = LoadCase::all(["root", "tip"])
        .iter()
        .map(LoadCase::name)
        .collect();
    assert_eq!(names[0], "acceleration_x");
    assert_eq!(names[23], "interfaces/tip/moment_z");
    assert_eq!(doc(&bytes)["stiffening"], serde_json::json!(names));
    // the stock safetensors reader: F64 [m, m], row-major
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    let md = meta.metadata().as_ref().unwrap();
    assert_eq!(md["format_version"], "3");
    let digests: serde_json::Map<String, Value> =
        serde_json::from_str(&md["tensor_digests"]).unwrap();
    let stored: Vec<&str> = st
        .names()
        .into_iter()
        .filter(|n| n.starts_with("stiffening/"))
        .collect();
    assert_eq!(stored.len(), 24);
    for (k, name) in names.iter().enumerate() {
        let full = format!("stiffening/{name}");
        let t = st.tensor(&full).unwrap();
        assert_eq!(t.dtype(), safetensors::Dtype::F64);
        assert_eq!(t.shape(), &[M, M]);
        let a = case_matrix(k, M);
        let (i, j) = (1, 3);
        let at = 8 * (i * M + j);
        let v = f64::from_le_bytes(t.data()[at..at + 8].try_into().unwrap());
        assert_eq!(v.to_bits(), a[(i, j)].to_bits());
        assert_eq!(
            digests[&full],
            blake3::hash(t.data()).to_hex().as_str(),
            "{full}"
        );
    }
    // a changed byte of a stiffening tensor: the digests refuse it first
    let r = file_range(&bytes, "stiffening/omega_xz");
    let mut bad = bytes.clone();
    bad[r.start + 5] ^= 0x20;
    match load(&bad) {
        Err(BodyError::DigestMismatch { name, .. }) => assert_eq!(name, "stiffening/omega_xz"),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn any_order_and_subset_of_cases_round_trips() {
    let mut b = sample_body(false);
    let mut cases = LoadCase::all(["tip"]);
    cases.reverse();
    cases.truncate(9);
    b.stiffening = Some(stiffening(cases.clone()));
    let back = load(&b.to_bytes().unwrap()).unwrap().0;
    let got: Vec<LoadCase> = back
        .stiffening
        .unwrap()
        .cases
        .into_iter()
        .map(|c| c.load)
        .collect();
    assert_eq!(got, cases);
    // none stored: null in the header, no tensor, None again
    let plain = sample_body(false).to_bytes().unwrap();
    assert_eq!(doc(&plain)["stiffening"], Value::Null);
    assert!(!split(&plain).0.keys().any(|k| k.starts_with("stiffening/")));
    assert_eq!(load(&plain).unwrap().0.stiffening, None);
    // an empty list is not "none"
    let mut e = sample_body(false);
    e.stiffening = Some(Stiffening::default());
    let back = load(&e.to_bytes().unwrap()).unwrap().0;
    assert_eq!(back.stiffening, Some(Stiffening::default()));
}

#[test]
fn inconsistent_stiffening_is_refused_naming_file_tensor_and_expectation() {
    let bytes = stiff_body(false).to_bytes().unwrap();
    let keep = |_: &mut Value| {};
    let cases: Vec<(&str, Vec<u8>, String)> = vec![
        (
            "missing tensor",
            edit(&bytes, keep, &[("stiffening/omega_xy", "zz/other")]),
            "tensor 'stiffening/omega_xy' is missing (the header lists stiffening case 'omega_xy')"
                .into(),
        ),
        (
            "unlisted tensor",
            edit(
                &bytes,
                |d| {
                    let l = d["stiffening"].as_array_mut().unwrap();
                    l.retain(|v| v != "angular_acceleration_y");
                },
                &[],
            ),
            "tensor 'stiffening/angular_acceleration_y' is not one of the header's stiffening cases"
                .into(),
        ),
        (
            "tensors but no list",
            edit(&bytes, |d| d["stiffening"] = Value::Null, &[]),
            "tensor 'stiffening/acceleration_x' is in the file, but the header lists no \
             stiffening cases (stiffening: null)"
                .into(),
        ),
        (
            "wrong shape",
            redigest(&rewrite(&bytes, |h| {
                h["stiffening/acceleration_y"]["shape"] = serde_json::json!([1, M * M])
            })),
            "tensor 'stiffening/acceleration_y' has shape [1, 25], expected [5, 5] \
             (mode_count 5 in the header)"
                .into(),
        ),
        (
            "NaN",
            set_f64(&bytes, "stiffening/interfaces/tip/moment_z", 7, f64::NAN),
            "tensor 'stiffening/interfaces/tip/moment_z' holds a non-finite value (NaN) at flat \
             index 7"
                .into(),
        ),
        (
            "unknown case name",
            edit(
                &bytes,
                |d| rename_case(d, "omega_yz", "omega_zy"),
                &[("stiffening/omega_yz", "stiffening/omega_zy")],
            ),
            "the header's stiffening case 'omega_zy' is not a load case name (expected \
             acceleration_x|y|z"
                .into(),
        ),
        (
            "interface not in the file",
            edit(
                &bytes,
                |d| rename_case(d, "interfaces/tip/force_y", "interfaces/hub/force_y"),
                &[(
                    "stiffening/interfaces/tip/force_y",
                    "stiffening/interfaces/hub/force_y",
                )],
            ),
            "stiffening/interfaces/hub/force_y is a load case of interface 'hub', which the body \
             does not have (interfaces: root, tip)"
                .into(),
        ),
        (
            "listed twice",
            edit(
                &bytes,
                |d| d["stiffening"].as_array_mut().unwrap().push("omega_xx".into()),
                &[],
            ),
            "the header lists stiffening case 'omega_xx' twice".into(),
        ),
        (
            "not a string",
            edit(
                &bytes,
                |d| d["stiffening"].as_array_mut().unwrap()[2] = 3.into(),
                &[],
            ),
            "stiffening case 3 of the header is not a string".into(),
        ),
        (
            "no list at all",
            edit(
                &bytes,
                |d| {
                    d.as_object_mut().unwrap().remove("stiffening");
                },
                &[],
            ),
            "header has no 'stiffening' (null or a list of load cases)".into(),
        ),
    ];
    for (what, b, words) in cases {
        assert_ne!(b, bytes, "{what}");
        let msg = corrupt_msg(&b);
        assert!(msg.contains(&words), "{what}: {msg}");
    }
}

#[test]
fn asymmetric_stiffening_is_refused_within_the_tolerance_of_k_ff() {
    let bytes = stiff_body(false).to_bytes().unwrap();
    let name = "stiffening/omega_yz";
    let scale = (0..M * M)
        .map(|i| get_f64(&bytes, name, i).abs())
        .fold(0.0, f64::max);
    let (i, j) = (1, 3);
    let a_ij = get_f64(&bytes, name, i * M + j);
    let tiny = set_f64(&bytes, name, i * M + j, a_ij + 16.0 * f64::EPSILON * scale);
    load(&tiny).unwrap_or_else(|e| panic!("{e}"));
    let msg = corrupt_msg(&set_f64(&bytes, name, i * M + j, a_ij + 1e-9 * scale));
    assert!(
        msg.contains(&format!(
            "{name} is not symmetric: |K_G[1,3] − K_G[3,1]| = "
        )) && msg.contains("·max|K_G| = "),
        "{msg}"
    );
}

#[test]
fn bodies_with_bad_stiffening_are_not_written() {
    let bad = |f: &dyn Fn(&mut Stiffening)| {
        let mut b = stiff_body(false);
        f(b.stiffening.as_mut().unwrap());
        b.to_bytes().unwrap_err().to_string()
    };
    let cases: Vec<(String, &str)> = vec![
        (
            bad(&|s| s.cases[4].matrix[(0, 2)] += 1.0),
            "the body file would not load: stiffening/angular_acceleration_y is not symmetric",
        ),
        (
            bad(&|s| s.cases[1].matrix = Mat::zeros(M, M + 1)),
            "the body file would not load: stiffening/acceleration_y is 5 × 6, expected 5 × 5",
        ),
        (
            bad(&|s| {
                s.cases[12].load = LoadCase::Interface {
                    interface: "hub".into(),
                    dof: 0,
                }
            }),
            "stiffening/interfaces/hub/force_x is a load case of interface 'hub', which the body \
             does not have (interfaces: root, tip)",
        ),
        (
            bad(&|s| s.cases[0].load = LoadCase::Acceleration { axis: 5 }),
            "stiffening case 1 (Acceleration { axis: 5 }) is not a valid load case",
        ),
        (
            bad(&|s| s.cases[7].load = LoadCase::Centrifugal { i: 2, j: 1 }),
            "stiffening case 8 (Centrifugal { i: 2, j: 1 }) is not a valid load case",
        ),
        (
            bad(&|s| s.cases[3].load = s.cases[2].load.clone()),
            "stiffening/acceleration_z is listed twice",
        ),
        (
            bad(&|s| s.cases[2].matrix[(4, 4)] = f64::INFINITY),
            "tensor 'stiffening/acceleration_z' holds a non-finite value (inf) at flat index 24",
        ),
    ];
    for (msg, words) in cases {
        assert!(msg.contains(words), "{words}: {msg}");
    }
}

#[test]
fn stiffening_tensors_of_an_older_format_are_ignored() {
    // a file that says format 2 is read as format 2: no stiffening
    let bytes = stiff_body(false).to_bytes().unwrap();
    let v2 = rewrite(&bytes, |h| {
        h["__metadata__"]["format_version"] = "2".into();
    });
    // the version alone changed: the header document's copy disagrees
    let msg = corrupt_msg(&v2);
    assert!(
        msg.contains(
            "__metadata__.format_version is 2, but the header document's format_version is 3"
        ),
        "{msg}"
    );
    let v2 = edit(&v2, |d| d["format_version"] = 2.into(), &[]);
    let (b, info) = load(&v2).unwrap();
    assert_eq!(info.format_version, 2);
    assert_eq!(b.stiffening, None);
    assert_eq!(b, sample_body(false));
}

#[test]
fn format_1_and_2_fixtures_load_without_stiffening() {
    let (v1, info) =
        Body::load_with(&fixture("body_v1_beam_tet10.ffrb"), LoadOptions::default()).unwrap();
    assert_eq!(info.format_version, 1);
    assert_eq!(v1.stiffening, None);
    let path = fixture("body_v2_tet10.ffrb");
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() < 300_000, "{} bytes", bytes.len());
    let md = split(&bytes).0["__metadata__"].clone();
    assert_eq!(md["format_version"], "2");
    assert!(doc(&bytes).get("stiffening").is_none());
    let (v2, info) = Body::load_with(&path, LoadOptions::default()).unwrap();
    assert_eq!(
        info,
        FileInfo {
            format_version: 2,
            integrity: Integrity::Verified(HashAlgorithm::Blake3)
        }
    );
    assert_eq!(v2.stiffening, None);
    assert_eq!(v2.mode_count(), 12);
    let names: Vec<&str> = v2.interfaces.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["fixed", "tip"]);
    assert_eq!(v2.full_modes.as_ref().unwrap().node_count(), 325);
    // its digests are checked: a changed byte of K_ff is refused
    let r = file_range(&bytes, "invariants/K_ff");
    let mut bad = bytes.clone();
    bad[r.start + 17] ^= 1;
    match load(&bad) {
        Err(BodyError::DigestMismatch { name, .. }) => assert_eq!(name, "invariants/K_ff"),
        other => panic!("{:?}", other.map(|_| ())),
    }
    // written by this build it is a format-3 file of the same body
    let again = v2.to_bytes().unwrap();
    assert_eq!(doc(&again)["stiffening"], Value::Null);
    let (back, info) = load(&again).unwrap();
    assert_eq!(info.format_version, 3);
    assert_eq!(back, v2);
}

#[test]
fn the_v2_fixture_has_the_numerics_of_this_build() {
    let (now, bytes) = reduce_with_cli(
        "body-stiffening",
        "tests/data/tet10_41a.msh",
        "tests/data/body_v2_tet10.toml",
        &[],
    );
    let then = Body::load(&fixture("body_v2_tet10.ffrb")).unwrap();
    assert_written_again(&then, &now, &bytes);
}
