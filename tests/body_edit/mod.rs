//! Byte-level edits of body files for the tests: the JSON header (split,
//! rewrite) and the tests' own digest update ([`redigest`]), so that a file
//! with a deliberately wrong tensor or header field reaches the check under
//! test instead of being refused by its content digests. The digests are
//! computed here with the `blake3` and `sha2` crates directly, not through
//! ffr-reduce's integrity module. Also the small sample body of these tests
//! ([`sample_body`]; needs the test crate's `body_common` and `common`
//! modules).
#![allow(dead_code)]

use ffr_reduce::body::{Body, BodyError, BodySource, Damping, ElementSet, FileInfo, LoadOptions};
use ffr_reduce::fem::MaterialAssignment;
use ffr_reduce::mesh::Mesh;
use serde_json::{Map, Value};
use std::ops::Range;
use std::path::Path;

/// The bodies of the body-file tests: a 0.5 × 0.1 × 0.08 m hex8 box (6 × 2 × 2
/// elements) with face groups `root` and `tip`.
pub fn sample_mesh() -> Mesh {
    let mut mesh = crate::common::box_hex8([0.5, 0.1, 0.08], [6, 2, 2], [0.0, 0.0, 0.0]);
    for (tag, name, x) in [(2, "root", 0.0), (3, "tip", 0.5)] {
        crate::common::add_x_face_group(&mut mesh, tag, name, x);
    }
    mesh
}

/// 5 free-free modes of [`sample_mesh`], centre-of-mass frame, interfaces
/// `root` and `tip`, Rayleigh damping; full modes if `full`.
pub fn sample_body(full: bool) -> Body {
    let mesh = sample_mesh();
    let (asm, basis) = crate::body_common::free_basis(
        &mesh,
        &MaterialAssignment::default(),
        5,
        crate::body_common::Frame::CenterOfMass,
        &["root", "tip"],
    );
    let source = BodySource {
        mesh_name: "box.msh".into(),
        mesh_sha256: "00".repeat(32),
        config: serde_json::json!({"method": "modal", "modes": 5, "a": [1, 2, {"z": null, "b": true}]}),
    };
    let elements = full.then(|| ElementSet::from_mesh(&mesh));
    Body::from_basis(
        &basis,
        asm.scalar_mass.as_ref(),
        source,
        &Damping::Rayleigh {
            alpha: 0.5,
            beta: 2e-5,
        },
        elements,
    )
    .unwrap()
}

/// The JSON header of a body file and the data after it.
pub fn split(bytes: &[u8]) -> (Map<String, Value>, &[u8]) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let head: Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    (head.as_object().unwrap().clone(), &bytes[8 + n..])
}

/// A container of header `head` (padded to 8 bytes) and `data`.
pub fn join(head: &Map<String, Value>, data: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(&Value::Object(head.clone())).unwrap();
    json.resize(json.len().next_multiple_of(8), b' ');
    let mut out = (json.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&json);
    out.extend_from_slice(data);
    out
}

/// Re-encodes a container with an edited header and the same data (the
/// digests are left as they were).
pub fn rewrite(bytes: &[u8], edit: impl FnOnce(&mut Map<String, Value>)) -> Vec<u8> {
    let (mut head, data) = split(bytes);
    edit(&mut head);
    join(&head, data)
}

/// Lowercase hex digest of `bytes` with the algorithm called `alg`.
pub fn hex_digest(alg: &str, bytes: &[u8]) -> String {
    let d: [u8; 32] = match alg {
        "blake3" => *blake3::hash(bytes).as_bytes(),
        "sha256" => {
            use sha2::Digest;
            sha2::Sha256::digest(bytes).into()
        }
        other => panic!("no hash {other}"),
    };
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The data byte range of every tensor, relative to the data start.
pub fn tensor_ranges(head: &Map<String, Value>) -> Vec<(String, Range<usize>)> {
    let mut out: Vec<(String, Range<usize>)> = head
        .iter()
        .filter(|(k, _)| *k != "__metadata__")
        .map(|(k, v)| {
            let o = v["data_offsets"].as_array().unwrap();
            let r = o[0].as_u64().unwrap() as usize..o[1].as_u64().unwrap() as usize;
            (k.clone(), r)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The data byte range of tensor `name` within the whole file.
pub fn file_range(bytes: &[u8], name: &str) -> Range<usize> {
    let (head, _) = split(bytes);
    let start = 8 + u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let (_, r) = tensor_ranges(&head)
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no tensor {name}"));
    start + r.start..start + r.end
}

/// Sets the digests of the header document and of every tensor to those of
/// the current bytes, with `alg` (`blake3` or `sha256`); the file becomes a
/// version-2 file whose digests all match.
pub fn redigest_with(bytes: &[u8], alg: &str) -> Vec<u8> {
    let (mut head, data) = split(bytes);
    let digests: Map<String, Value> = tensor_ranges(&head)
        .into_iter()
        .map(|(name, r)| (name, Value::String(hex_digest(alg, &data[r]))))
        .collect();
    let md = head["__metadata__"].as_object_mut().unwrap();
    let doc = md["ffrb"].as_str().unwrap().to_string();
    md.insert("hash".into(), alg.into());
    md.insert("ffrb_digest".into(), hex_digest(alg, doc.as_bytes()).into());
    md.insert(
        "tensor_digests".into(),
        Value::Object(digests).to_string().into(),
    );
    join(&head, data)
}

/// [`redigest_with`] the file's own algorithm.
pub fn redigest(bytes: &[u8]) -> Vec<u8> {
    let (head, _) = split(bytes);
    let alg = head["__metadata__"]["hash"].as_str().unwrap().to_string();
    redigest_with(bytes, &alg)
}

/// Reads f64 `index` (flat, row-major) of tensor `name`.
pub fn get_f64(bytes: &[u8], name: &str, index: usize) -> f64 {
    let r = file_range(bytes, name);
    let at = r.start + 8 * index;
    assert!(at + 8 <= r.end, "{name}[{index}] out of range");
    f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

/// Sets f64 `index` of tensor `name` to `value` and updates the digests.
pub fn set_f64(bytes: &[u8], name: &str, index: usize, value: f64) -> Vec<u8> {
    set_f64s(bytes, &[(name, index, value)])
}

/// Sets several f64 entries (tensor, flat index, value), then updates the
/// digests.
pub fn set_f64s(bytes: &[u8], edits: &[(&str, usize, f64)]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for &(name, index, value) in edits {
        let r = file_range(&b, name);
        let at = r.start + 8 * index;
        assert!(at + 8 <= r.end, "{name}[{index}] out of range");
        b[at..at + 8].copy_from_slice(&value.to_le_bytes());
    }
    redigest(&b)
}

/// Runs this build's `ffr-reduce MESH --config CONFIG ARGS -q` (paths
/// relative to the repository) into a temporary file and loads it (digests
/// verified); `tag` names the temporary directory.
pub fn reduce_with_cli(tag: &str, mesh: &str, config: &str, args: &[&str]) -> (Body, Vec<u8>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("ffr-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("body.ffrb");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_ffr-reduce"))
        .arg(root.join(mesh))
        .arg("--config")
        .arg(root.join(config))
        .args(args)
        .args(["-q", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let bytes = std::fs::read(&out).unwrap();
    let body = Body::from_bytes(&bytes, &out).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    (body, bytes)
}

/// `old`, the body of a file of an older format, is `new` (this build's
/// body of the same input, file `new_bytes`): exactly the same numerics, and
/// written again with what the older format cannot hold (the stiffening)
/// and this build's effective configuration, it gives `new_bytes`.
pub fn assert_written_again(old: &Body, new: &Body, new_bytes: &[u8]) {
    assert_eq!(old.invariants, new.invariants);
    assert_eq!(old.interfaces, new.interfaces);
    assert_eq!(old.full_modes, new.full_modes);
    assert_eq!(old.metadata.modes, new.metadata.modes);
    let mut again = old.clone();
    again.stiffening = new.stiffening.clone();
    again.metadata.config = new.metadata.config.clone();
    assert_eq!(&again, new);
    assert_eq!(again.to_bytes().unwrap(), new_bytes);
}

/// Loads file bytes named `bad.ffrb`, digests verified.
pub fn load(bytes: &[u8]) -> Result<(Body, FileInfo), BodyError> {
    Body::from_bytes_with(bytes, Path::new("bad.ffrb"), LoadOptions::default())
}

/// The error of a file [`load`] must refuse.
pub fn load_err(bytes: &[u8]) -> BodyError {
    match load(bytes) {
        Ok(_) => panic!("a bad file was accepted"),
        Err(e) => e,
    }
}

/// The message of a refused file, which must be `Corrupt` and name it.
pub fn corrupt_msg(bytes: &[u8]) -> String {
    let e = load_err(bytes);
    let msg = e.to_string();
    assert!(matches!(e, BodyError::Corrupt { .. }), "{msg}");
    assert!(
        msg.starts_with("bad.ffrb is a corrupt body file: "),
        "{msg}"
    );
    msg
}
