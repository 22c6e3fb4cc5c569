//! Test-only reader of `tests/data/elements/reference.json` (written by
//! `tools/make_element_fixtures.py` from gmsh, meshio and scikit-fem).
//!
//! A minimal JSON parser (objects, arrays, numbers, strings, null, booleans):
//! enough for the fixture, so the tests need neither Python nor serde.

use std::collections::BTreeMap;

/// The fixture text, compiled in.
pub(crate) const REFERENCE_JSON: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/elements/reference.json"
));

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(BTreeMap<String, Json>),
}

impl Json {
    pub(crate) fn get(&self, key: &str) -> &Json {
        match self {
            Json::Obj(m) => m
                .get(key)
                .unwrap_or_else(|| panic!("fixture: no key {key:?}")),
            _ => panic!("fixture: not an object when looking up {key:?}"),
        }
    }
    pub(crate) fn arr(&self) -> &[Json] {
        match self {
            Json::Arr(v) => v,
            _ => panic!("fixture: not an array: {self:?}"),
        }
    }
    pub(crate) fn num(&self) -> f64 {
        match self {
            Json::Num(x) => *x,
            _ => panic!("fixture: not a number: {self:?}"),
        }
    }
    pub(crate) fn is_null(&self) -> bool {
        matches!(self, Json::Null)
    }
    pub(crate) fn usizes(&self) -> Vec<usize> {
        self.arr().iter().map(|v| v.num() as usize).collect()
    }
    pub(crate) fn f64s(&self) -> Vec<f64> {
        self.arr().iter().map(Json::num).collect()
    }
    pub(crate) fn points(&self) -> Vec<[f64; 3]> {
        self.arr()
            .iter()
            .map(|p| {
                let v = p.f64s();
                let mut q = [0.0; 3];
                q[..v.len()].copy_from_slice(&v);
                q
            })
            .collect()
    }
}

/// Parse the compiled-in fixture.
pub(crate) fn reference() -> Json {
    parse(REFERENCE_JSON)
}

pub(crate) fn parse(text: &str) -> Json {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.value();
    p.ws();
    assert_eq!(p.i, p.s.len(), "fixture: trailing characters");
    v
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) {
        self.ws();
        assert_eq!(self.s[self.i], c, "fixture: expected {:?}", c as char);
        self.i += 1;
    }
    fn peek(&mut self) -> u8 {
        self.ws();
        self.s[self.i]
    }
    fn value(&mut self) -> Json {
        match self.peek() {
            b'{' => {
                self.eat(b'{');
                let mut m = BTreeMap::new();
                if self.peek() == b'}' {
                    self.i += 1;
                    return Json::Obj(m);
                }
                loop {
                    let k = self.string();
                    self.eat(b':');
                    m.insert(k, self.value());
                    if self.peek() == b',' {
                        self.i += 1;
                    } else {
                        self.eat(b'}');
                        return Json::Obj(m);
                    }
                }
            }
            b'[' => {
                self.eat(b'[');
                let mut v = Vec::new();
                if self.peek() == b']' {
                    self.i += 1;
                    return Json::Arr(v);
                }
                loop {
                    v.push(self.value());
                    if self.peek() == b',' {
                        self.i += 1;
                    } else {
                        self.eat(b']');
                        return Json::Arr(v);
                    }
                }
            }
            b'"' => Json::Str(self.string()),
            b'n' => self.word("null", Json::Null),
            b't' => self.word("true", Json::Bool(true)),
            b'f' => self.word("false", Json::Bool(false)),
            _ => {
                let start = self.i;
                while self.i < self.s.len()
                    && matches!(
                        self.s[self.i],
                        b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9'
                    )
                {
                    self.i += 1;
                }
                let t = std::str::from_utf8(&self.s[start..self.i]).unwrap();
                Json::Num(
                    t.parse()
                        .unwrap_or_else(|_| panic!("fixture: bad number {t:?}")),
                )
            }
        }
    }
    fn word(&mut self, w: &str, v: Json) -> Json {
        assert!(self.s[self.i..].starts_with(w.as_bytes()));
        self.i += w.len();
        v
    }
    fn string(&mut self) -> String {
        self.eat(b'"');
        let start = self.i;
        while self.s[self.i] != b'"' {
            assert_ne!(self.s[self.i], b'\\', "fixture: escapes not supported");
            self.i += 1;
        }
        let t = std::str::from_utf8(&self.s[start..self.i])
            .unwrap()
            .to_string();
        self.i += 1;
        t
    }
}

#[test]
fn parses_small_document() {
    let v = parse(r#"{"a": [1, -2.5e-1, null], "b": {"c": "x"}, "d": true}"#);
    assert_eq!(v.get("a").arr()[1].num(), -0.25);
    assert!(v.get("a").arr()[2].is_null());
    assert_eq!(v.get("b").get("c"), &Json::Str("x".into()));
}
