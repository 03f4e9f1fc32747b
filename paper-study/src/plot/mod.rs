//! The figure of one run, after the paper's Figs. 6–8: the CSV a run writes (one row per
//! 1 µs communication point) drawn as one SVG.
//!
//! Layout: on the left, stacked panels against time in µs — the transmission T in
//! photons, ρ in µm, dρ/dt in µm/µs and the drive level, each with the controller's
//! estimate beside the true value where the file has it; on the right, a square panel
//! with the trajectory in the transverse (z, y) plane and the mode-waist circle. A grey
//! vertical line marks the trigger.
//!
//! Columns are found by the suffix of their name (`<component>.<variable>`), whatever
//! the component is called, so the figure does not depend on how a system names its
//! parts; where several columns share a suffix the first one in the file is drawn.
//!
//! The figure is drawn with `plotters` and its SVG backend only: the SVG carries its
//! text as `<text>` elements, which the viewer renders with its own fonts, so no font
//! library is involved. The SVG is built in memory, written to a temporary file in the
//! output's folder and renamed over the output, so a failed run never leaves a partial
//! file behind.

use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// What to draw besides the data.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// Radius of the mode-waist circle in the transverse-plane panel, w0 \[m\].
    pub waist: f64,
    /// Title above the figure; the input's file name when `None`.
    pub title: Option<String>,
}

impl Default for PlotOptions {
    /// The paper's cavity: w0 = 14 µm.
    fn default() -> Self {
        PlotOptions {
            waist: cavity_qed::Parameters::default().waist,
            title: None,
        }
    }
}

/// One panel of the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Panel {
    /// Transmission T against time, photons.
    Transmission,
    /// Distance from the cavity axis ρ against time, µm.
    Rho,
    /// Radial velocity dρ/dt against time, µm/µs.
    RhoDot,
    /// Drive level against time, photons in the empty cavity on resonance.
    Drive,
    /// The trajectory in the transverse plane (z, y), µm, with the waist circle.
    Plane,
}

impl Panel {
    /// A short name: `transmission`, `rho`, `rho_dot`, `drive` or `plane`.
    pub fn name(self) -> &'static str {
        match self {
            Panel::Transmission => "transmission",
            Panel::Rho => "rho",
            Panel::RhoDot => "rho_dot",
            Panel::Drive => "drive",
            Panel::Plane => "plane",
        }
    }
}

impl fmt::Display for Panel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One line drawn in a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesSummary {
    /// The CSV columns it was drawn from (none for the waist circle; z then y for the
    /// trajectory).
    pub columns: Vec<String>,
    /// Its legend text.
    pub label: String,
    /// Its stroke colour in the SVG, `#RRGGBB`.
    pub color: String,
}

/// One panel drawn and its lines.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelSummary {
    /// Which panel.
    pub panel: Panel,
    /// Its lines, in drawing order.
    pub series: Vec<SeriesSummary>,
}

/// What [`plot_csv`] drew.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotSummary {
    /// Data rows read (the header not counted).
    pub rows: usize,
    /// The panels drawn: the time panels top to bottom, then the plane.
    pub panels: Vec<PanelSummary>,
    /// Time of the first row whose `*.triggered` column is 1 \[s\], marked in every time
    /// panel; `None` without such a row.
    pub trigger_time: Option<f64>,
}

impl PlotSummary {
    /// The panels drawn, in order.
    pub fn panel_kinds(&self) -> Vec<Panel> {
        self.panels.iter().map(|p| p.panel).collect()
    }
}

/// Why a figure could not be drawn. Every message names the file, and for a problem in
/// its content the line (1 is the header).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input could not be read (missing, unreadable, not UTF-8).
    #[error("cannot read {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The input has no header line.
    #[error("{}: no header line (the file is empty; expected `time,<component>.<variable>,...`)", .path.display())]
    NoHeader { path: PathBuf },
    /// The header line is not `time` followed by distinct, non-empty column names.
    #[error("{}:1: bad header: {problem}", .path.display())]
    BadHeader { path: PathBuf, problem: String },
    /// A cell is not a finite number.
    #[error("{}:{line}: column `{column}`: `{text}` is not a finite number", .path.display())]
    NotNumeric {
        path: PathBuf,
        line: usize,
        column: String,
        text: String,
    },
    /// A row has more or fewer cells than the header.
    #[error("{}:{line}: {found} cells, but the header has {expected} columns", .path.display())]
    Ragged {
        path: PathBuf,
        line: usize,
        found: usize,
        expected: usize,
    },
    /// The header is followed by no data row.
    #[error("{}: no data rows after the header", .path.display())]
    NoRows { path: PathBuf },
    /// None of the columns of the transmission, ρ and dρ/dt panels is in the file.
    #[error(
        "{}: nothing to plot: no column ends in {}; the file has {}",
        .path.display(),
        .looked_for.join(", "),
        .found.join(", ")
    )]
    MissingColumns {
        path: PathBuf,
        /// The suffixes looked for.
        looked_for: Vec<String>,
        /// The file's columns.
        found: Vec<String>,
    },
    /// The output would replace the input.
    #[error("{}: the output is the input file; choose another output", .path.display())]
    SameFile { path: PathBuf },
    /// The waist is not a positive length.
    #[error("waist {waist} m: the mode waist must be a positive length in metres")]
    BadWaist { waist: f64 },
    /// The output could not be written.
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// plotters failed while drawing.
    #[error("cannot draw {}: {message}", .path.display())]
    Draw { path: PathBuf, message: String },
}

/// Reads a CSV written by `composer run` and writes its figure as an SVG to `output`,
/// which is replaced only once the whole figure is written.
///
/// The input is a header `time,<component>.<variable>,...` and one row of numbers per
/// communication point, in SI units (s, m, m/s, photons; booleans 0/1). The panels
/// whose columns are missing are left out; it is an error when none of the
/// transmission, ρ and dρ/dt columns is there.
pub fn plot_csv(
    input: &Path,
    output: &Path,
    options: &PlotOptions,
) -> Result<PlotSummary, PlotError> {
    if !(options.waist.is_finite() && options.waist > 0.0) {
        return Err(PlotError::BadWaist {
            waist: options.waist,
        });
    }
    let text = std::fs::read_to_string(input).map_err(|source| PlotError::Read {
        path: input.to_owned(),
        source,
    })?;
    let table = Table::parse(input, &text)?;
    let layout = Layout::choose(input, &table)?;
    if same_file(input, output) {
        return Err(PlotError::SameFile {
            path: output.to_owned(),
        });
    }
    let title = match &options.title {
        Some(t) => t.clone(),
        None => input
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let (svg, summary) =
        draw(&table, &layout, options.waist, &title).map_err(|message| PlotError::Draw {
            path: output.to_owned(),
            message,
        })?;
    write_atomically(output, svg.as_bytes()).map_err(|source| PlotError::Write {
        path: output.to_owned(),
        source,
    })?;
    Ok(summary)
}

/// Whether `output` names the existing file `input`.
fn same_file(input: &Path, output: &Path) -> bool {
    match (std::fs::canonicalize(input), std::fs::canonicalize(output)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Writes `bytes` to a new temporary file in `output`'s folder and renames it to
/// `output`; on any failure the temporary file is removed and `output` is untouched.
fn write_atomically(output: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".plot-").suffix(".svg.tmp");
    // A temporary file is private (0600); the figure gets the permissions of any new
    // file (0666 less the umask), as `std::fs::write` would give it.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = builder.tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(output).map_err(|e| e.error)?;
    Ok(())
}

mod draw;
mod layout;
mod table;

use draw::*;
use layout::*;
use table::*;
