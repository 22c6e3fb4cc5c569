//! Reading a body file: the container checks ([`super::container`]), the content digests
//! ([`super::integrity`]), the tensors against the header layout and the
//! semantic checks ([`super::check`]). See [`super::file`] for the layout.

use super::check;
use super::container::header_metadata;
use super::header::{self, FullLayout, Layout, STIFFENING_VERSION};
use super::integrity::{self, FileInfo, LoadOptions};
use super::types::{
    Body, ElementSet, FullModes, Interface, Invariants, LoadCase, Stiffening, StiffeningCase,
};
use super::BodyError;
use faer::Mat;
use serde_json::Value;
use std::path::Path;

/// Element types of the tensors.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Dtype {
    F64,
    I64,
}

impl Dtype {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Dtype::F64 => "F64",
            Dtype::I64 => "I64",
        }
    }
}

/// Reads body-file `bytes`; `path` names the file in errors.
pub(crate) fn read(
    bytes: &[u8],
    path: &Path,
    opts: LoadOptions,
) -> Result<(Body, FileInfo), BodyError> {
    let reader = Reader::new(bytes, path, opts)?;
    let info = reader.info;
    Ok((reader.body()?, info))
}

/// A checked view of the container.
struct Reader<'a> {
    path: &'a Path,
    st: safetensors::SafeTensors<'a>,
    /// The `ffrb` header document text.
    doc: String,
    info: FileInfo,
    /// The header's counts that tensor shapes follow, for messages.
    counts: String,
}

impl<'a> Reader<'a> {
    fn corrupt(&self, reason: impl Into<String>) -> BodyError {
        BodyError::Corrupt {
            path: self.path.to_path_buf(),
            reason: reason.into(),
        }
    }

    fn new(bytes: &'a [u8], path: &'a Path, opts: LoadOptions) -> Result<Reader<'a>, BodyError> {
        let (meta, version) = header_metadata(bytes, path)?;
        let corrupt = |reason: String| BodyError::Corrupt {
            path: path.to_path_buf(),
            reason,
        };
        let st = safetensors::SafeTensors::deserialize(bytes)
            .map_err(|e| corrupt(format!("invalid container: {e}")))?;
        let doc = match meta.get("ffrb").and_then(Value::as_str) {
            Some(d) => d.to_string(),
            None => return Err(corrupt("__metadata__ has no 'ffrb' header document".into())),
        };
        let mut names = st.names();
        names.sort_unstable();
        let mut data = Vec::with_capacity(names.len());
        for name in names {
            let t = st
                .tensor(name)
                .map_err(|e| corrupt(format!("tensor '{name}': {e}")))?;
            data.push((name, t.data()));
        }
        let integrity = integrity::verify(path, version, &meta, &doc, &data, opts)?;
        Ok(Reader {
            path,
            st,
            doc,
            info: FileInfo {
                format_version: version,
                integrity,
            },
            counts: String::new(),
        })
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
                "tensor '{name}' has shape {:?}, expected {shape:?}{}",
                t.shape(),
                self.counts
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
        check::finite(name, v.iter().copied()).map_err(|e| self.corrupt(e))?;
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

    /// The body, with the semantic checks ([`check::invariants`]).
    fn body(mut self) -> Result<Body, BodyError> {
        let doc: Value = serde_json::from_str(&self.doc)
            .map_err(|e| self.corrupt(format!("the ffrb header is not valid JSON ({e})")))?;
        // the document's copy of the version is covered by its digest
        let version = self.info.format_version;
        match doc.get("format_version").and_then(Value::as_u64) {
            Some(v) if v == version => {}
            other => {
                return Err(self.corrupt(format!(
                    "__metadata__.format_version is {version}, but the header document's \
                     format_version is {}",
                    other.map_or("missing".to_string(), |v| v.to_string())
                )))
            }
        }
        let (metadata, layout) = header::parse(&doc).map_err(|e| self.corrupt(e))?;
        let Layout {
            mode_count: m,
            interfaces: names,
            full,
        } = layout;
        self.counts = match &full {
            None => format!(" (mode_count {m} in the header)"),
            Some(f) => format!(
                " (mode_count {m}, node_count {} in the header)",
                f.node_count
            ),
        };
        let mass = self.f64s("invariants/mass", &[])?[0];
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
        check::invariants(&invariants).map_err(|e| self.corrupt(e))?;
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
        let stiffening = if self.info.format_version >= STIFFENING_VERSION {
            let cases = header::stiffening_cases(&doc).map_err(|e| self.corrupt(e))?;
            let names: Vec<&str> = interfaces.iter().map(|i| i.name.as_str()).collect();
            self.stiffening(cases, &names, m)?
        } else {
            None
        };
        Ok(Body {
            metadata,
            invariants,
            interfaces,
            full_modes,
            stiffening,
        })
    }

    /// The `stiffening/<case>` tensors of the header's `cases` (every one
    /// present, no other), with [`check::stiffening`].
    fn stiffening(
        &self,
        cases: Option<Vec<LoadCase>>,
        interfaces: &[&str],
        m: usize,
    ) -> Result<Option<Stiffening>, BodyError> {
        let listed: Vec<String> = cases
            .iter()
            .flatten()
            .map(|c| format!("stiffening/{}", c.name()))
            .collect();
        let mut names = self.st.names();
        names.sort_unstable();
        if let Some(extra) = names
            .iter()
            .find(|n| n.starts_with("stiffening/") && !listed.iter().any(|l| l == *n))
        {
            return Err(self.corrupt(match cases {
                None => format!(
                    "tensor '{extra}' is in the file, but the header lists no stiffening \
                     cases (stiffening: null)"
                ),
                Some(_) => format!("tensor '{extra}' is not one of the header's stiffening cases"),
            }));
        }
        let Some(cases) = cases else {
            return Ok(None);
        };
        let mut out = Stiffening::default();
        for (load, name) in cases.into_iter().zip(&listed) {
            if !names.contains(&name.as_str()) {
                return Err(self.corrupt(format!(
                    "tensor '{name}' is missing (the header lists stiffening case '{}')",
                    load.name()
                )));
            }
            let matrix = self.mat(name, m, m)?;
            out.cases.push(StiffeningCase { load, matrix });
        }
        check::stiffening(&out, interfaces, m).map_err(|e| self.corrupt(e))?;
        Ok(Some(out))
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
