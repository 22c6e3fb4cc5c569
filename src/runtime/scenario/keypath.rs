//! Key paths (`joint[0].a.interface`) of positions in a TOML text, for
//! error messages: toml reports a byte span, the user wants the key.

/// Dotted key path of the TOML element at byte `offset` (headers `[a]`,
/// `[[a]]` counted as `a[i]`, keys, inline tables and array indices).
pub fn key_path_at(text: &str, offset: usize) -> String {
    let mut header: Vec<String> = Vec::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    // Stack of open `{` / `[` inside values: (key before it, is_array, index).
    let mut stack: Vec<(Option<String>, bool, usize)> = Vec::new();
    let mut key: Option<String> = None;
    let mut line_keys: Vec<String> = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    let mut at_line_start = true;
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
                let triple = i + 2 < b.len() && b[i + 1] == c && b[i + 2] == c;
                if triple {
                    i += 3;
                    while i + 2 < b.len() && !(b[i] == c && b[i + 1] == c && b[i + 2] == c) {
                        i += 1;
                    }
                    i += 3;
                } else {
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
                    let mut j = i;
                    while j < b.len() && (b[j] == b' ' || b[j] == b'\t') {
                        j += 1;
                    }
                    if j < b.len() && b[j] == b'=' {
                        key = Some(s);
                    }
                    at_line_start = false;
                }
                continue;
            }
            b'\n' => {
                if stack.is_empty() {
                    key = None;
                    line_keys.clear();
                }
                at_line_start = true;
                i += 1;
                continue;
            }
            b'[' if at_line_start && stack.is_empty() => {
                let double = i + 1 < b.len() && b[i + 1] == b'[';
                let start = i + if double { 2 } else { 1 };
                let mut j = start;
                while j < b.len() && b[j] != b']' && b[j] != b'\n' {
                    j += 1;
                }
                let name = String::from_utf8_lossy(&b[start..j]).trim().to_string();
                header = if double {
                    let n = counts.entry(name.clone()).or_insert(0);
                    *n += 1;
                    vec![format!("{name}[{}]", *n - 1)]
                } else {
                    name.split('.').map(|s| s.trim().to_string()).collect()
                };
                while j < b.len() && b[j] != b'\n' {
                    j += 1;
                }
                if offset < j {
                    return header.join(".");
                }
                i = j;
                continue;
            }
            b'{' | b'[' => {
                stack.push((key.take(), c == b'[', 0));
                i += 1;
            }
            b'}' | b']' => {
                stack.pop();
                i += 1;
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    if top.1 {
                        top.2 += 1;
                    }
                }
                key = None;
                i += 1;
            }
            b'=' => {
                i += 1;
            }
            c if c.is_ascii_alphanumeric() || c == b'_' || c == b'-' => {
                let start = i;
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric()
                        || b[i] == b'_'
                        || b[i] == b'-'
                        || b[i] == b'.')
                {
                    i += 1;
                }
                let mut j = i;
                while j < b.len() && (b[j] == b' ' || b[j] == b'\t') {
                    j += 1;
                }
                if j < b.len() && b[j] == b'=' {
                    key = Some(String::from_utf8_lossy(&b[start..i]).to_string());
                    if stack.is_empty() {
                        line_keys = vec![key.clone().unwrap_or_default()];
                    }
                }
                at_line_start = false;
                continue;
            }
            _ => {
                i += 1;
            }
        }
        at_line_start = false;
    }
    if stack.is_empty() && at_line_start && b.get(offset) == Some(&b'[') {
        // The span is a table header itself (e.g. "missing field").
        let double = b.get(offset + 1) == Some(&b'[');
        let start = offset + if double { 2 } else { 1 };
        let end = text[start..].find(']').map_or(text.len(), |e| start + e);
        let name = text[start..end].trim().to_string();
        return if double {
            format!("{name}[{}]", counts.get(&name).copied().unwrap_or(0))
        } else {
            name
        };
    }
    let mut path = header;
    if stack.is_empty() {
        path.extend(line_keys.iter().cloned());
    }
    for (k, is_array, idx) in &stack {
        if let Some(k) = k {
            path.push(k.clone());
        }
        if *is_array {
            if let Some(last) = path.last_mut() {
                last.push_str(&format!("[{idx}]"));
            }
        }
    }
    if !stack.is_empty() {
        if let Some(k) = key {
            path.push(k);
        }
    }
    path.join(".")
}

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
