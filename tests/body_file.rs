//! The body file: exact round trip, deterministic bytes, and clear errors
//! (never a panic) for files that are not body files, are truncated, have a
//! wrong tensor shape or dtype, or come from a newer format version.

mod body_common;
mod body_edit;
mod common;

use body_edit::{redigest, rewrite, sample_body as body, sample_mesh as mesh};
use ffr_reduce::body::{Body, BodyError};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ffr-body-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn load_err(bytes: &[u8]) -> BodyError {
    match Body::from_bytes(bytes, Path::new("bad.ffrb")) {
        Ok(_) => panic!("a bad file was accepted"),
        Err(e) => e,
    }
}

#[test]
fn round_trip_is_exact_and_bytes_are_deterministic() {
    for full in [false, true] {
        let b = body(full);
        let bytes = b.to_bytes().unwrap();
        assert_eq!(Body::from_bytes(&bytes, Path::new("x.ffrb")).unwrap(), b);
        let path = tmp(&format!("round_trip_{full}.ffrb"));
        b.save(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        assert_eq!(Body::load(&path).unwrap(), b);
        // an independent rebuild from the mesh gives the same bytes
        assert_eq!(body(full).to_bytes().unwrap(), bytes);
        // reading and writing again changes nothing
        assert_eq!(Body::load(&path).unwrap().to_bytes().unwrap(), bytes);
    }
}

#[test]
fn layout_is_safetensors_with_sorted_names_and_metadata() {
    let bytes = body(true).to_bytes().unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!(n % 8, 0, "header padded to 8 bytes");
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let (meta_len, meta) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    assert_eq!(meta_len, n);
    let md = meta.metadata().as_ref().unwrap();
    assert_eq!(md["format"], "ffrb");
    assert_eq!(md["format_version"], "3");
    let doc: Value = serde_json::from_str(&md["ffrb"]).unwrap();
    assert_eq!(doc["units"]["length"], "m");
    assert_eq!(doc["mode_count"], 5);
    assert_eq!(doc["interfaces"][1]["name"], "tip");
    let names = meta.offset_keys();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted, "tensors stored in name order");
    for name in [
        "invariants/S_kl",
        "modes/full",
        "mesh/elements/hex8/connectivity",
        "interfaces/root/rotation",
    ] {
        assert!(st.names().contains(&name), "{name} missing");
    }
    assert_eq!(st.tensor("invariants/S_kl").unwrap().shape(), &[3, 3, 5, 5]);
    assert_eq!(
        st.tensor("modes/full").unwrap().shape(),
        &[mesh().nodes.len(), 3, 5]
    );
    assert_eq!(
        st.tensor("modes/node_tags").unwrap().dtype(),
        safetensors::Dtype::I64
    );
}

#[test]
fn files_that_are_not_body_files() {
    let st_plain = safetensors::serialize(
        [(
            "x",
            safetensors::tensor::TensorView::new(safetensors::Dtype::F64, vec![1], &[0u8; 8])
                .unwrap(),
        )],
        None,
    )
    .unwrap();
    let mut other_meta = std::collections::HashMap::new();
    other_meta.insert("format".to_string(), "pt".to_string());
    let st_pt = safetensors::serialize(
        [(
            "x",
            safetensors::tensor::TensorView::new(safetensors::Dtype::F64, vec![1], &[0u8; 8])
                .unwrap(),
        )],
        Some(other_meta),
    )
    .unwrap();
    let msh = b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n".to_vec();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", vec![], "too short"),
        ("short", b"abc".to_vec(), "too short"),
        (
            "text",
            b"this is not a body file at all".to_vec(),
            "no safetensors JSON header",
        ),
        ("mesh", msh, "no safetensors JSON header"),
        (
            "json",
            br#"{"a": 1}"#.to_vec(),
            "is not that of a safetensors container",
        ),
        (
            "long json",
            br#"{"a": 1, "b": [1, 2, 3]}"#.to_vec(),
            "no safetensors JSON header",
        ),
        ("plain safetensors", st_plain, "without __metadata__"),
        ("other format", st_pt, "format 'pt'"),
    ];
    for (what, bytes, words) in cases {
        let e = load_err(&bytes);
        let msg = e.to_string();
        assert!(matches!(e, BodyError::NotBodyFile { .. }), "{what}: {msg}");
        assert!(
            msg.contains("bad.ffrb is not an ffr-reduce body file") && msg.contains(words),
            "{what}: {msg}"
        );
    }
    let missing = Body::load(Path::new("/nonexistent/dir/x.ffrb")).unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/dir/x.ffrb"),
        "{missing}"
    );
}

#[test]
fn truncated_files() {
    let bytes = body(false).to_bytes().unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    for cut in [
        9,
        100,
        n,
        n + 8,
        n + 9,
        bytes.len() / 2,
        bytes.len() - 8,
        bytes.len() - 1,
    ] {
        let e = load_err(&bytes[..cut]);
        let msg = e.to_string();
        assert!(
            matches!(e, BodyError::Truncated { .. }),
            "cut at {cut}: {msg}"
        );
        assert!(msg.contains("bad.ffrb is truncated"), "{msg}");
    }
    let mut longer = bytes.clone();
    longer.extend_from_slice(b"garbage!");
    assert!(load_err(&longer)
        .to_string()
        .contains("8 unexpected bytes after the last tensor"));
}

#[test]
fn wrong_shapes_dtypes_and_missing_tensors() {
    let bytes = body(true).to_bytes().unwrap();
    let shape = rewrite(&bytes, |h| {
        h["invariants/K_ff"]["shape"] = serde_json::json!([1, 25])
    });
    let msg = load_err(&shape).to_string();
    assert!(
        msg.contains("corrupt")
            && msg.contains("'invariants/K_ff' has shape [1, 25], expected [5, 5]"),
        "{msg}"
    );
    let dtype = rewrite(&bytes, |h| {
        h["modes/node_tags"]["dtype"] = serde_json::json!("F64")
    });
    let msg = load_err(&dtype).to_string();
    assert!(
        msg.contains("'modes/node_tags' has dtype F64, expected I64"),
        "{msg}"
    );
    let renamed = redigest(&rewrite(&bytes, |h| {
        let v = h.remove("invariants/D_ff").unwrap();
        h.insert("invariants/D_fx".into(), v);
    }));
    let msg = load_err(&renamed).to_string();
    assert!(msg.contains("tensor 'invariants/D_ff' is missing"), "{msg}");
    let bad_offsets = rewrite(&bytes, |h| {
        h["invariants/mass"]["data_offsets"] = serde_json::json!([0, 4])
    });
    assert!(matches!(load_err(&bad_offsets), BodyError::Corrupt { .. }));
    let bad_doc = redigest(&rewrite(&bytes, |h| {
        let md = h["__metadata__"].as_object_mut().unwrap();
        let doc = md["ffrb"]
            .as_str()
            .unwrap()
            .replace("\"mode_count\":5", "\"mode_count\":4");
        md.insert("ffrb".into(), Value::String(doc));
    }));
    let msg = load_err(&bad_doc).to_string();
    assert!(
        msg.contains("mode table has 5 entries, mode_count is 4"),
        "{msg}"
    );
    let mut damaged = bytes.clone();
    damaged[9] = b'x'; // {"__metadata__" → {x__metadata__"
    let e = load_err(&damaged);
    assert!(
        matches!(e, BodyError::Corrupt { .. }) && e.to_string().contains("not valid JSON"),
        "{e}"
    );
}

#[test]
fn newer_format_version_is_refused() {
    let bytes = body(false).to_bytes().unwrap();
    let newer = rewrite(&bytes, |h| {
        h["__metadata__"]["format_version"] = Value::String("4".into());
    });
    let e = load_err(&newer);
    assert!(matches!(e, BodyError::NewerVersion { version: 4, .. }));
    assert!(
        e.to_string()
            .contains("written by a newer ffr-reduce (format_version 4 > 3)"),
        "{e}"
    );
}

/// Deterministic pseudo-random mutations: truncations, byte flips in the
/// header and the data, overwritten length fields. Nothing may panic, and
/// every changed file is refused (the content digests).
#[test]
fn corrupted_files_never_panic() {
    let bytes = body(true).to_bytes().unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut accepted = 0;
    for cut in (0..bytes.len()).step_by(bytes.len() / 300 + 1) {
        let _ = Body::from_bytes(&bytes[..cut], Path::new("cut.ffrb"));
    }
    for i in 0..1500 {
        let mut b = bytes.clone();
        let pos = if i % 2 == 0 {
            8 + (next() as usize) % n
        } else {
            (next() as usize) % b.len()
        };
        b[pos] ^= 1 << (next() % 8);
        if i % 7 == 0 {
            let p2 = (next() as usize) % b.len();
            b[p2] = next() as u8;
        }
        if i % 50 == 0 {
            let len = next() % (2 * b.len() as u64);
            b[..8].copy_from_slice(&len.to_le_bytes());
        }
        if b != bytes && Body::from_bytes(&b, Path::new("flip.ffrb")).is_ok() {
            accepted += 1;
        }
    }
    assert_eq!(accepted, 0, "changed files accepted");
}

#[test]
fn loading_a_body_without_full_modes_is_fast() {
    let b = body(false);
    let path = tmp("fast.ffrb");
    b.save(&path).unwrap();
    let _ = Body::load(&path).unwrap();
    let t = Instant::now();
    for _ in 0..20 {
        Body::load(&path).unwrap();
    }
    let each = t.elapsed().as_secs_f64() / 20.0;
    assert!(each < 0.005, "Body::load took {:.2} ms", each * 1e3);
}
