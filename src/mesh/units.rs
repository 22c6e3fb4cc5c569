//! Length units of mesh files; everything inside the library is SI.

use std::str::FromStr;

/// The length unit a mesh file is written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LengthUnit {
    /// Metre (no scaling).
    #[default]
    Metre,
    /// Centimetre (× 0.01).
    Centimetre,
    /// Millimetre (× 0.001).
    Millimetre,
    /// Inch (× 0.0254).
    Inch,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn to_metres(self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Centimetre => 0.01,
            LengthUnit::Millimetre => 0.001,
            LengthUnit::Inch => 0.0254,
        }
    }

    /// The unit's symbol (`m`, `cm`, `mm`, `in`).
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Metre => "m",
            LengthUnit::Centimetre => "cm",
            LengthUnit::Millimetre => "mm",
            LengthUnit::Inch => "in",
        }
    }
}

impl FromStr for LengthUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "m" => Ok(LengthUnit::Metre),
            "cm" => Ok(LengthUnit::Centimetre),
            "mm" => Ok(LengthUnit::Millimetre),
            "in" => Ok(LengthUnit::Inch),
            _ => Err(format!(
                "unknown length unit '{s}'; expected one of m, cm, mm, in"
            )),
        }
    }
}
