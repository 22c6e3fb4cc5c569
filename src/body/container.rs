//! The container checks of a body file up to its data: the length field,
//! the header JSON, the format name and version, the extent of the data the
//! header announces (see [`super::file`] for the layout).

use super::header::{FORMAT, FORMAT_VERSION};
use super::BodyError;
use serde_json::{Map, Value};
use std::path::Path;

/// Largest JSON header accepted (as the safetensors crate).
const MAX_HEADER: u64 = 100_000_000;

/// The format version of `meta` (a `__metadata__` of the ffrb format).
fn format_version(meta: &Map<String, Value>, path: &Path) -> Result<u64, BodyError> {
    let not_body = |reason: String| BodyError::NotBodyFile {
        path: path.to_path_buf(),
        reason,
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
    let corrupt = |reason: &str| BodyError::Corrupt {
        path: path.to_path_buf(),
        reason: reason.into(),
    };
    let version = meta
        .get("format_version")
        .and_then(Value::as_str)
        .and_then(|v| v.trim().parse::<u64>().ok())
        .ok_or_else(|| corrupt("__metadata__.format_version is missing or not an integer"))?;
    if version > FORMAT_VERSION {
        return Err(BodyError::NewerVersion {
            path: path.to_path_buf(),
            version,
            supported: FORMAT_VERSION,
        });
    }
    if version == 0 {
        return Err(corrupt("format_version 0 does not exist"));
    }
    Ok(version)
}

/// The container checks up to the data (length field, header JSON, format
/// name and version, the data extent): the `__metadata__` map and the format
/// version.
pub(crate) fn header_metadata(
    bytes: &[u8],
    path: &Path,
) -> Result<(Map<String, Value>, u64), BodyError> {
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
    let version = format_version(&meta, path)?;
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
    Ok((meta, version))
}
