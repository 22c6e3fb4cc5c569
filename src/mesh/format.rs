//! The `$MeshFormat` section and the dispatch to the reader of the file's
//! version (`msh22` or `msh41`), which fills a [`RawMesh`].

use super::error::{Location, MeshError};
use super::raw::RawMesh;
use super::scan::{show, Scanner};
use super::{msh22, msh41};
use std::path::Path;

/// Parses a gmsh file: `$MeshFormat`, then the sections of its version.
///
/// `$MeshFormat` holds `version file-type data-size`; file-type 1 (binary)
/// is followed by the binary int `1` that reveals the byte order (both
/// little- and big-endian files are read). Versions 2.2 and 4.1 are
/// supported; data-size must be 8.
pub(super) fn parse(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let mut s = Scanner::new(path, bytes);
    match s.peek_nonspace() {
        None => {
            return Err(MeshError::new(
                path,
                Location::None,
                "the file is empty; expected a gmsh mesh starting with '$MeshFormat'",
            ))
        }
        Some(b'$') => {}
        Some(_) => {
            let loc = s.loc();
            let line = s.rest_of_line();
            return Err(s.error_at(
                loc,
                format!(
                    "not a gmsh mesh file: expected '$MeshFormat', found '{}'",
                    show(line)
                ),
            ));
        }
    }
    let sec = s
        .next_section()?
        .ok_or_else(|| s.error("expected '$MeshFormat'"))?;
    if sec.name != "MeshFormat" {
        return Err(s.error_at(
            sec.loc,
            format!(
                "not a gmsh mesh file: expected '$MeshFormat' first, found '${}'",
                sec.name
            ),
        ));
    }
    let version = read_format_line(&mut s)?;
    s.end_section(&sec, "the format line")?;
    let mut raw = RawMesh::new();
    if s.is_swapped() {
        raw.warnings
            .push("the binary data is big-endian; it was byte-swapped".to_string());
    }
    match version {
        "2.2" => msh22::parse(&mut s, &mut raw)?,
        _ => msh41::parse(&mut s, &mut raw)?,
    }
    Ok(raw)
}

/// The line `version file-type data-size` of `$MeshFormat` (and, for a
/// binary file, the byte-order int after it): returns the version, `"2.2"`
/// or `"4.1"`, and leaves the scanner in the file's encoding.
fn read_format_line(s: &mut Scanner<'_>) -> Result<&'static str, MeshError> {
    let (vtok, vloc) = s.token("the MSH format version")?;
    let v: Option<f64> = std::str::from_utf8(vtok).ok().and_then(|t| t.parse().ok());
    let version = match v {
        Some(2.2) => "2.2",
        Some(4.1) => "4.1",
        _ => {
            return Err(s.error_at(
                vloc,
                format!(
                    "MSH format version '{}' is not supported; supported versions are 2.2 and \
                     4.1 (ASCII or binary): re-export the mesh from gmsh with \
                     Mesh.MshFileVersion = 4.1 (or 2.2)",
                    show(vtok)
                ),
            ))
        }
    };
    let ftype: i32 = s.parse("the file type (0 for ASCII, 1 for binary)")?;
    if ftype != 0 && ftype != 1 {
        return Err(s.error(format!(
            "file type {ftype}: expected 0 (ASCII) or 1 (binary)"
        )));
    }
    let dloc = s.loc();
    let dsize: i32 = s.parse("the data size (8)")?;
    if dsize != 8 {
        return Err(s.error_at(
            dloc,
            format!(
                "data size {dsize} is not supported; expected 8 (bytes of a double and a size_t)"
            ),
        ));
    }
    if ftype == 1 {
        read_byte_order(s)?;
    }
    Ok(version)
}

/// The binary int `1` after the format line of a binary file: its bytes
/// tell the byte order; switches the scanner to binary in that order.
fn read_byte_order(s: &mut Scanner<'_>) -> Result<(), MeshError> {
    s.end_line("the $MeshFormat line")?;
    s.set_binary(false);
    let loc = s.loc();
    let b = s.bytes(4, "the binary int 1 that gives the byte order")?;
    let b4 = [b[0], b[1], b[2], b[3]];
    let swap = if i32::from_le_bytes(b4) == 1 {
        false
    } else if i32::from_be_bytes(b4) == 1 {
        true
    } else {
        return Err(s.error_at(
            loc,
            format!(
                "expected the binary int 1 that gives the byte order, found bytes {}",
                show(b)
            ),
        ));
    };
    s.set_binary(swap);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_line_errors() {
        let p = Path::new("f.msh");
        let e = |t: &str| parse(p, t.as_bytes()).err().unwrap().to_string();
        assert!(e("$MeshFormat\n4.1 2 8\n$EndMeshFormat\n").contains("file type 2"));
        assert!(e("$MeshFormat\n2.2 0 8\n").contains("'$EndMeshFormat'"));
        assert!(e("$MeshFormat\n4.1 1 8\n\x01\x00").contains("truncated"));
        assert!(e("$Nodes\n").contains("expected '$MeshFormat' first, found '$Nodes'"));
        assert!(e("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n").contains("no $Nodes section"));
        assert!(e(" \n\t\n").contains("empty"));
    }
}
