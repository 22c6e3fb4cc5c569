//! The export formats and options.

/// Export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    Sid,
    Mbdyn,
    Msh,
    Vtu,
    Json,
}

impl ExportFormat {
    /// All formats, in documentation order.
    pub const ALL: [ExportFormat; 5] = [
        ExportFormat::Sid,
        ExportFormat::Mbdyn,
        ExportFormat::Msh,
        ExportFormat::Vtu,
        ExportFormat::Json,
    ];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ExportFormat::Sid => "sid",
            ExportFormat::Mbdyn => "mbdyn",
            ExportFormat::Msh => "msh",
            ExportFormat::Vtu => "vtu",
            ExportFormat::Json => "json",
        }
    }

    /// Whether the format needs full mode shapes in the body file.
    pub fn needs_full_modes(self) -> bool {
        matches!(self, ExportFormat::Msh | ExportFormat::Vtu)
    }
}

impl std::str::FromStr for ExportFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|f| f.name()).collect();
                format!(
                    "unknown export format '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

impl std::fmt::Display for ExportFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Coordinates of the mesh exports (`msh`, `vtu`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OutputFrame {
    /// The source mesh's coordinates (in metres): the export overlays the
    /// mesh. Positions `x = o + Aᵀ x̄`, displacements `Aᵀ ū`.
    #[default]
    Mesh,
    /// The body frame of the reference condition.
    Body,
}

/// Options of [`export`](super::export).
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// Frame of `msh` / `vtu` coordinates.
    pub frame: OutputFrame,
    /// `mbdyn`: export only the interface master nodes even when full modes
    /// are stored (by default all FE nodes are added, see [`mbdyn`](super::mbdyn)).
    pub interface_nodes_only: bool,
}
