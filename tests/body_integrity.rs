//! Body files that prove their integrity: every changed byte is refused
//! naming the tensor (content digests), and files whose digests match but
//! whose content is wrong are refused by the semantic checks (the tests
//! update the digests themselves, `body_edit::redigest`, so that the check
//! under test is the one that fires). Format-version-1 files still load.
//!
//! `tests/data/body_v1_beam_tet10.ffrb` (14.7 kB) was written by the
//! format-version-1 build (`ffr-reduce` before content digests):
//!
//! ```text
//! ffr-reduce meshes/beam_tet10.msh --config meshes/beam_tet10.toml -n 4 -o tests/data/body_v1_beam_tet10.ffrb
//! ```

mod body_common;
mod body_edit;
mod common;

use body_edit::{
    assert_written_again, corrupt_msg, file_range, get_f64, load, load_err, redigest,
    redigest_with, reduce_with_cli, rewrite, sample_body, set_f64, set_f64s, split,
};
use ffr_reduce::body::{Body, BodyError, FileInfo, HashAlgorithm, Integrity, LoadOptions};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn v1_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/body_v1_beam_tet10.ffrb")
}

#[test]
fn a_changed_byte_in_any_tensor_is_refused_naming_it() {
    let bytes = sample_body(true).to_bytes().unwrap();
    let (b, info) = load(&bytes).unwrap();
    assert_eq!(b, sample_body(true));
    assert_eq!(
        info,
        FileInfo {
            format_version: 3,
            integrity: Integrity::Verified(HashAlgorithm::Blake3)
        }
    );
    let (head, _) = split(&bytes);
    let names: Vec<String> = head
        .keys()
        .filter(|k| *k != "__metadata__")
        .cloned()
        .collect();
    assert!(names.len() >= 19, "{names:?}");
    for name in &names {
        let r = file_range(&bytes, name);
        for at in [r.start, r.start + r.len() / 2, r.end - 1] {
            for bit in [0, 7] {
                let mut b = bytes.clone();
                b[at] ^= 1 << bit;
                let e = load_err(&b);
                let msg = e.to_string();
                match &e {
                    BodyError::DigestMismatch {
                        path,
                        name: n,
                        algorithm,
                        stored,
                        computed,
                    } => {
                        assert_eq!(path, Path::new("bad.ffrb"));
                        assert_eq!(n, name, "{msg}");
                        assert_eq!(*algorithm, "blake3");
                        assert_ne!(stored, computed);
                    }
                    _ => panic!("byte {at} of {name}: {msg}"),
                }
                assert!(
                    msg.starts_with("bad.ffrb is a corrupt body file: ")
                        && msg.contains(&format!("tensor '{name}' do not match its blake3 digest")),
                    "{msg}"
                );
            }
        }
        // without the check the hashing is skipped: the changed file loads
        let mut b = bytes.clone();
        b[r.start] ^= 1;
        let opts = LoadOptions {
            verify_digests: false,
        };
        let (_, info) = Body::from_bytes_with(&b, Path::new("x.ffrb"), opts)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(info.integrity, Integrity::NotChecked(HashAlgorithm::Blake3));
    }
}

/// Every single-bit change anywhere in a small file (length field, header,
/// digests, padding, data) is refused.
#[test]
fn every_bit_flip_of_a_small_file_is_refused() {
    let bytes = sample_body(false).to_bytes().unwrap();
    assert!(bytes.len() < 20_000, "{} bytes", bytes.len());
    for at in 0..bytes.len() {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[at] ^= 1 << bit;
            assert!(load(&b).is_err(), "flip of bit {bit} of byte {at} accepted");
        }
    }
}

#[test]
fn a_changed_header_document_is_refused() {
    let bytes = sample_body(false).to_bytes().unwrap();
    let edited = rewrite(&bytes, |h| {
        let md = h["__metadata__"].as_object_mut().unwrap();
        let doc = md["ffrb"]
            .as_str()
            .unwrap()
            .replacen("\"alpha\":0.5", "\"alpha\":0.6", 1);
        md.insert("ffrb".into(), Value::String(doc));
    });
    assert_ne!(edited, bytes);
    match load_err(&edited) {
        BodyError::DigestMismatch { name, .. } => assert_eq!(name, "__metadata__.ffrb"),
        e => panic!("{e}"),
    }
    let msg = load_err(&edited).to_string();
    assert!(
        msg.contains("the header document __metadata__.ffrb do not match its blake3 digest"),
        "{msg}"
    );
    // with its digest updated it loads, with the new damping
    let (b, _) = load(&redigest(&edited)).unwrap();
    assert_eq!(b.metadata.damping.to_json()["alpha"], 0.6);
}

fn edit_meta(bytes: &[u8], f: impl FnOnce(&mut serde_json::Map<String, Value>)) -> Vec<u8> {
    rewrite(bytes, |h| f(h["__metadata__"].as_object_mut().unwrap()))
}

fn edit_digests(bytes: &[u8], f: impl FnOnce(&mut serde_json::Map<String, Value>)) -> Vec<u8> {
    edit_meta(bytes, |md| {
        let mut t: serde_json::Map<String, Value> =
            serde_json::from_str(md["tensor_digests"].as_str().unwrap()).unwrap();
        f(&mut t);
        md.insert("tensor_digests".into(), Value::Object(t).to_string().into());
    })
}

#[test]
fn digest_entries_must_be_complete_and_well_formed() {
    let bytes = sample_body(false).to_bytes().unwrap();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            edit_digests(&bytes, |t| {
                t.remove("invariants/K_ff");
            }),
            "tensor 'invariants/K_ff' has no digest in __metadata__.tensor_digests",
        ),
        (
            edit_digests(&bytes, |t| {
                t.insert("invariants/extra".into(), "0".repeat(64).into());
            }),
            "has a digest of tensor 'invariants/extra', which is not in the file",
        ),
        (
            edit_digests(&bytes, |t| {
                t.insert("invariants/mass".into(), "abc".into());
            }),
            "the digest of tensor 'invariants/mass' is not 64 lowercase hex digits: 'abc'",
        ),
        (
            edit_digests(&bytes, |t| {
                let d = t["invariants/mass"].as_str().unwrap().to_uppercase();
                t.insert("invariants/mass".into(), d.into());
            }),
            "the digest of tensor 'invariants/mass' is not 64 lowercase hex digits",
        ),
        (
            edit_meta(&bytes, |md| {
                md.insert("hash".into(), "md5".into());
            }),
            "unknown hash algorithm 'md5' (known: blake3, sha256)",
        ),
        (
            edit_meta(&bytes, |md| {
                md.remove("hash");
            }),
            "format version 3 needs __metadata__.hash",
        ),
        (
            edit_meta(&bytes, |md| {
                md.remove("ffrb_digest");
            }),
            "format version 3 needs __metadata__.ffrb_digest",
        ),
        (
            edit_meta(&bytes, |md| {
                md.insert("tensor_digests".into(), "[1, 2]".into());
            }),
            "__metadata__.tensor_digests is not a JSON object",
        ),
        (
            edit_meta(&bytes, |md| {
                md.insert("format_version".into(), "1".into());
            }),
            "format_version 1 files carry no content digests, but this one has __metadata__.hash",
        ),
    ];
    for (b, words) in cases {
        let msg = corrupt_msg(&b);
        assert!(msg.contains(words), "{words}: {msg}");
    }
}

#[test]
fn unknown_tensors_need_a_digest_and_are_then_ignored() {
    let bytes = sample_body(false).to_bytes().unwrap();
    let (mut head, data) = split(&bytes);
    let end = data.len();
    head.insert(
        "zz/extra".into(),
        serde_json::json!({"dtype": "F64", "shape": [2], "data_offsets": [end, end + 16]}),
    );
    let mut data = data.to_vec();
    data.extend_from_slice(&[0u8; 16]);
    let extra = body_edit::join(&head, &data);
    let msg = corrupt_msg(&extra);
    assert!(msg.contains("tensor 'zz/extra' has no digest"), "{msg}");
    let (b, _) = load(&redigest(&extra)).unwrap();
    assert_eq!(b, sample_body(false));
}

#[test]
fn sha256_files_are_read_too() {
    let bytes = sample_body(true).to_bytes().unwrap();
    let sha = redigest_with(&bytes, "sha256");
    let (b, info) = load(&sha).unwrap();
    assert_eq!(b, sample_body(true));
    assert_eq!(info.integrity, Integrity::Verified(HashAlgorithm::Sha256));
    let r = file_range(&sha, "modes/positions");
    let mut bad = sha.clone();
    bad[r.start + 3] ^= 0x10;
    let msg = load_err(&bad).to_string();
    assert!(
        msg.contains("tensor 'modes/positions' do not match its sha256 digest"),
        "{msg}"
    );
    // the library's digests are those of the blake3 crate itself
    assert_eq!(redigest(&bytes), bytes);
}

#[test]
fn shapes_must_follow_the_header_counts() {
    let bytes = sample_body(true).to_bytes().unwrap();
    let fewer_modes = redigest(&edit_meta(&bytes, |md| {
        let mut doc: Value = serde_json::from_str(md["ffrb"].as_str().unwrap()).unwrap();
        doc["mode_count"] = 4.into();
        doc["modes"].as_array_mut().unwrap().pop();
        md.insert("ffrb".into(), doc.to_string().into());
    }));
    let msg = corrupt_msg(&fewer_modes);
    assert!(
        msg.contains("tensor 'invariants/I_kl' has shape [3, 3, 5], expected [3, 3, 4] (mode_count 4, node_count 63 in the header)"),
        "{msg}"
    );
    let more_nodes = redigest(&edit_meta(&bytes, |md| {
        let mut doc: Value = serde_json::from_str(md["ffrb"].as_str().unwrap()).unwrap();
        doc["full_modes"]["node_count"] = 64.into();
        md.insert("ffrb".into(), doc.to_string().into());
    }));
    let msg = corrupt_msg(&more_nodes);
    assert!(
        msg.contains("tensor 'modes/node_tags' has shape [63], expected [64]"),
        "{msg}"
    );
    let reshaped = redigest(&rewrite(&bytes, |h| {
        h["invariants/S_bar"]["shape"] = serde_json::json!([5, 3]);
    }));
    let msg = corrupt_msg(&reshaped);
    assert!(
        msg.contains("tensor 'invariants/S_bar' has shape [5, 3], expected [3, 5]"),
        "{msg}"
    );
}

#[test]
fn non_finite_values_are_refused() {
    let bytes = sample_body(true).to_bytes().unwrap();
    for (name, index, value, shown) in [
        ("invariants/K_ff", 7, f64::NAN, "NaN"),
        ("invariants/S_kl", 100, f64::INFINITY, "inf"),
        ("modes/full", 200, f64::NEG_INFINITY, "-inf"),
        ("interfaces/tip/rotation", 4, f64::NAN, "NaN"),
    ] {
        let msg = corrupt_msg(&set_f64(&bytes, name, index, value));
        assert!(
            msg.contains(&format!(
                "tensor '{name}' holds a non-finite value ({shown}) at flat index {index}"
            )),
            "{msg}"
        );
    }
}

#[test]
fn asymmetric_matrices_are_refused() {
    let bytes = sample_body(false).to_bytes().unwrap();
    let m = 5;
    for (name, symbol) in [
        ("invariants/K_ff", "K_ff"),
        ("invariants/m_ff", "m_ff"),
        ("invariants/D_ff", "D_ff"),
    ] {
        let scale = (0..m * m)
            .map(|i| get_f64(&bytes, name, i).abs())
            .fold(0.0, f64::max);
        let (i, j) = (1, 3);
        let a_ij = get_f64(&bytes, name, i * m + j);
        // 16 ulps of the largest entry: still symmetric (exactly what a
        // rounding-level asymmetry of another writer would be)
        let tiny = set_f64(&bytes, name, i * m + j, a_ij + 16.0 * f64::EPSILON * scale);
        load(&tiny).unwrap_or_else(|e| panic!("{name}: {e}"));
        let bad = set_f64(&bytes, name, i * m + j, a_ij + 1e-9 * scale);
        let msg = corrupt_msg(&bad);
        assert!(
            msg.contains(&format!(
                "{name} is not symmetric: |{symbol}[1,3] − {symbol}[3,1]| = "
            )) && msg.contains(&format!("·max|{symbol}| = ")),
            "{msg}"
        );
    }
    // S̄_lk = S̄_klᵀ: S_kl[0,2,1,4] against S_kl[2,0,4,1]
    let at = ((2 * m) + 1) * m + 4;
    let v = get_f64(&bytes, "invariants/S_kl", at);
    let msg = corrupt_msg(&set_f64(&bytes, "invariants/S_kl", at, v + 1.0));
    assert!(
        msg.contains(
            "invariants/S_kl is not symmetric (S̄_lk = S̄_klᵀ): |S_kl[0,2,1,4] − S_kl[2,0,4,1]|"
        ),
        "{msg}"
    );
    let v = get_f64(&bytes, "invariants/second_moment", 1);
    let msg = corrupt_msg(&set_f64(&bytes, "invariants/second_moment", 1, v + 1.0));
    assert!(
        msg.contains("invariants/second_moment is not symmetric: |I[0,1] − I[1,0]|"),
        "{msg}"
    );
}

#[test]
fn mass_and_inertia_must_be_physical() {
    let bytes = sample_body(false).to_bytes().unwrap();
    for mass in [0.0, -2.0] {
        let msg = corrupt_msg(&set_f64(&bytes, "invariants/mass", 0, mass));
        assert!(
            msg.contains(&format!("invariants/mass is {mass} kg, not positive")),
            "{msg}"
        );
    }
    // I_xx → −(I_yy + I_zz): J_yy = I'_xx + I'_zz < 0 (I symmetric still)
    let (iyy, izz) = (
        get_f64(&bytes, "invariants/second_moment", 4),
        get_f64(&bytes, "invariants/second_moment", 8),
    );
    let bad = set_f64s(
        &bytes,
        &[("invariants/second_moment", 0, -2.0 * (iyy + izz))],
    );
    let msg = corrupt_msg(&bad);
    assert!(
        msg.contains(
            "the inertia tensor about the centre of mass (from invariants/mass, \
             invariants/first_moment and invariants/second_moment) is not positive definite: eigenvalues ["
        ),
        "{msg}"
    );
    // a far-off centre of mass with the same second moments: I' = I − m c cᵀ
    // loses its positive definiteness too
    let mass = get_f64(&bytes, "invariants/mass", 0);
    let far = set_f64(&bytes, "invariants/first_moment", 0, mass * 10.0);
    assert!(corrupt_msg(&far).contains("is not positive definite"));
}

#[test]
fn bodies_that_would_not_load_are_not_written() {
    let mut b = sample_body(false);
    b.invariants.k_ff[(0, 2)] += 1.0;
    let e = b.to_bytes().unwrap_err().to_string();
    assert!(
        e.contains("the body file would not load: invariants/K_ff is not symmetric"),
        "{e}"
    );
    let mut b = sample_body(true);
    b.full_modes.as_mut().unwrap().modes[(3, 1)] = f64::NAN;
    let e = b.to_bytes().unwrap_err().to_string();
    assert!(
        e.contains("tensor 'modes/full' holds a non-finite value (NaN) at flat index"),
        "{e}"
    );
}

#[test]
fn bytes_do_not_depend_on_the_thread_count() {
    let b = sample_body(true);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| b.to_bytes().unwrap())
    };
    assert_eq!(on(1), on(2));
}

#[test]
fn format_version_1_files_still_load() {
    let path = v1_fixture();
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() < 200_000);
    let md = split(&bytes).0["__metadata__"].clone();
    assert_eq!(md["format_version"], "1");
    assert!(md.get("tensor_digests").is_none() && md.get("hash").is_none());
    let (v1, info) = Body::load_with(&path, LoadOptions::default()).unwrap();
    assert_eq!(
        info,
        FileInfo {
            format_version: 1,
            integrity: Integrity::Absent
        }
    );
    assert_eq!(v1.mode_count(), 10);
    assert_eq!(v1.stiffening, None);
    // the same input through this build: a current-version file of the
    // same body, with the numerics unchanged
    let (v3, v3_bytes) = reduce_with_cli(
        "body-integrity",
        "meshes/beam_tet10.msh",
        "meshes/beam_tet10.toml",
        &["-n", "4"],
    );
    let (_, info3) = load(&v3_bytes).unwrap();
    assert_eq!(info3.integrity, Integrity::Verified(HashAlgorithm::Blake3));
    assert_written_again(&v1, &v3, &v3_bytes);
    // a version-1 file has no digests, but its content is still checked
    let r = file_range(&bytes, "invariants/K_ff");
    let mut bad = bytes.clone();
    bad[r.start + 8 * 11..r.start + 8 * 12].copy_from_slice(&f64::NAN.to_le_bytes());
    let msg = corrupt_msg(&bad);
    assert!(
        msg.contains("tensor 'invariants/K_ff' holds a non-finite value (NaN) at flat index 11"),
        "{msg}"
    );
}
