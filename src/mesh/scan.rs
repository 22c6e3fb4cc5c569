//! A byte cursor over a gmsh file.
//!
//! The cursor reads whitespace-separated ASCII tokens (tracking the 1-based
//! line number) and fixed-size binary values (tracking the byte offset), and
//! knows the gmsh section structure `$Name` ... `$EndName`. Every failure is
//! a [`MeshError`] naming the file, the place ([`Location::Line`] in ASCII
//! files, [`Location::Byte`] once binary data has been announced by
//! `$MeshFormat`) and what was expected. Nothing here panics on any input.

use super::error::{Location, MeshError};
use std::path::Path;
use std::str::FromStr;

/// A section header `$Name` and where it started.
#[derive(Clone, Debug)]
pub(super) struct Section<'a> {
    /// The name without the `$` (`Nodes`, `Elements`, ...).
    pub name: &'a str,
    /// Location of the `$Name` line.
    pub loc: Location,
}

/// Cursor over the bytes of a mesh file.
pub(super) struct Scanner<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    /// 1-based line number at `pos` (meaningful in ASCII files).
    line: usize,
    /// Locations are byte offsets (binary file).
    binary: bool,
    /// Binary values are big-endian (byte-swapped against this machine's
    /// little-endian reading).
    swap: bool,
}

fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// Printable excerpt of a token for messages (at most 40 characters).
pub(super) fn show(bytes: &[u8]) -> String {
    let mut s = String::new();
    for (i, &b) in bytes.iter().enumerate() {
        if i == 40 {
            s.push_str("...");
            break;
        }
        if b.is_ascii_graphic() || b == b' ' {
            s.push(b as char);
        } else {
            s.push_str(&format!("\\x{b:02x}"));
        }
    }
    s
}

impl<'a> Scanner<'a> {
    /// A cursor at the start of `data`; `path` is used in messages.
    pub fn new(path: &'a Path, data: &'a [u8]) -> Self {
        let mut s = Scanner {
            path,
            data,
            pos: 0,
            line: 1,
            binary: false,
            swap: false,
        };
        // A UTF-8 byte order mark written by some editors.
        if data.starts_with(&[0xef, 0xbb, 0xbf]) {
            s.pos = 3;
        }
        s
    }

    /// The file name used in messages.
    pub fn path(&self) -> &'a Path {
        self.path
    }

    /// Bytes left after the cursor.
    pub fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }

    /// From now on, report byte offsets and read binary values in the given
    /// byte order (`swap`: the file is big-endian).
    pub fn set_binary(&mut self, swap: bool) {
        self.binary = true;
        self.swap = swap;
    }

    /// True once the file has been declared binary.
    pub fn is_binary(&self) -> bool {
        self.binary
    }

    /// True when the binary values of the file are big-endian.
    pub fn is_swapped(&self) -> bool {
        self.swap
    }

    /// Current location: line (ASCII) or byte offset (binary).
    pub fn loc(&self) -> Location {
        if self.binary {
            Location::Byte(self.pos)
        } else {
            Location::Line(self.line)
        }
    }

    /// An error at the current location.
    pub fn error(&self, msg: impl Into<String>) -> MeshError {
        MeshError::new(self.path, self.loc(), msg)
    }

    /// An error at `loc`.
    pub fn error_at(&self, loc: Location, msg: impl Into<String>) -> MeshError {
        MeshError::new(self.path, loc, msg)
    }

    /// Skips ASCII whitespace, counting lines.
    pub fn skip_ws(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            if !is_ws(b) {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The next non-whitespace byte, without consuming it (whitespace is).
    pub fn peek_nonspace(&mut self) -> Option<u8> {
        self.skip_ws();
        self.data.get(self.pos).copied()
    }

    /// In ASCII files: fails with `msg()` when the next token is a section
    /// keyword (`$...`) or the file ends, i.e. when data announced by a count
    /// is missing. Does nothing in binary files.
    pub fn expect_data(&mut self, msg: impl FnOnce() -> String) -> Result<(), MeshError> {
        if self.binary {
            return Ok(());
        }
        match self.peek_nonspace() {
            None => Err(self.error(format!("{}; the file ends here", msg()))),
            Some(b'$') => {
                let loc = self.loc();
                let tok = self.peek_token();
                Err(self.error_at(loc, format!("{}; found '{}'", msg(), show(tok))))
            }
            Some(_) => Ok(()),
        }
    }

    fn peek_token(&self) -> &'a [u8] {
        let rest = self.data.get(self.pos..).unwrap_or(&[]);
        let n = rest.iter().position(|&b| is_ws(b)).unwrap_or(rest.len());
        &rest[..n]
    }

    /// The next whitespace-separated token and its location.
    pub fn token(&mut self, what: &str) -> Result<(&'a [u8], Location), MeshError> {
        self.skip_ws();
        let loc = self.loc();
        let tok = self.peek_token();
        if tok.is_empty() {
            return Err(self.error(format!("unexpected end of file; expected {what}")));
        }
        self.pos += tok.len();
        Ok((tok, loc))
    }

    /// Parses the next token as a `T` (an integer or a float).
    pub fn parse<T: FromStr>(&mut self, what: &str) -> Result<T, MeshError> {
        let (tok, loc) = self.token(what)?;
        std::str::from_utf8(tok)
            .ok()
            .and_then(|s| s.parse::<T>().ok())
            .ok_or_else(|| self.error_at(loc, format!("expected {what}, found '{}'", show(tok))))
    }

    /// A physical-group name: a `"quoted string"` (spaces allowed, on one
    /// line) or, for hand-written files, a bare token.
    pub fn name(&mut self, what: &str) -> Result<String, MeshError> {
        self.skip_ws();
        let loc = self.loc();
        let rest = self.data.get(self.pos..).unwrap_or(&[]);
        if rest.first() != Some(&b'"') {
            let (tok, _) = self.token(what)?;
            return Ok(String::from_utf8_lossy(tok).into_owned());
        }
        let body = &rest[1..];
        match body.iter().position(|&b| b == b'"' || b == b'\n') {
            Some(n) if body[n] == b'"' => {
                self.pos += n + 2;
                Ok(String::from_utf8_lossy(&body[..n]).into_owned())
            }
            _ => Err(self.error_at(loc, format!("unterminated quoted string: expected {what}"))),
        }
    }

    /// Reads the rest of the current line (without the newline) and moves to
    /// the start of the next line.
    pub fn rest_of_line(&mut self) -> &'a [u8] {
        let rest = self.data.get(self.pos..).unwrap_or(&[]);
        let n = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        self.pos += n;
        if self.pos < self.data.len() {
            self.pos += 1;
            self.line += 1;
        }
        let line = &rest[..n];
        line.strip_suffix(b"\r").unwrap_or(line)
    }

    /// Consumes spaces and the newline that ends an ASCII line after which
    /// binary data follows. Anything else on the line is an error.
    pub fn end_line(&mut self, after: &str) -> Result<(), MeshError> {
        let loc = self.loc();
        let rest = self.rest_of_line();
        if rest.iter().all(|&b| is_ws(b)) {
            Ok(())
        } else {
            Err(self.error_at(
                loc,
                format!(
                    "expected the end of the line after {after}, found '{}'",
                    show(rest)
                ),
            ))
        }
    }

    /// `n` raw bytes.
    pub fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8], MeshError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        match end {
            Some(end) => {
                let b = &self.data[self.pos..end];
                self.pos = end;
                Ok(b)
            }
            None => Err(self.error(format!(
                "truncated binary data: expected {what} ({n} bytes), but the file ends at byte {}",
                self.data.len()
            ))),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], MeshError> {
        let b = self.bytes(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        if self.swap {
            a.reverse();
        }
        Ok(a)
    }

    /// A binary 4-byte signed integer.
    pub fn bin_i32(&mut self, what: &str) -> Result<i32, MeshError> {
        self.array::<4>(what).map(i32::from_le_bytes)
    }

    /// A binary 8-byte unsigned integer (gmsh `size_t` with data-size 8).
    pub fn bin_u64(&mut self, what: &str) -> Result<u64, MeshError> {
        self.array::<8>(what).map(u64::from_le_bytes)
    }

    /// A binary 8-byte float.
    pub fn bin_f64(&mut self, what: &str) -> Result<f64, MeshError> {
        self.array::<8>(what).map(f64::from_le_bytes)
    }

    /// A gmsh `int`: 4 binary bytes, or an ASCII token.
    pub fn int(&mut self, what: &str) -> Result<i32, MeshError> {
        if self.binary {
            self.bin_i32(what)
        } else {
            self.parse(what)
        }
    }

    /// A gmsh `size_t`: 8 binary bytes, or an ASCII token.
    pub fn size(&mut self, what: &str) -> Result<u64, MeshError> {
        if self.binary {
            self.bin_u64(what)
        } else {
            self.parse(what)
        }
    }

    /// A gmsh `double`: 8 binary bytes, or an ASCII token.
    pub fn double(&mut self, what: &str) -> Result<f64, MeshError> {
        if self.binary {
            self.bin_f64(what)
        } else {
            self.parse(what)
        }
    }

    /// Checks that `count` items, each taking at least `ascii_bytes` bytes in
    /// an ASCII file or exactly `binary_bytes` in a binary file, can fit in
    /// the rest of the file, and returns the count as `usize`. This guards
    /// every allocation sized by a count read from the file.
    pub fn check_count(
        &self,
        count: u64,
        ascii_bytes: usize,
        binary_bytes: usize,
        what: &str,
    ) -> Result<usize, MeshError> {
        let each = if self.binary {
            binary_bytes
        } else {
            ascii_bytes
        }
        .max(1);
        let need = usize::try_from(count)
            .ok()
            .and_then(|c| c.checked_mul(each));
        match need {
            Some(need) if need <= self.remaining() => Ok(count as usize),
            _ => Err(self.error(format!(
                "the file announces {count} {what}, but only {} bytes remain \
                 (each needs at least {each}): the count is wrong or the file is truncated",
                self.remaining()
            ))),
        }
    }

    /// The next section header, or `None` at the end of the file.
    pub fn next_section(&mut self) -> Result<Option<Section<'a>>, MeshError> {
        self.skip_ws();
        let loc = self.loc();
        if self.remaining() == 0 {
            return Ok(None);
        }
        let line = self.rest_of_line();
        let tok = line.split(|&b| is_ws(b)).next().unwrap_or(&[]);
        let name = tok
            .strip_prefix(b"$")
            .filter(|n| !n.is_empty() && !n.starts_with(b"End"))
            .and_then(|n| std::str::from_utf8(n).ok());
        match name {
            Some(name) => Ok(Some(Section { name, loc })),
            None => Err(self.error_at(
                loc,
                format!(
                    "expected a section header such as '$Nodes', found '{}'",
                    show(line)
                ),
            )),
        }
    }

    /// Expects the `$EndName` line closing `sec`; `after` describes what was
    /// read (for the message when something else is found).
    pub fn end_section(&mut self, sec: &Section<'_>, after: &str) -> Result<(), MeshError> {
        self.skip_ws();
        let loc = self.loc();
        let tok = self.peek_token();
        let want = format!("$End{}", sec.name);
        if tok == want.as_bytes() {
            self.rest_of_line();
            return Ok(());
        }
        let found = if tok.is_empty() {
            "the end of the file".to_string()
        } else {
            format!("'{}'", show(tok))
        };
        Err(self.error_at(
            loc,
            format!(
                "expected '{want}' after {after} (section ${} started{}), found {found}",
                sec.name,
                describe(sec.loc)
            ),
        ))
    }

    /// Skips a section up to and including its `$EndName` line (also over
    /// binary data) and returns the warning to record.
    pub fn skip_section(&mut self, sec: &Section<'_>) -> Result<String, MeshError> {
        let want = format!("$End{}", sec.name);
        let w = want.as_bytes();
        let start = self.pos;
        let mut i = start;
        while let Some(off) = find(self.data.get(i..).unwrap_or(&[]), w) {
            let at = i + off;
            let line_start = at == 0 || self.data.get(at - 1) == Some(&b'\n');
            let after = self.data.get(at + w.len()).copied();
            if line_start && after.is_none_or(is_ws) {
                if !self.binary {
                    self.line += self.data[start..at].iter().filter(|&&b| b == b'\n').count();
                }
                self.pos = at;
                self.rest_of_line();
                return Ok(format!(
                    "skipped section ${} (not used by this reader){}",
                    sec.name,
                    describe(sec.loc)
                ));
            }
            i = at + 1;
        }
        Err(self.error_at(
            sec.loc,
            format!(
                "section ${} is not closed: no '{want}' line until the end of the file",
                sec.name
            ),
        ))
    }
}

/// " at line N" / " at byte offset N" for messages.
pub(super) fn describe(loc: Location) -> String {
    match loc {
        Location::Line(l) => format!(" at line {l}"),
        Location::Byte(b) => format!(" at byte offset {b}"),
        Location::None => String::new(),
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    if needle.is_empty() || hay.len() < needle.len() {
        return None;
    }
    hay.windows(needle.len()).position(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_and_lines() {
        let p = Path::new("t.msh");
        let mut s = Scanner::new(p, b"$A\n 12 x\n3.5\n$EndA\n");
        let sec = s.next_section().unwrap().unwrap();
        assert_eq!(sec.name, "A");
        assert_eq!(s.parse::<u64>("n").unwrap(), 12);
        let e = s.parse::<u64>("a count").unwrap_err();
        assert_eq!(e.location, Location::Line(2));
        assert!(e.to_string().contains("expected a count, found 'x'"), "{e}");
        assert_eq!(s.parse::<f64>("x").unwrap(), 3.5);
        s.end_section(&sec, "data").unwrap();
        assert!(s.next_section().unwrap().is_none());
    }

    #[test]
    fn binary_values_and_truncation() {
        let p = Path::new("t.msh");
        let mut d = 7i32.to_le_bytes().to_vec();
        d.extend_from_slice(&2.5f64.to_be_bytes());
        d.push(1);
        let mut s = Scanner::new(p, &d);
        s.set_binary(false);
        assert_eq!(s.bin_i32("i").unwrap(), 7);
        s.set_binary(true);
        assert_eq!(s.bin_f64("f").unwrap(), 2.5);
        let e = s.bin_u64("a node tag").unwrap_err();
        assert_eq!(e.location, Location::Byte(12));
        assert!(e.to_string().contains("truncated"), "{e}");
    }

    #[test]
    fn skip_unknown_section() {
        let p = Path::new("t.msh");
        let data = b"$Periodic\n1\n$EndPeriodicX\n$EndPeriodic\n$Nodes\n";
        let mut s = Scanner::new(p, data);
        let sec = s.next_section().unwrap().unwrap();
        let w = s.skip_section(&sec).unwrap();
        assert!(w.contains("$Periodic"));
        let n = s.next_section().unwrap().unwrap();
        assert_eq!(n.name, "Nodes");
        assert_eq!(n.loc, Location::Line(5));
        let mut s = Scanner::new(p, b"$Periodic\n1\n");
        let sec = s.next_section().unwrap().unwrap();
        assert!(s
            .skip_section(&sec)
            .unwrap_err()
            .to_string()
            .contains("not closed"));
    }

    #[test]
    fn huge_count_is_rejected() {
        let p = Path::new("t.msh");
        let s = Scanner::new(p, b"1 2 3");
        assert!(s
            .check_count(1_000_000_000_000_000, 8, 32, "nodes")
            .is_err());
        assert!(s.check_count(u64::MAX, 8, 32, "nodes").is_err());
        assert_eq!(s.check_count(2, 2, 32, "nodes").unwrap(), 2);
    }
}
