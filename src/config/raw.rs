//! The file layout of the configuration (serde, `deny_unknown_fields`), the
//! key paths of parse errors, and the value checks of materials and damping.

use super::schema::Damping;
use crate::fem::Material;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

#[derive(Deserialize, Default)]
#[serde(
    deny_unknown_fields,
    expecting = "a table of sections (mesh, material, interfaces, reference, reduction, stiffening, damping, output)"
)]
pub(super) struct RawConfig {
    #[serde(default)]
    pub(super) mesh: RawMesh,
    #[serde(default)]
    pub(super) material: BTreeMap<String, Spanned<RawMaterial>>,
    #[serde(default)]
    pub(super) interfaces: BTreeMap<String, Spanned<RawInterface>>,
    #[serde(default)]
    pub(super) reference: RawReference,
    #[serde(default)]
    pub(super) reduction: RawReduction,
    #[serde(default)]
    pub(super) stiffening: RawStiffening,
    pub(super) damping: Option<Spanned<RawDamping>>,
    #[serde(default)]
    pub(super) output: RawOutput,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, expecting = "a table with `length_unit`")]
pub(super) struct RawMesh {
    pub(super) length_unit: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a table with `E`, `nu`, `rho`")]
pub(super) struct RawMaterial {
    #[serde(rename = "E")]
    pub(super) e: Option<f64>,
    pub(super) nu: Option<f64>,
    pub(super) rho: Option<f64>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
pub(super) enum RawCoupling {
    Rbe2,
    Rbe3,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `coupling` and optional `master`"
)]
pub(super) struct RawInterface {
    pub(super) coupling: RawCoupling,
    pub(super) master: Option<[f64; 3]>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "kebab-case")]
pub(super) enum RawCondition {
    Free,
    Clamped,
    ThreePoint,
}

#[derive(Deserialize, Default)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `condition`, `interface`, `points`"
)]
pub(super) struct RawReference {
    pub(super) condition: Option<RawCondition>,
    pub(super) interface: Option<String>,
    pub(super) points: Option<Vec<String>>,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "kebab-case")]
pub(super) enum RawMethod {
    Modal,
    CraigBampton,
    Guyan,
}

#[derive(Deserialize, Default)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `method`, `modes`, `fmax`, `orthonormalize`, `sturm_check`"
)]
pub(super) struct RawReduction {
    pub(super) method: Option<RawMethod>,
    pub(super) modes: Option<usize>,
    pub(super) fmax: Option<f64>,
    pub(super) orthonormalize: Option<bool>,
    pub(super) sturm_check: Option<bool>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, expecting = "a table with `enabled`")]
pub(super) struct RawStiffening {
    pub(super) enabled: Option<bool>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with one of `ratio`, `ratios`, `rayleigh`"
)]
pub(super) struct RawDamping {
    pub(super) ratio: Option<f64>,
    pub(super) ratios: Option<Vec<f64>>,
    pub(super) rayleigh: Option<[f64; 2]>,
}

#[derive(Deserialize, Default)]
#[serde(
    deny_unknown_fields,
    expecting = "a table with `file`, `store_full_modes`"
)]
pub(super) struct RawOutput {
    pub(super) file: Option<String>,
    pub(super) store_full_modes: Option<bool>,
}

/// 1-based line and column of a byte offset.
pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Dotted key path of the item at `offset`: the last `[table]` header
/// before it, then the key of its line (or the spanned key itself).
pub(super) fn key_path(text: &str, span: std::ops::Range<usize>) -> String {
    let start = span.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |p| p + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |p| start + p);
    let line = &text[line_start..line_end];
    let header = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let spanned = text
        .get(span.clone())
        .unwrap_or("")
        .trim()
        .trim_matches('"');
    if line.trim_start().starts_with('[') {
        return spanned.to_string();
    }
    let key = match line.find('=') {
        Some(eq) if line_start + eq < start => line[..eq].trim().to_string(),
        _ => spanned.to_string(),
    };
    match header {
        Some(h) if !key.is_empty() => format!("{h}.{key}"),
        Some(h) => h,
        None => key,
    }
}

pub(super) fn material(m: &RawMaterial, base: Material) -> Result<Material, String> {
    Material::try_new(
        m.e.unwrap_or(base.youngs_modulus),
        m.nu.unwrap_or(base.poisson_ratio),
        m.rho.unwrap_or(base.density),
    )
    .map_err(|e| {
        e.to_string()
            .trim_start_matches("invalid material: ")
            .to_string()
    })
}

pub(super) fn damping(d: &RawDamping) -> Result<Damping, (&'static str, String)> {
    let ratio_ok = |r: f64| r.is_finite() && (0.0..1.0).contains(&r);
    match (d.ratio, &d.ratios, d.rayleigh) {
        (Some(r), None, None) if ratio_ok(r) => Ok(Damping::Ratio(r)),
        (Some(r), None, None) => Err((
            ".ratio",
            format!("a damping ratio must lie in [0, 1), got {r}"),
        )),
        (None, Some(v), None) if !v.is_empty() && v.iter().all(|&r| ratio_ok(r)) => {
            Ok(Damping::Ratios(v.clone()))
        }
        (None, Some(_), None) => {
            Err((".ratios", "needs one or more ratios, each in [0, 1)".into()))
        }
        (None, None, Some([a, b])) if a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0 => {
            Ok(Damping::Rayleigh { alpha: a, beta: b })
        }
        (None, None, Some(_)) => Err((
            ".rayleigh",
            "alpha and beta must be finite and non-negative".into(),
        )),
        _ => Err(("", "give exactly one of ratio, ratios, rayleigh".into())),
    }
}
