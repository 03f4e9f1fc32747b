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

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// The CSV as columns of numbers.
#[derive(Debug)]
struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    fn parse(path: &Path, text: &str) -> Result<Table, PlotError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(PlotError::NoHeader {
                path: path.to_owned(),
            });
        };
        let names = parse_header(header).map_err(|problem| PlotError::BadHeader {
            path: path.to_owned(),
            problem,
        })?;
        let mut columns = vec![Vec::new(); names.len()];
        for (line, row) in lines {
            let cells: Vec<&str> = row.split(',').collect();
            if cells.len() != names.len() {
                return Err(PlotError::Ragged {
                    path: path.to_owned(),
                    line,
                    found: cells.len(),
                    expected: names.len(),
                });
            }
            for ((cell, column), name) in cells.iter().zip(&mut columns).zip(&names) {
                let text = cell.trim();
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => column.push(v),
                    _ => {
                        return Err(PlotError::NotNumeric {
                            path: path.to_owned(),
                            line,
                            column: name.clone(),
                            text: text.to_owned(),
                        })
                    }
                }
            }
        }
        if columns[0].is_empty() {
            return Err(PlotError::NoRows {
                path: path.to_owned(),
            });
        }
        Ok(Table { names, columns })
    }

    fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// Index of the first column named `*<suffix>`.
    fn find(&self, suffix: &str) -> Option<usize> {
        self.names.iter().position(|n| n.ends_with(suffix))
    }
}

/// The column names of a header line: `time` first, then distinct non-empty names (a
/// name may be in double quotes).
fn parse_header(header: &str) -> Result<Vec<String>, String> {
    let names: Vec<String> = header
        .split(',')
        .map(|c| {
            let c = c.trim();
            c.strip_prefix('"')
                .and_then(|c| c.strip_suffix('"'))
                .unwrap_or(c)
                .to_owned()
        })
        .collect();
    if names[0] != "time" {
        return Err(format!(
            "the first column is `{}`, expected `time`",
            names[0]
        ));
    }
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(format!("column {} has no name", i + 1));
        }
        if let Some(j) = names[..i].iter().position(|n| n == name) {
            return Err(format!(
                "column `{name}` appears twice (columns {} and {})",
                j + 1,
                i + 1
            ));
        }
    }
    Ok(names)
}

/// One line to draw: a column, the factor from its SI unit to the panel's, a label and
/// a colour.
#[derive(Debug)]
struct Line {
    column: usize,
    scale: f64,
    label: &'static str,
    color: RGBColor,
    stepped: bool,
}

#[derive(Debug)]
struct TimePanel {
    panel: Panel,
    y_desc: &'static str,
    lines: Vec<Line>,
}

#[derive(Debug)]
struct Layout {
    time_panels: Vec<TimePanel>,
    /// Columns of z and y.
    plane: Option<(usize, usize)>,
    trigger_row: Option<usize>,
}

/// A panel's possible lines: suffix, unit factor, label, colour (after the paper's:
/// detected T yellow, ideal T purple, ρ blue, dρ/dt red, the estimates green and light
/// blue).
type Spec = (&'static str, f64, &'static str, RGBColor);

const TRANSMISSION: [Spec; 3] = [
    (".transmission", 1.0, "T", RGBColor(0xE0, 0xB0, 0x00)),
    (
        ".transmission_ideal",
        1.0,
        "T ideal",
        RGBColor(0x80, 0x30, 0xB0),
    ),
    (
        ".transmission_filtered",
        1.0,
        "T filtered",
        RGBColor(0xA0, 0x52, 0x2D),
    ),
];
const RHO: [Spec; 2] = [
    (".rho", 1e6, "ρ", RGBColor(0x1F, 0x4F, 0xD8)),
    (".rho_est", 1e6, "ρ_est", RGBColor(0x2C, 0xA0, 0x2C)),
];
/// m/s is µm/µs.
const RHO_DOT: [Spec; 2] = [
    (".rho_dot", 1.0, "dρ/dt", RGBColor(0xD6, 0x27, 0x28)),
    (
        ".rho_dot_est",
        1.0,
        "(dρ/dt)_est",
        RGBColor(0x17, 0xBE, 0xCF),
    ),
];
const DRIVE: Spec = (".drive", 1.0, "drive", RGBColor(0x33, 0x33, 0x33));
const TRAJECTORY_COLOR: RGBColor = RGBColor(0x2B, 0x2B, 0x80);
const WAIST_COLOR: RGBColor = RGBColor(0x99, 0x99, 0x99);
const TRIGGER_COLOR: RGBColor = RGBColor(0x88, 0x88, 0x88);
const TRIGGER_MARK_COLOR: RGBColor = RGBColor(0xD6, 0x27, 0x28);

impl Layout {
    fn choose(path: &Path, table: &Table) -> Result<Layout, PlotError> {
        let lines = |specs: &[Spec], stepped: bool| -> Vec<Line> {
            specs
                .iter()
                .filter_map(|&(suffix, scale, label, color)| {
                    table.find(suffix).map(|column| Line {
                        column,
                        scale,
                        label,
                        color,
                        stepped,
                    })
                })
                .collect()
        };
        let mut time_panels: Vec<TimePanel> = [
            (
                Panel::Transmission,
                "T (photons)",
                lines(&TRANSMISSION, false),
            ),
            (Panel::Rho, "ρ (µm)", lines(&RHO, false)),
            (Panel::RhoDot, "dρ/dt (µm/µs)", lines(&RHO_DOT, false)),
        ]
        .into_iter()
        .filter(|(_, _, l)| !l.is_empty())
        .map(|(panel, y_desc, lines)| TimePanel {
            panel,
            y_desc,
            lines,
        })
        .collect();
        if time_panels.is_empty() {
            return Err(PlotError::MissingColumns {
                path: path.to_owned(),
                looked_for: TRANSMISSION
                    .iter()
                    .chain(&RHO)
                    .chain(&RHO_DOT)
                    .map(|s| format!("`{}`", s.0))
                    .collect(),
                found: table.names.clone(),
            });
        }
        let drive = lines(&[DRIVE], true);
        if !drive.is_empty() {
            time_panels.push(TimePanel {
                panel: Panel::Drive,
                y_desc: "drive (photons)",
                lines: drive,
            });
        }
        let plane = table.find(".z").zip(table.find(".y"));
        let trigger_row = table
            .find(".triggered")
            .and_then(|c| table.columns[c].iter().position(|&v| v >= 0.5));
        Ok(Layout {
            time_panels,
            plane,
            trigger_row,
        })
    }
}

// Figure geometry in SVG pixels.
const STACK_WIDTH: u32 = 780;
const PANEL_HEIGHT: u32 = 190;
const BOTTOM_EXTRA: u32 = 24;
const PLANE_SIDE: u32 = 470;
const TITLE_HEIGHT: u32 = 34;
const LEGEND_MARGIN: u32 = 22;
const LABEL_FONT: f64 = 15.0;
const DESC_FONT: f64 = 17.0;
const FONT: &str = "sans-serif";

/// (min, max) of the finite values, widened by 5 % (or by 1 for a constant).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.05 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Legend entries right-aligned in the top margin of `area`, right to left.
fn legend(area: &Area<'_>, right: i32, entries: &[(String, RGBColor)]) -> Result<(), String> {
    let mut x = area.dim_in_pixel().0 as i32 - right;
    for (label, color) in entries.iter().rev() {
        let style = TextStyle::from((FONT, LABEL_FONT).into_font())
            .color(color)
            .pos(Pos::new(HPos::Right, VPos::Top));
        area.draw_text(label, &style, (x, 4)).map_err(drawing)?;
        // The SVG font size is LABEL_FONT / 1.24; a sans-serif glyph is about 0.55 em.
        x -= (label.chars().count() as f64 * LABEL_FONT / 1.24 * 0.55) as i32 + 16;
    }
    Ok(())
}

/// The message of a plotters error.
fn drawing(e: impl fmt::Display) -> String {
    e.to_string()
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The figure as SVG text, and what it shows.
fn draw(
    table: &Table,
    layout: &Layout,
    waist: f64,
    title: &str,
) -> Result<(String, PlotSummary), String> {
    let n = layout.time_panels.len() as u32;
    let plane_side = if layout.plane.is_some() {
        PLANE_SIDE
    } else {
        0
    };
    let width = STACK_WIDTH + plane_side;
    let height = TITLE_HEIGHT + (n * PANEL_HEIGHT + BOTTOM_EXTRA).max(plane_side);

    let t_us: Vec<f64> = table.columns[0].iter().map(|t| t * 1e6).collect();
    let time = TimeAxis {
        range: match (t_us[0], t_us[t_us.len() - 1]) {
            (a, b) if b > a => (a, b),
            (a, _) => (a - 0.5, a + 0.5),
        },
        trigger: layout.trigger_row.map(|r| t_us[r]),
        t_us,
    };
    let mut panels = Vec::new();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        let title_style =
            TextStyle::from((FONT, 20.0).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(
            title,
            &title_style,
            ((width / 2) as i32, (TITLE_HEIGHT / 2) as i32),
        )
        .map_err(drawing)?;
        let (stack, plane_area) = body.split_horizontally(STACK_WIDTH);
        let breaks: Vec<u32> = (1..n).map(|i| i * PANEL_HEIGHT).collect();
        let areas = stack.split_by_breakpoints::<u32, u32, _, _>([], &breaks);
        for (i, (panel, area)) in layout.time_panels.iter().zip(&areas).enumerate() {
            let place = (i == 0, i + 1 == layout.time_panels.len());
            panels.push(draw_time_panel(area, table, panel, &time, place)?);
        }
        if let Some(columns) = layout.plane {
            let (area, _) = plane_area.split_vertically(PLANE_SIDE);
            panels.push(draw_plane(
                &area,
                table,
                columns,
                layout.trigger_row,
                waist,
            )?);
        }
        root.present().map_err(drawing)?;
    }
    let summary = PlotSummary {
        rows: table.rows(),
        panels,
        trigger_time: layout.trigger_row.map(|r| table.columns[0][r]),
    };
    Ok((svg, summary))
}

/// The shared time axis of the stacked panels, µs.
#[derive(Debug)]
struct TimeAxis {
    t_us: Vec<f64>,
    range: (f64, f64),
    trigger: Option<f64>,
}

/// The grid, tick labels and axis descriptions every panel shares.
fn draw_mesh(
    chart: &mut Chart<'_, '_>,
    x_desc: Option<&str>,
    y_desc: &str,
    labels: (usize, usize),
) -> Result<(), String> {
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_desc)
        .label_style((FONT, LABEL_FONT))
        .axis_desc_style((FONT, DESC_FONT))
        .light_line_style(TRANSPARENT)
        .x_labels(labels.0)
        .y_labels(labels.1)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick);
    if let Some(desc) = x_desc {
        mesh.x_desc(desc);
    }
    mesh.draw().map_err(drawing)
}

/// One panel against time; `(first, last)` place it in the stack: the first carries
/// the trigger's legend entry, the last the time axis description.
fn draw_time_panel(
    area: &Area<'_>,
    table: &Table,
    panel: &TimePanel,
    time: &TimeAxis,
    (first, last): (bool, bool),
) -> Result<PanelSummary, String> {
    let t = &time.t_us;
    let series: Vec<Vec<(f64, f64)>> = panel
        .lines
        .iter()
        .map(|line| {
            let values = &table.columns[line.column];
            let mut pts = Vec::with_capacity(2 * values.len());
            for (k, &v) in values.iter().enumerate() {
                pts.push((t[k], v * line.scale));
                // A stepped line holds its value from its row to the next.
                if let (true, Some(&next)) = (line.stepped, t.get(k + 1)) {
                    pts.push((next, v * line.scale));
                }
            }
            pts
        })
        .collect();
    let (y0, y1) = range(series.iter().flatten().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .margin_top(LEGEND_MARGIN)
        .margin_right(16)
        .margin_left(6)
        .x_label_area_size(if last { 28 + BOTTOM_EXTRA } else { 28 })
        .y_label_area_size(78)
        .build_cartesian_2d(time.range.0..time.range.1, y0..y1)
        .map_err(drawing)?;
    draw_mesh(
        &mut chart,
        last.then_some("time (µs)"),
        panel.y_desc,
        (10, 5),
    )?;
    if let Some(tt) = time.trigger {
        chart
            .draw_series(LineSeries::new([(tt, y0), (tt, y1)], TRIGGER_COLOR))
            .map_err(drawing)?;
    }
    for (pts, line) in series.into_iter().zip(&panel.lines) {
        chart
            .draw_series(LineSeries::new(pts, line.color))
            .map_err(drawing)?;
    }
    let mut entries: Vec<(String, RGBColor)> = panel
        .lines
        .iter()
        .map(|l| (l.label.to_owned(), l.color))
        .collect();
    if let (true, Some(tt)) = (first, time.trigger) {
        entries.push((format!("trigger ({tt:.0} µs)"), TRIGGER_COLOR));
    }
    legend(area, 16, &entries)?;
    Ok(PanelSummary {
        panel: panel.panel,
        series: panel
            .lines
            .iter()
            .map(|l| SeriesSummary {
                columns: vec![table.names[l.column].clone()],
                label: l.label.to_owned(),
                color: hex(l.color),
            })
            .collect(),
    })
}

/// The square transverse-plane panel: z across, y (up) vertical, equal scales, the
/// waist circle and a dot where the trigger fired.
fn draw_plane(
    area: &Area<'_>,
    table: &Table,
    (zc, yc): (usize, usize),
    trigger_row: Option<usize>,
    waist: f64,
) -> Result<PanelSummary, String> {
    let z = &table.columns[zc];
    let y = &table.columns[yc];
    let w_um = waist * 1e6;
    let extent = z.iter().chain(y).fold(w_um, |m, v| m.max((v * 1e6).abs())) * 1.08;
    // Equal margins and label areas on the two axes keep the plotting area square:
    // width = side - 6 - 62 - 24, height = side - 22 - 8 - 62.
    let mut chart = ChartBuilder::on(area)
        .margin_top(LEGEND_MARGIN)
        .margin_bottom(8)
        .margin_left(6)
        .margin_right(24)
        .x_label_area_size(62)
        .y_label_area_size(62)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(drawing)?;
    draw_mesh(&mut chart, Some("z (µm)"), "y (µm)", (7, 7))?;
    let circle = (0..=180).map(|k| {
        let a = k as f64 * std::f64::consts::TAU / 180.0;
        (w_um * a.cos(), w_um * a.sin())
    });
    chart
        .draw_series(LineSeries::new(circle, WAIST_COLOR))
        .map_err(drawing)?;
    let path = z.iter().zip(y).map(|(z, y)| (z * 1e6, y * 1e6));
    chart
        .draw_series(LineSeries::new(path, TRAJECTORY_COLOR))
        .map_err(drawing)?;
    let waist_label = format!("w0 = {} µm", format_um(w_um));
    let mut entries = vec![
        ("trajectory".to_owned(), TRAJECTORY_COLOR),
        (waist_label.clone(), WAIST_COLOR),
    ];
    if let Some(r) = trigger_row {
        let dot = Circle::new((z[r] * 1e6, y[r] * 1e6), 4, TRIGGER_MARK_COLOR.filled());
        chart.draw_series([dot]).map_err(drawing)?;
        entries.push(("● trigger".to_owned(), TRIGGER_MARK_COLOR));
    }
    legend(area, 24, &entries)?;
    Ok(PanelSummary {
        panel: Panel::Plane,
        series: vec![
            SeriesSummary {
                columns: vec![],
                label: waist_label,
                color: hex(WAIST_COLOR),
            },
            SeriesSummary {
                columns: vec![table.names[zc].clone(), table.names[yc].clone()],
                label: "trajectory".to_owned(),
                color: hex(TRAJECTORY_COLOR),
            },
        ],
    })
}

/// A length in µm without trailing zeros: 14, 12.5.
fn format_um(v: f64) -> String {
    trim(format!("{v:.3}"))
}

/// A tick label: at most 6 decimals, no trailing zeros, no "-0" (ticks are round
/// numbers, so this undoes only binary rounding such as 0.30000000000000004).
fn tick(v: &f64) -> String {
    trim(format!("{v:.6}"))
}

fn trim(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        &s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}
