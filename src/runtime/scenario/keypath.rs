//! Key paths (`joint[0].a.interface`) of positions in a TOML text, for
//! error messages: toml reports a byte span, the user wants the key.

use std::collections::HashMap;

/// Dotted key path of the TOML element at byte `offset` (headers `[a]`,
/// `[[a]]` counted as `a[i]`, keys, inline tables and array indices).
///
/// A scan of the text up to `offset` that follows table headers, keys and
/// the open inline tables and arrays of the value being read (comments and
/// strings skipped), then the path of where it stopped.
pub fn key_path_at(text: &str, offset: usize) -> String {
    let b = text.as_bytes();
    let mut s = Scan::new();
    let mut i = 0;
    while i < b.len() && i < offset {
        let c = b[i];
        match c {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                i = s.string(b, i);
                continue;
            }
            b'\n' => {
                s.newline();
                i += 1;
                continue;
            }
            b'[' if s.at_line_start && s.stack.is_empty() => {
                let j = s.table_header(b, i);
                if offset < j {
                    return s.header.join(".");
                }
                i = j;
                continue;
            }
            b'{' | b'[' => {
                s.stack.push((s.key.take(), c == b'[', 0));
                i += 1;
            }
            b'}' | b']' => {
                s.stack.pop();
                i += 1;
            }
            b',' => {
                if let Some(top) = s.stack.last_mut() {
                    if top.1 {
                        top.2 += 1;
                    }
                }
                s.key = None;
                i += 1;
            }
            b'=' => {
                i += 1;
            }
            c if c.is_ascii_alphanumeric() || c == b'_' || c == b'-' => {
                i = s.bare_key(b, i);
                continue;
            }
            _ => {
                i += 1;
            }
        }
        s.at_line_start = false;
    }
    s.path(text, offset)
}

/// Where the scan of [`key_path_at`] is.
struct Scan {
    /// The current table header: `[a.b]` as `a`, `b`; `[[a]]` as `a[i]`.
    header: Vec<String>,
    /// `[[name]]` headers seen so far, per name.
    counts: HashMap<String, usize>,
    /// Open `{` / `[` inside values: (key before it, is_array, index).
    stack: Vec<(Option<String>, bool, usize)>,
    /// The key whose value is being read.
    key: Option<String>,
    /// The key of the current line outside inline tables and arrays.
    line_keys: Vec<String>,
    /// Nothing but blanks read on the current line yet.
    at_line_start: bool,
}

impl Scan {
    /// At the start of the text.
    fn new() -> Self {
        Scan {
            header: Vec::new(),
            counts: HashMap::new(),
            stack: Vec::new(),
            key: None,
            line_keys: Vec::new(),
            at_line_start: true,
        }
    }

    /// A string starting at `i` (quote `b[i]`, triple-quoted or not);
    /// returns the index after it. A single-line string followed by `=` is
    /// a quoted key.
    fn string(&mut self, b: &[u8], mut i: usize) -> usize {
        let c = b[i];
        let triple = i + 2 < b.len() && b[i + 1] == c && b[i + 2] == c;
        if triple {
            i += 3;
            while i + 2 < b.len() && !(b[i] == c && b[i + 1] == c && b[i + 2] == c) {
                i += 1;
            }
            return i + 3;
        }
        let start = i + 1;
        i += 1;
        while i < b.len() && b[i] != c && b[i] != b'\n' {
            if c == b'"' && b[i] == b'\\' {
                i += 1;
            }
            i += 1;
        }
        // A quoted key: keep it as the pending key candidate.
        let s = String::from_utf8_lossy(&b[start..i.min(b.len())]).to_string();
        i += 1;
        if followed_by_equals(b, i) {
            self.key = Some(s);
        }
        self.at_line_start = false;
        i
    }

    /// A line break: outside inline tables and arrays, the line's key ends.
    fn newline(&mut self) {
        if self.stack.is_empty() {
            self.key = None;
            self.line_keys.clear();
        }
        self.at_line_start = true;
    }

    /// A table header `[a.b]` or `[[a]]` at `i`; returns the end of its line.
    fn table_header(&mut self, b: &[u8], i: usize) -> usize {
        let double = i + 1 < b.len() && b[i + 1] == b'[';
        let start = i + if double { 2 } else { 1 };
        let mut j = start;
        while j < b.len() && b[j] != b']' && b[j] != b'\n' {
            j += 1;
        }
        let name = String::from_utf8_lossy(&b[start..j]).trim().to_string();
        self.header = if double {
            let n = self.counts.entry(name.clone()).or_insert(0);
            *n += 1;
            vec![format!("{name}[{}]", *n - 1)]
        } else {
            name.split('.').map(|s| s.trim().to_string()).collect()
        };
        while j < b.len() && b[j] != b'\n' {
            j += 1;
        }
        j
    }

    /// A bare word at `i` (a key when `=` follows); returns its end.
    fn bare_key(&mut self, b: &[u8], mut i: usize) -> usize {
        let start = i;
        while i < b.len()
            && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'-' || b[i] == b'.')
        {
            i += 1;
        }
        if followed_by_equals(b, i) {
            self.key = Some(String::from_utf8_lossy(&b[start..i]).to_string());
            if self.stack.is_empty() {
                self.line_keys = vec![self.key.clone().unwrap_or_default()];
            }
        }
        self.at_line_start = false;
        i
    }

    /// The key path where the scan stopped: a table header at `offset`
    /// itself, else the header, the line's key and the keys and indices of
    /// the open inline tables and arrays.
    fn path(self, text: &str, offset: usize) -> String {
        let b = text.as_bytes();
        if self.stack.is_empty() && self.at_line_start && b.get(offset) == Some(&b'[') {
            // The span is a table header itself (e.g. "missing field").
            let double = b.get(offset + 1) == Some(&b'[');
            let start = offset + if double { 2 } else { 1 };
            let end = text[start..].find(']').map_or(text.len(), |e| start + e);
            let name = text[start..end].trim().to_string();
            return if double {
                format!("{name}[{}]", self.counts.get(&name).copied().unwrap_or(0))
            } else {
                name
            };
        }
        let mut path = self.header;
        if self.stack.is_empty() {
            path.extend(self.line_keys.iter().cloned());
        }
        for (k, is_array, idx) in &self.stack {
            if let Some(k) = k {
                path.push(k.clone());
            }
            if *is_array {
                if let Some(last) = path.last_mut() {
                    last.push_str(&format!("[{idx}]"));
                }
            }
        }
        if !self.stack.is_empty() {
            if let Some(k) = self.key {
                path.push(k);
            }
        }
        path.join(".")
    }
}

/// Only blanks between `i` and an `=`.
fn followed_by_equals(b: &[u8], i: usize) -> bool {
    let mut j = i;
    while j < b.len() && (b[j] == b' ' || b[j] == b'\t') {
        j += 1;
    }
    j < b.len() && b[j] == b'='
}

/// 1-based line and column (in characters) of byte `offset`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::key_path_at;

    #[test]
    fn key_paths() {
        let t = "[simulation]\nstep = 'a'\n[[body]]\nname='x'\n[[body]]\nname = 'y'\norientation = { axis = [1, 2], angle = 0 }\n[output]\nsensors = [\n { type = 'position' },\n { type = 'energy', body = 3 },\n]\n";
        let at = |s: &str| key_path_at(t, t.find(s).unwrap());
        assert_eq!(at("[simulation]"), "simulation");
        assert_eq!(at("'a'"), "simulation.step");
        assert_eq!(at("[[body]]\nname = 'y'"), "body[1]");
        assert_eq!(at("'y'"), "body[1].name");
        assert_eq!(at("[1, 2]"), "body[1].orientation.axis");
        assert_eq!(at("3 }"), "output.sensors[1].body");
    }
}
