//! Test-only reader of `tests/data/elements/reference.json` (written by
//! `tools/make_element_fixtures.py` from gmsh, meshio and scikit-fem).
//!
//! The fixture is parsed once with `serde_json`; [`Json`] wraps its values
//! with accessors that panic on a missing key or a wrong type.

use serde_json::Value;
use std::sync::OnceLock;

/// The fixture text, compiled in.
pub(crate) const REFERENCE_JSON: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/elements/reference.json"
));

/// A value of the fixture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Json<'a>(pub(crate) &'a Value);

impl<'a> Json<'a> {
    pub(crate) fn get(self, key: &str) -> Json<'a> {
        match self.0 {
            Value::Object(m) => Json(
                m.get(key)
                    .unwrap_or_else(|| panic!("fixture: no key {key:?}")),
            ),
            _ => panic!("fixture: not an object when looking up {key:?}"),
        }
    }
    pub(crate) fn arr(self) -> Vec<Json<'a>> {
        match self.0 {
            Value::Array(v) => v.iter().map(Json).collect(),
            v => panic!("fixture: not an array: {v:?}"),
        }
    }
    pub(crate) fn num(self) -> f64 {
        self.0
            .as_f64()
            .unwrap_or_else(|| panic!("fixture: not a number: {:?}", self.0))
    }
    pub(crate) fn is_null(self) -> bool {
        self.0.is_null()
    }
    pub(crate) fn usizes(self) -> Vec<usize> {
        self.arr()
            .into_iter()
            .map(|v| {
                v.0.as_u64()
                    .unwrap_or_else(|| panic!("fixture: not an index: {:?}", v.0))
                    as usize
            })
            .collect()
    }
    pub(crate) fn f64s(self) -> Vec<f64> {
        self.arr().into_iter().map(Json::num).collect()
    }
    pub(crate) fn points(self) -> Vec<[f64; 3]> {
        self.arr()
            .into_iter()
            .map(|p| {
                let v = p.f64s();
                let mut q = [0.0; 3];
                q[..v.len()].copy_from_slice(&v);
                q
            })
            .collect()
    }
}

/// The compiled-in fixture, parsed on first use.
pub(crate) fn reference() -> Json<'static> {
    static REFERENCE: OnceLock<Value> = OnceLock::new();
    Json(REFERENCE.get_or_init(|| {
        serde_json::from_str(REFERENCE_JSON).unwrap_or_else(|e| panic!("fixture: {e}"))
    }))
}

#[test]
fn parses_small_document() {
    let doc: Value =
        serde_json::from_str(r#"{"a": [1, -2.5e-1, null], "b": {"c": "x"}, "d": true}"#).unwrap();
    let v = Json(&doc);
    assert_eq!(v.get("a").arr()[1].num(), -0.25);
    assert!(v.get("a").arr()[2].is_null());
    assert_eq!(v.get("b").get("c").0, "x");
}
