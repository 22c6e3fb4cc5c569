//! The body file (`.ffrb`): a [safetensors] container.
//!
//! ```text
//! u64 (LE)  N = length of the JSON header (a multiple of 8)
//! N bytes   JSON header, padded with spaces
//! ...       raw little-endian tensor data, tensors back to back in name order
//! ```
//!
//! The header maps each tensor name to `{"dtype", "shape", "data_offsets"}`
//! (offsets relative to the end of the header) and holds `__metadata__`, a
//! string → string map with `format = "ffrb"`, `format_version = "1"` and
//! `ffrb`, a JSON document (see [`super::header`]) with the units (SI), tool
//! version, source mesh name and SHA-256, configuration, body frame, damping,
//! the mode table (frequency, kind), the interface names and couplings and
//! the full-mode layout.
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
//!
//! The `modes/` and `mesh/` tensors are present only with full modes.
//! Unknown tensors are ignored on reading.
//!
//! # Determinism
//!
//! Tensor names are sorted, so are all JSON keys (serde_json's map is a
//! B-tree), and the header is written by this module rather than by the
//! safetensors crate (whose `__metadata__` is a `HashMap` with a random
//! iteration order): the same body always gives the same bytes.
//!
//! [safetensors]: https://huggingface.co/docs/safetensors

use super::header::{self, FullLayout, Layout, FORMAT, FORMAT_VERSION};
use super::types::{Body, ElementSet, FullModes, Interface, Invariants};
use super::BodyError;
use faer::Mat;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::Path;

/// Largest JSON header accepted (as the safetensors crate).
const MAX_HEADER: u64 = 100_000_000;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Dtype {
    F64,
    I64,
}

impl Dtype {
    fn name(self) -> &'static str {
        match self {
            Dtype::F64 => "F64",
            Dtype::I64 => "I64",
        }
    }
}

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
    t.sort_by(|a, b| a.name.cmp(&b.name));
    t
}

impl Body {
    /// The body file's bytes (deterministic: see the module documentation).
    pub fn to_bytes(&self) -> Result<Vec<u8>, BodyError> {
        let tensors = tensors(self);
        for w in tensors.windows(2) {
            if w[0].name == w[1].name {
                return Err(BodyError::Invalid(format!(
                    "two tensors named '{}'",
                    w[0].name
                )));
            }
        }
        let mut meta = Map::new();
        meta.insert("format".into(), json!(FORMAT));
        meta.insert("format_version".into(), json!(FORMAT_VERSION.to_string()));
        meta.insert("ffrb".into(), json!(header::document(self).to_string()));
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

    /// Reads and checks a body file.
    pub fn load(path: &Path) -> Result<Body, BodyError> {
        let bytes = std::fs::read(path).map_err(|source| BodyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Body::from_bytes(&bytes, path)
    }

    /// Parses body-file bytes; `path` names the file in errors. Checks the
    /// container (length field, header, offsets, truncation), the format name
    /// and version, and every tensor's presence, dtype, shape and values.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Body, BodyError> {
        Reader::new(bytes, path)?.body()
    }
}

/// A checked view of the container.
struct Reader<'a> {
    path: &'a Path,
    st: safetensors::SafeTensors<'a>,
    meta: Map<String, Value>,
}

impl<'a> Reader<'a> {
    fn corrupt(&self, reason: impl Into<String>) -> BodyError {
        BodyError::Corrupt {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }

    fn new(bytes: &'a [u8], path: &'a Path) -> Result<Reader<'a>, BodyError> {
        let not_body = |reason: String| BodyError::NotBodyFile {
            path: path.to_path_buf(),
            reason,
        };
        let truncated = |reason: String| BodyError::Truncated {
            path: path.to_path_buf(),
            reason,
        };
        let corrupt = |reason: String| BodyError::Corrupt {
            path: path.to_path_buf(),
            reason,
        };
        let len = bytes.len() as u64;
        if len < 8 {
            return Err(not_body(format!(
                "{len} bytes is too short for a safetensors container"
            )));
        }
        let hlen = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
        if bytes.len() > 8 && bytes[8] != b'{' {
            return Err(not_body(
                "no safetensors JSON header after the length field".into(),
            ));
        }
        if hlen == 0 || hlen > MAX_HEADER {
            return Err(not_body(format!(
                "header length field {hlen} is not that of a safetensors container"
            )));
        }
        if 8 + hlen > len {
            return Err(truncated(format!(
                "the header needs {hlen} bytes but only {} follow the length field",
                len - 8
            )));
        }
        let text = &bytes[8..8 + hlen as usize];
        let head: Value = serde_json::from_slice(text).map_err(|e| {
            // A damaged header of one of ours still names the format.
            if text.windows(15).any(|w| w == br#""format":"ffrb""#) {
                corrupt(format!("the header is not valid JSON ({e})"))
            } else {
                not_body(format!("the header is not valid JSON ({e})"))
            }
        })?;
        let head = head
            .as_object()
            .ok_or_else(|| not_body("the header is not a JSON object".into()))?;
        let meta = match head.get("__metadata__") {
            Some(Value::Object(m)) => m.clone(),
            _ => {
                return Err(not_body(
                    "safetensors file without __metadata__ (no ffrb format name)".into(),
                ))
            }
        };
        match meta.get("format").and_then(Value::as_str) {
            Some(FORMAT) => {}
            Some(other) => {
                return Err(not_body(format!(
                    "safetensors file of format '{other}', expected '{FORMAT}'"
                )))
            }
            None => {
                return Err(not_body(format!(
                    "safetensors file without format = \"{FORMAT}\""
                )))
            }
        }
        let version = meta
            .get("format_version")
            .and_then(Value::as_str)
            .and_then(|v| v.trim().parse::<u64>().ok())
            .ok_or_else(|| {
                corrupt("__metadata__.format_version is missing or not an integer".into())
            })?;
        if version > FORMAT_VERSION {
            return Err(BodyError::NewerVersion {
                path: path.to_path_buf(),
                version,
                supported: FORMAT_VERSION,
            });
        }
        if version == 0 {
            return Err(corrupt("format_version 0 does not exist".into()));
        }
        // Data extent announced by the header, before the crate's own checks.
        let mut end = 0u64;
        for (name, info) in head.iter().filter(|(k, _)| *k != "__metadata__") {
            let off = info
                .get("data_offsets")
                .and_then(Value::as_array)
                .filter(|a| a.len() == 2)
                .and_then(|a| Some((a[0].as_u64()?, a[1].as_u64()?)))
                .ok_or_else(|| corrupt(format!("tensor '{name}' has no valid data_offsets")))?;
            end = end.max(off.1);
        }
        let have = len - 8 - hlen;
        if end > have {
            return Err(truncated(format!(
                "the header announces {end} bytes of tensor data but the file holds {have} (file size {len})"
            )));
        }
        if end < have {
            return Err(corrupt(format!(
                "{} unexpected bytes after the last tensor",
                have - end
            )));
        }
        let st = safetensors::SafeTensors::deserialize(bytes)
            .map_err(|e| corrupt(format!("invalid container: {e}")))?;
        Ok(Reader { path, st, meta })
    }

    /// The raw bytes of tensor `name`, checked for dtype and shape.
    fn raw(&self, name: &str, dtype: Dtype, shape: &[usize]) -> Result<&'a [u8], BodyError> {
        let t = self
            .st
            .tensor(name)
            .map_err(|_| self.corrupt(format!("tensor '{name}' is missing")))?;
        let want = match dtype {
            Dtype::F64 => safetensors::Dtype::F64,
            Dtype::I64 => safetensors::Dtype::I64,
        };
        if t.dtype() != want {
            return Err(self.corrupt(format!(
                "tensor '{name}' has dtype {:?}, expected {}",
                t.dtype(),
                dtype.name()
            )));
        }
        if t.shape() != shape {
            return Err(self.corrupt(format!(
                "tensor '{name}' has shape {:?}, expected {shape:?}",
                t.shape()
            )));
        }
        Ok(t.data())
    }

    fn f64s(&self, name: &str, shape: &[usize]) -> Result<Vec<f64>, BodyError> {
        let v: Vec<f64> = self
            .raw(name, Dtype::F64, shape)?
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(self.corrupt(format!(
                "tensor '{name}' holds a non-finite value at flat index {i}"
            )));
        }
        Ok(v)
    }

    fn i64s(&self, name: &str, shape: &[usize]) -> Result<Vec<i64>, BodyError> {
        Ok(self
            .raw(name, Dtype::I64, shape)?
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }

    fn mat(&self, name: &str, r: usize, c: usize) -> Result<Mat<f64>, BodyError> {
        let v = self.f64s(name, &[r, c])?;
        Ok(Mat::from_fn(r, c, |i, j| v[i * c + j]))
    }

    fn body(self) -> Result<Body, BodyError> {
        let doc_text = self
            .meta
            .get("ffrb")
            .and_then(Value::as_str)
            .ok_or_else(|| self.corrupt("__metadata__ has no 'ffrb' header document"))?;
        let doc: Value = serde_json::from_str(doc_text)
            .map_err(|e| self.corrupt(format!("the ffrb header is not valid JSON ({e})")))?;
        let (metadata, layout) = header::parse(&doc).map_err(|e| self.corrupt(e))?;
        let Layout {
            mode_count: m,
            interfaces: names,
            full,
        } = layout;
        let mass = self.f64s("invariants/mass", &[])?[0];
        if mass <= 0.0 {
            return Err(self.corrupt(format!("mass {mass} is not positive")));
        }
        let fm = self.f64s("invariants/first_moment", &[3])?;
        let sm = self.f64s("invariants/second_moment", &[3, 3])?;
        let ikl = self.f64s("invariants/I_kl", &[3, 3, m])?;
        let skl = self.f64s("invariants/S_kl", &[3, 3, m, m])?;
        let invariants = Invariants {
            mass,
            first_moment: [fm[0], fm[1], fm[2]],
            second_moment: std::array::from_fn(|k| std::array::from_fn(|l| sm[3 * k + l])),
            s_bar: self.mat("invariants/S_bar", 3, m)?,
            s_kl: std::array::from_fn(|kl| Mat::from_fn(m, m, |i, j| skl[(kl * m + i) * m + j])),
            i_kl: std::array::from_fn(|kl| ikl[kl * m..(kl + 1) * m].to_vec()),
            m_ff: self.mat("invariants/m_ff", m, m)?,
            k_ff: self.mat("invariants/K_ff", m, m)?,
            d_ff: self.mat("invariants/D_ff", m, m)?,
        };
        let mut interfaces = Vec::with_capacity(names.len());
        for (name, coupling) in names {
            let p = format!("interfaces/{name}");
            let pos = self.f64s(&format!("{p}/position"), &[3])?;
            interfaces.push(Interface {
                translation: self.mat(&format!("{p}/translation"), 3, m)?,
                rotation: self.mat(&format!("{p}/rotation"), 3, m)?,
                position: [pos[0], pos[1], pos[2]],
                coupling,
                name,
            });
        }
        let full_modes = match full {
            None => None,
            Some(f) => Some(self.full_modes(&f, m)?),
        };
        Ok(Body {
            metadata,
            invariants,
            interfaces,
            full_modes,
        })
    }

    fn full_modes(&self, f: &FullLayout, m: usize) -> Result<FullModes, BodyError> {
        let n = f.node_count;
        let tags = self.i64s("modes/node_tags", &[n])?;
        if let Some(t) = tags.iter().find(|&&t| t < 0) {
            return Err(self.corrupt(format!("negative node tag {t}")));
        }
        let pos = self.f64s("modes/positions", &[n, 3])?;
        let full = self.f64s("modes/full", &[n, 3, m])?;
        let lumped_mass = self.f64s("modes/lumped_mass", &[n])?;
        let mut elements = Vec::with_capacity(f.blocks.len());
        for &(kind, count) in &f.blocks {
            let p = format!("mesh/elements/{}", kind.name());
            let conn = self.i64s(&format!("{p}/connectivity"), &[count, kind.node_count()])?;
            if let Some(bad) = conn.iter().find(|&&i| i < 0 || i as u64 >= n as u64) {
                return Err(self.corrupt(format!(
                    "{kind} connectivity refers to node index {bad} of {n}"
                )));
            }
            let etags = self.i64s(&format!("{p}/tags"), &[count])?;
            if let Some(t) = etags.iter().find(|&&t| t < 0) {
                return Err(self.corrupt(format!("negative element tag {t}")));
            }
            elements.push(ElementSet {
                kind,
                tags: etags.into_iter().map(|t| t as u64).collect(),
                connectivity: conn.into_iter().map(|i| i as usize).collect(),
            });
        }
        Ok(FullModes {
            node_tags: tags.into_iter().map(|t| t as u64).collect(),
            positions: pos.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            modes: Mat::from_fn(3 * n, m, |r, j| full[r * m + j]),
            elements,
            lumped_mass,
        })
    }
}
