//! The body file (`.ffrb`): a [safetensors] container whose data proves its
//! integrity.
//!
//! ```text
//! u64 (LE)  N = length of the JSON header (a multiple of 8)
//! N bytes   JSON header, padded with spaces
//! ...       raw little-endian tensor data, tensors back to back in name order
//! ```
//!
//! The header maps each tensor name to `{"dtype", "shape", "data_offsets"}`
//! (offsets relative to the end of the header) and holds `__metadata__`, a
//! string → string map (safetensors allows nothing else there):
//!
//! | key | value |
//! |---|---|
//! | `format` | `"ffrb"` |
//! | `format_version` | `"3"` (`"2"`: files without stiffening, `"1"`: without content hash either; both still read) |
//! | `ffrb` | a JSON document (see [`super::header`]) with the units (SI), tool version, source mesh name and SHA-256, configuration, body frame, damping, the mode table (frequency, kind), the interface names and couplings, the full-mode layout and `stiffening`: `null` or the stored load cases in order ([`LoadCase::name`](super::LoadCase::name)) |
//! | `hash` | `"blake3"`: the content hash (`"sha256"` is read too) |
//! | `tensor_digests` | JSON object text: tensor name → lowercase hex digest of its data bytes, for every tensor |
//! | `ffrb_digest` | lowercase hex digest of the `ffrb` document text |
//!
//! # Loading
//!
//! [`Body::load`] checks, in this order, and names the file in every error:
//! the container (length field, header, offsets, truncation), the format name
//! and version (which the header document repeats, under its digest); the
//! digests ([`super::integrity`]: a digest for every tensor
//! and none for a missing one, then each tensor's bytes against its digest,
//! naming the first tensor that does not match — [`BodyError::DigestMismatch`]);
//! each tensor's presence, dtype and shape against the header's mode and
//! node counts, all values finite; then the semantic checks of
//! [`super::check`] (mass > 0, `m_ff`, `K_ff`, `D_ff`, `I`, `S̄_kl` symmetric,
//! inertia tensor positive definite; format 3: the stiffening cases are
//! load-case names, interface cases name interfaces of the file, every
//! listed `stiffening/` tensor is present and no other, each m × m,
//! symmetric). Format-version-1 files have no digests and get every other
//! check ([`Integrity::Absent`]); files of versions 1 and 2 load without
//! stiffening.
//! [`Body::load_with`] can skip the hashing, for trusted files and for
//! measuring its cost: with 1 GB of full modes, hashing takes 0.6–0.8 s and
//! loading 7–9 s, of which the check is 5–13 % (median difference of
//! alternating loads with and without it; `examples/body_integrity_bench.rs`).
//!
//! # Tensors
//!
//! All arrays are row-major (C order); `m` modal coordinates, `n` nodes.
//!
//! | name | dtype | shape | content |
//! |---|---|---|---|
//! | `invariants/mass` | F64 | `[]` | `m = 1ᵀ M_s 1` |
//! | `invariants/first_moment` | F64 | `[3]` | `s̄_k = x_kᵀ M_s 1` |
//! | `invariants/second_moment` | F64 | `[3, 3]` | `I_kl = x_kᵀ M_s x_l` |
//! | `invariants/S_bar` | F64 | `[3, m]` | `S̄[k] = 1ᵀ M_s Φ_k` |
//! | `invariants/I_kl` | F64 | `[3, 3, m]` | `Ī_kl = x_kᵀ M_s Φ_l` |
//! | `invariants/S_kl` | F64 | `[3, 3, m, m]` | `S̄_kl = Φ_kᵀ M_s Φ_l` |
//! | `invariants/m_ff`, `K_ff`, `D_ff` | F64 | `[m, m]` | reduced mass, stiffness, damping |
//! | `interfaces/<name>/position` | F64 | `[3]` | master node, body frame |
//! | `interfaces/<name>/translation` | F64 | `[3, m]` | master translation per mode |
//! | `interfaces/<name>/rotation` | F64 | `[3, m]` | master rotation per mode |
//! | `modes/full` | F64 | `[n, 3, m]` | `Φ[3i + c, j]` (reshape to `3n × m`) |
//! | `modes/node_tags` | I64 | `[n]` | gmsh node tags |
//! | `modes/positions` | F64 | `[n, 3]` | undeformed nodes, body frame |
//! | `modes/lumped_mass` | F64 | `[n]` | HRZ-lumped nodal masses (sum = m) |
//! | `mesh/elements/<kind>/connectivity` | I64 | `[e, nodes]` | node indices (0-based, gmsh order) |
//! | `mesh/elements/<kind>/tags` | I64 | `[e]` | gmsh element tags |
//! | `stiffening/<case>` | F64 | `[m, m]` | `K̄_G^j = Φᵀ K_G(σ_j) Φ` of unit load case j ([`LoadCase`](super::LoadCase)) |
//!
//! The `modes/` and `mesh/` tensors are present only with full modes, the
//! `stiffening/` tensors only when the header lists stiffening cases:
//! `<case>` is `acceleration_x|y|z` and `angular_acceleration_x|y|z` (unit
//! acceleration of the frame origin and unit angular acceleration, body
//! axes: body force `−ρ e_k` and `−ρ e_k × x̄`), `omega_ij` (`i ≤ j`, the
//! unit product `ω_i ω_j`: body force `−ρ c_ij(x̄)`), and
//! `interfaces/<name>/force_x|y|z`, `moment_x|y|z` (unit force or moment on
//! the interface master, body axes). Unknown tensors are ignored on reading
//! (in a version-2 or -3 file they need a digest all the same).
//!
//! # Determinism
//!
//! Tensor names are sorted, so are all JSON keys (serde_json's map is a
//! B-tree), and the header is written by this module rather than by the
//! safetensors crate (whose `__metadata__` is a `HashMap` with a random
//! iteration order); the digests do not depend on the thread count: the
//! same body always gives the same bytes. [`Body::to_bytes`] refuses a body
//! that loading would refuse (non-finite values, the semantic checks).
//!
//! [safetensors]: https://huggingface.co/docs/safetensors

use super::check;
use super::header::{self, FORMAT, FORMAT_VERSION};
#[cfg(doc)]
use super::integrity::Integrity;
use super::integrity::{self, FileInfo, HashAlgorithm, LoadOptions};
use super::reader::{self, Dtype};
use super::types::Body;
use super::BodyError;
use faer::Mat;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::Path;

struct Tensor {
    name: String,
    dtype: Dtype,
    shape: Vec<usize>,
    data: Vec<u8>,
}

fn f64_tensor(
    name: impl Into<String>,
    shape: Vec<usize>,
    values: impl Iterator<Item = f64>,
) -> Tensor {
    let data = values.flat_map(f64::to_le_bytes).collect();
    Tensor {
        name: name.into(),
        dtype: Dtype::F64,
        shape,
        data,
    }
}

fn i64_tensor(
    name: impl Into<String>,
    shape: Vec<usize>,
    values: impl Iterator<Item = i64>,
) -> Tensor {
    let data = values.flat_map(i64::to_le_bytes).collect();
    Tensor {
        name: name.into(),
        dtype: Dtype::I64,
        shape,
        data,
    }
}

/// Row-major values of a matrix.
fn rows(a: &Mat<f64>) -> impl Iterator<Item = f64> + '_ {
    (0..a.nrows()).flat_map(move |i| (0..a.ncols()).map(move |j| a[(i, j)]))
}

fn tensors(body: &Body) -> Vec<Tensor> {
    let inv = &body.invariants;
    let m = inv.mode_count();
    let mut t = vec![
        f64_tensor("invariants/mass", vec![], std::iter::once(inv.mass)),
        f64_tensor(
            "invariants/first_moment",
            vec![3],
            inv.first_moment.into_iter(),
        ),
        f64_tensor(
            "invariants/second_moment",
            vec![3, 3],
            inv.second_moment.into_iter().flatten(),
        ),
        f64_tensor("invariants/S_bar", vec![3, m], rows(&inv.s_bar)),
        f64_tensor(
            "invariants/I_kl",
            vec![3, 3, m],
            inv.i_kl.iter().flatten().copied(),
        ),
        f64_tensor(
            "invariants/S_kl",
            vec![3, 3, m, m],
            inv.s_kl.iter().flat_map(rows),
        ),
        f64_tensor("invariants/m_ff", vec![m, m], rows(&inv.m_ff)),
        f64_tensor("invariants/K_ff", vec![m, m], rows(&inv.k_ff)),
        f64_tensor("invariants/D_ff", vec![m, m], rows(&inv.d_ff)),
    ];
    for i in &body.interfaces {
        let p = format!("interfaces/{}", i.name);
        t.push(f64_tensor(
            format!("{p}/position"),
            vec![3],
            i.position.into_iter(),
        ));
        t.push(f64_tensor(
            format!("{p}/translation"),
            vec![3, m],
            rows(&i.translation),
        ));
        t.push(f64_tensor(
            format!("{p}/rotation"),
            vec![3, m],
            rows(&i.rotation),
        ));
    }
    if let Some(f) = &body.full_modes {
        let n = f.node_count();
        t.push(f64_tensor("modes/full", vec![n, 3, m], rows(&f.modes)));
        t.push(i64_tensor(
            "modes/node_tags",
            vec![n],
            f.node_tags.iter().map(|&x| x as i64),
        ));
        t.push(f64_tensor(
            "modes/positions",
            vec![n, 3],
            f.positions.iter().flatten().copied(),
        ));
        t.push(f64_tensor(
            "modes/lumped_mass",
            vec![n],
            f.lumped_mass.iter().copied(),
        ));
        for s in &f.elements {
            let p = format!("mesh/elements/{}", s.kind.name());
            let nn = s.kind.node_count();
            t.push(i64_tensor(
                format!("{p}/connectivity"),
                vec![s.len(), nn],
                s.connectivity.iter().map(|&x| x as i64),
            ));
            t.push(i64_tensor(
                format!("{p}/tags"),
                vec![s.len()],
                s.tags.iter().map(|&x| x as i64),
            ));
        }
    }
    if let Some(s) = &body.stiffening {
        for c in &s.cases {
            t.push(f64_tensor(
                format!("stiffening/{}", c.load.name()),
                vec![m, m],
                rows(&c.matrix),
            ));
        }
    }
    t.sort_by(|a, b| a.name.cmp(&b.name));
    t
}

/// The stiffening checks of loading ([`check::stiffening`]), before the
/// tensors are made (their names need valid load cases).
fn stiffening_loadable(body: &Body) -> Result<(), String> {
    match &body.stiffening {
        None => Ok(()),
        Some(s) => {
            let names: Vec<&str> = body.interfaces.iter().map(|i| i.name.as_str()).collect();
            check::stiffening(s, &names, body.mode_count())
        }
    }
}

/// The semantic checks of loading ([`super::check`]) on the tensors about
/// to be written.
fn loadable(body: &Body, tensors: &[Tensor]) -> Result<(), String> {
    for t in tensors.iter().filter(|t| t.dtype == Dtype::F64) {
        let values = t
            .data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
        check::finite(&t.name, values)?;
    }
    check::invariants(&body.invariants)
}

impl Body {
    /// The body file's bytes (deterministic: see the module documentation),
    /// with a [`HashAlgorithm::WRITTEN`] digest of every tensor and of the
    /// header document. A body that [`Body::load`] would refuse (non-finite
    /// values, the semantic checks of [`super::check`]) is not written.
    pub fn to_bytes(&self) -> Result<Vec<u8>, BodyError> {
        let would_not_load =
            |e: String| BodyError::Invalid(format!("the body file would not load: {e}"));
        stiffening_loadable(self).map_err(would_not_load)?;
        let tensors = tensors(self);
        for w in tensors.windows(2) {
            if w[0].name == w[1].name {
                return Err(BodyError::Invalid(format!(
                    "two tensors named '{}'",
                    w[0].name
                )));
            }
        }
        loadable(self, &tensors).map_err(would_not_load)?;
        let doc = header::document(self).to_string();
        let data: Vec<(&str, &[u8])> = tensors
            .iter()
            .map(|t| (t.name.as_str(), t.data.as_slice()))
            .collect();
        let mut meta = Map::new();
        for (key, value) in integrity::metadata_entries(HashAlgorithm::WRITTEN, &doc, &data) {
            meta.insert(key.into(), json!(value));
        }
        meta.insert("format".into(), json!(FORMAT));
        meta.insert("format_version".into(), json!(FORMAT_VERSION.to_string()));
        meta.insert("ffrb".into(), json!(doc));
        let mut head = Map::new();
        head.insert("__metadata__".into(), Value::Object(meta));
        let mut offset = 0usize;
        for t in &tensors {
            let end = offset + t.data.len();
            head.insert(
                t.name.clone(),
                json!({"dtype": t.dtype.name(), "shape": t.shape, "data_offsets": [offset, end]}),
            );
            offset = end;
        }
        let mut json = serde_json::to_vec(&Value::Object(head))
            .map_err(|e| BodyError::Invalid(e.to_string()))?;
        json.resize(json.len().next_multiple_of(8), b' ');
        let mut out = Vec::with_capacity(8 + json.len() + offset);
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        for t in &tensors {
            out.extend_from_slice(&t.data);
        }
        Ok(out)
    }

    /// Writes the body file atomically (temporary file + rename): a failed
    /// write leaves any previous file untouched.
    pub fn save(&self, path: &Path) -> Result<(), BodyError> {
        let bytes = self.to_bytes()?;
        crate::io::write_atomic(path, |w: &mut dyn Write| w.write_all(&bytes)).map_err(|source| {
            BodyError::Io {
                path: path.to_path_buf(),
                source,
            }
        })
    }

    /// Reads and checks a body file (every check of the module
    /// documentation, the content digests included).
    pub fn load(path: &Path) -> Result<Body, BodyError> {
        Ok(Body::load_with(path, LoadOptions::default())?.0)
    }

    /// [`Body::load`] with options, and what was found out about the file
    /// (its format version and whether its digests were verified).
    /// `LoadOptions { verify_digests: false }` skips the hashing only: for
    /// trusted files and for measuring the cost of the check.
    pub fn load_with(path: &Path, opts: LoadOptions) -> Result<(Body, FileInfo), BodyError> {
        let bytes = std::fs::read(path).map_err(|source| BodyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Body::from_bytes_with(&bytes, path, opts)
    }

    /// Parses body-file bytes with every check of [`Body::load`]; `path`
    /// names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Body, BodyError> {
        Ok(Body::from_bytes_with(bytes, path, LoadOptions::default())?.0)
    }

    /// [`Body::from_bytes`] with options, and the file's [`FileInfo`].
    pub fn from_bytes_with(
        bytes: &[u8],
        path: &Path,
        opts: LoadOptions,
    ) -> Result<(Body, FileInfo), BodyError> {
        reader::read(bytes, path, opts)
    }
}
