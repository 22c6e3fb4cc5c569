//! Content digests of a body file (format versions 2 and 3).
//!
//! `__metadata__` (safetensors allows only string values there) holds
//!
//! | key | value |
//! |---|---|
//! | `hash` | the hash algorithm: `"blake3"` (written) or `"sha256"` (also read) |
//! | `tensor_digests` | a JSON object text, tensor name → lowercase hex digest of the tensor's data bytes (its `data_offsets` range) |
//! | `ffrb_digest` | lowercase hex digest of the `ffrb` header document (its UTF-8 text) |
//!
//! Every tensor of a version-2 or -3 file has a digest, unknown tensors too (a
//! tool that adds a tensor adds its digest); a digest of a tensor that is
//! not in the file is an error as well. Loading recomputes each digest and
//! names the first tensor (in name order, which is data order) whose bytes
//! do not match.
//!
//! BLAKE3 is the algorithm written: on this project's 2-core machine it
//! hashes 1.3–1.7 GB/s against 0.6–0.8 GB/s for SHA-256 (the `sha2` crate,
//! which uses the CPU's SHA instructions), 2.2 times as fast, in cache and
//! over 1 GB alike (`examples/body_integrity_bench.rs`, three runs on a
//! loaded machine); and BLAKE3 can hash one tensor on several threads, which
//! SHA-256 cannot. SHA-256 is read as well, so that a tool with only a stock
//! SHA-256 (Python's `hashlib`) can write a checked file. Both digests are 32
//! bytes; a digest is the same on any thread count, so the file stays
//! byte-identical.
//!
//! Version-1 files carry no digests ([`Integrity::Absent`]); one that has
//! digest keys is refused (a damaged version field).

use super::error::HEADER_DOCUMENT;
use super::BodyError;
use rayon::prelude::*;
use serde_json::{Map, Value};
use std::path::Path;

/// `__metadata__` key naming the hash algorithm.
pub const HASH_KEY: &str = "hash";
/// `__metadata__` key of the tensor digests (a JSON object text).
pub const TENSOR_DIGESTS_KEY: &str = "tensor_digests";
/// `__metadata__` key of the header document's digest.
pub const DOCUMENT_DIGEST_KEY: &str = "ffrb_digest";

/// Data at least this long is hashed on rayon threads (one tensor: BLAKE3
/// only; the tensors of a file: each on its own).
const PARALLEL_BYTES: usize = 1 << 20;

/// A content hash of body-file data (32-byte digests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HashAlgorithm {
    /// BLAKE3 (the algorithm [`Body::save`](super::Body::save) writes).
    Blake3,
    /// SHA-256 (FIPS 180-4).
    Sha256,
}

impl HashAlgorithm {
    /// The algorithm body files are written with.
    pub const WRITTEN: HashAlgorithm = HashAlgorithm::Blake3;

    /// The name in the header (`blake3`, `sha256`).
    pub fn name(self) -> &'static str {
        match self {
            HashAlgorithm::Blake3 => "blake3",
            HashAlgorithm::Sha256 => "sha256",
        }
    }

    /// The algorithm called `name` in a header.
    pub fn from_name(name: &str) -> Option<HashAlgorithm> {
        match name {
            "blake3" => Some(HashAlgorithm::Blake3),
            "sha256" => Some(HashAlgorithm::Sha256),
            _ => None,
        }
    }

    /// The digest of `bytes`; BLAKE3 hashes long inputs on rayon threads
    /// (same digest on any thread count).
    pub fn digest(self, bytes: &[u8]) -> [u8; 32] {
        match self {
            HashAlgorithm::Blake3 => {
                let mut h = blake3::Hasher::new();
                if bytes.len() >= PARALLEL_BYTES {
                    h.update_rayon(bytes);
                } else {
                    h.update(bytes);
                }
                *h.finalize().as_bytes()
            }
            HashAlgorithm::Sha256 => {
                use sha2::Digest;
                sha2::Sha256::digest(bytes).into()
            }
        }
    }

    /// Lowercase hex of [`HashAlgorithm::digest`].
    pub fn hex_digest(self, bytes: &[u8]) -> String {
        hex(&self.digest(bytes))
    }
}

/// Lowercase hex of `bytes`.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The 32 bytes of a 64-digit lowercase hex digest (as written: an
/// upper-case digit is a changed byte too).
fn unhex(text: &str) -> Option<[u8; 32]> {
    let t = text.as_bytes();
    if t.len() != 64 {
        return None;
    }
    let nibble = |c: u8| match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    };
    let mut out = [0u8; 32];
    for (o, pair) in out.iter_mut().zip(t.chunks_exact(2)) {
        *o = nibble(pair[0])? << 4 | nibble(pair[1])?;
    }
    Some(out)
}

/// How [`Body::load_with`](super::Body::load_with) reads a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// Recompute every content digest and compare it with the header
    /// (default). `false` skips only the hashing — the digest entries are
    /// still checked for presence and form, and every semantic check still
    /// runs: for trusted files and for measuring the cost of the check.
    pub verify_digests: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            verify_digests: true,
        }
    }
}

/// Whether a loaded file's data was proven unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrity {
    /// Format version 1: the file carries no content hash, its data cannot
    /// be checked.
    Absent,
    /// Every tensor's digest and the header document's matched.
    Verified(HashAlgorithm),
    /// The file carries digests that were not recomputed
    /// ([`LoadOptions::verify_digests`] off).
    NotChecked(HashAlgorithm),
}

impl Integrity {
    /// The hash algorithm of the file, if it carries digests.
    pub fn algorithm(self) -> Option<HashAlgorithm> {
        match self {
            Integrity::Absent => None,
            Integrity::Verified(a) | Integrity::NotChecked(a) => Some(a),
        }
    }
}

/// What loading found out about the file besides the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileInfo {
    /// `format_version` of the file (1, 2 or 3).
    pub format_version: u64,
    /// Content-hash status.
    pub integrity: Integrity,
}

/// The digests of `tensors` (name, data), in order: on rayon threads when
/// there is enough data to pay for them.
fn digests(alg: HashAlgorithm, tensors: &[(&str, &[u8])]) -> Vec<[u8; 32]> {
    let total: usize = tensors.iter().map(|t| t.1.len()).sum();
    if total < PARALLEL_BYTES {
        tensors.iter().map(|t| alg.digest(t.1)).collect()
    } else {
        tensors.par_iter().map(|t| alg.digest(t.1)).collect()
    }
}

/// The `__metadata__` entries of the digests of the header document `doc`
/// and of `tensors` (name, data bytes).
pub(crate) fn metadata_entries(
    alg: HashAlgorithm,
    doc: &str,
    tensors: &[(&str, &[u8])],
) -> Vec<(&'static str, String)> {
    let map: Map<String, Value> = tensors
        .iter()
        .zip(digests(alg, tensors))
        .map(|((name, _), d)| (name.to_string(), Value::String(hex(&d))))
        .collect();
    vec![
        (HASH_KEY, alg.name().to_string()),
        (TENSOR_DIGESTS_KEY, Value::Object(map).to_string()),
        (DOCUMENT_DIGEST_KEY, alg.hex_digest(doc.as_bytes())),
    ]
}

fn corrupt(path: &Path, reason: String) -> BodyError {
    BodyError::Corrupt {
        path: path.to_path_buf(),
        reason,
    }
}

/// The digests a header holds.
struct Stored {
    alg: HashAlgorithm,
    document: [u8; 32],
    /// One per tensor, in the order of the names asked for.
    tensors: Vec<[u8; 32]>,
}

/// The stored digests, checked for form: the algorithm, one 64-digit hex
/// digest per tensor of `names` and none for any other name, and the
/// document digest.
fn stored_digests(
    path: &Path,
    version: u64,
    meta: &Map<String, Value>,
    names: &[&str],
) -> Result<Stored, BodyError> {
    let text = |key: &str| {
        meta.get(key).and_then(Value::as_str).ok_or_else(|| {
            corrupt(
                path,
                format!("format version {version} needs __metadata__.{key}"),
            )
        })
    };
    let alg_name = text(HASH_KEY)?;
    let alg = HashAlgorithm::from_name(alg_name).ok_or_else(|| {
        corrupt(
            path,
            format!("unknown hash algorithm '{alg_name}' (known: blake3, sha256)"),
        )
    })?;
    let form = |what: String, hex: &str| {
        unhex(hex).ok_or_else(|| {
            corrupt(
                path,
                format!("the digest of {what} is not 64 lowercase hex digits: '{hex}'"),
            )
        })
    };
    let document = form(HEADER_DOCUMENT.into(), text(DOCUMENT_DIGEST_KEY)?)?;
    let table: Map<String, Value> =
        serde_json::from_str(text(TENSOR_DIGESTS_KEY)?).map_err(|e| {
            corrupt(
                path,
                format!("__metadata__.{TENSOR_DIGESTS_KEY} is not a JSON object ({e})"),
            )
        })?;
    if let Some(extra) = table.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(corrupt(
            path,
            format!("__metadata__.{TENSOR_DIGESTS_KEY} has a digest of tensor '{extra}', which is not in the file"),
        ));
    }
    let mut tensors = Vec::with_capacity(names.len());
    for name in names {
        let hex = table.get(*name).ok_or_else(|| {
            corrupt(
                path,
                format!("tensor '{name}' has no digest in __metadata__.{TENSOR_DIGESTS_KEY}"),
            )
        })?;
        let hex = hex.as_str().ok_or_else(|| {
            corrupt(
                path,
                format!("the digest of tensor '{name}' is not a string"),
            )
        })?;
        tensors.push(form(format!("tensor '{name}'"), hex)?);
    }
    Ok(Stored {
        alg,
        document,
        tensors,
    })
}

/// Checks the content digests of a file of format `version` with
/// `__metadata__` `meta`, header document `doc` and `tensors` (name, data
/// bytes, in name order): the first tensor whose bytes do not match is named
/// in a [`BodyError::DigestMismatch`].
pub(crate) fn verify(
    path: &Path,
    version: u64,
    meta: &Map<String, Value>,
    doc: &str,
    tensors: &[(&str, &[u8])],
    opts: LoadOptions,
) -> Result<Integrity, BodyError> {
    if version < 2 {
        let keys = [HASH_KEY, TENSOR_DIGESTS_KEY, DOCUMENT_DIGEST_KEY];
        return match keys.iter().find(|k| meta.contains_key(**k)) {
            None => Ok(Integrity::Absent),
            Some(k) => Err(corrupt(
                path,
                format!("format_version {version} files carry no content digests, but this one has __metadata__.{k} (is the version field damaged?)"),
            )),
        };
    }
    let names: Vec<&str> = tensors.iter().map(|t| t.0).collect();
    let Stored {
        alg,
        document,
        tensors: stored,
    } = stored_digests(path, version, meta, &names)?;
    if !opts.verify_digests {
        return Ok(Integrity::NotChecked(alg));
    }
    let mismatch = |name: &str, stored: &[u8; 32], computed: &[u8; 32]| BodyError::DigestMismatch {
        path: path.to_path_buf(),
        name: name.to_string(),
        algorithm: alg.name(),
        stored: hex(stored),
        computed: hex(computed),
    };
    let computed = alg.digest(doc.as_bytes());
    if computed != document {
        return Err(mismatch(HEADER_DOCUMENT, &document, &computed));
    }
    for ((name, s), c) in names.iter().zip(&stored).zip(&digests(alg, tensors)) {
        if s != c {
            return Err(mismatch(name, s, c));
        }
    }
    Ok(Integrity::Verified(alg))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_digests_and_hex() {
        // FIPS 180-4 and the BLAKE3 reference vectors of the empty input
        assert_eq!(
            HashAlgorithm::Sha256.hex_digest(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            HashAlgorithm::Blake3.hex_digest(b""),
            "af1349b9f5f9a1a6a0404dea36dcc9499bcb25c9adc112b7cc9a93cae41f3262"
        );
        let d = HashAlgorithm::Blake3.digest(b"x");
        assert_eq!(unhex(&hex(&d)), Some(d));
        assert_eq!(unhex(&hex(&d).to_uppercase()), None);
        assert_eq!(unhex("abc"), None);
        assert_eq!(unhex(&"g".repeat(64)), None);
        for a in [HashAlgorithm::Blake3, HashAlgorithm::Sha256] {
            assert_eq!(HashAlgorithm::from_name(a.name()), Some(a));
        }
    }

    #[test]
    fn parallel_and_serial_blake3_agree() {
        let data: Vec<u8> = (0..3 * PARALLEL_BYTES + 5)
            .map(|i| (i * 31 % 251) as u8)
            .collect();
        let serial = *blake3::hash(&data).as_bytes();
        assert_eq!(HashAlgorithm::Blake3.digest(&data), serial);
    }
}
