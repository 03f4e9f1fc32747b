//! Which panels a CSV gets and what each draws: the lines of each time panel with
//! their units, labels and colours, the trajectory, the trigger.

use std::path::Path;

use plotters::prelude::*;

use super::*;

/// One line to draw: a column, the factor from its SI unit to the panel's, a label and
/// a colour.
#[derive(Debug)]
pub(crate) struct Line {
    pub(crate) column: usize,
    pub(crate) scale: f64,
    pub(crate) label: &'static str,
    pub(crate) color: RGBColor,
    pub(crate) stepped: bool,
}

#[derive(Debug)]
pub(crate) struct TimePanel {
    pub(crate) panel: Panel,
    pub(crate) y_desc: &'static str,
    pub(crate) lines: Vec<Line>,
}

#[derive(Debug)]
pub(crate) struct Layout {
    pub(crate) time_panels: Vec<TimePanel>,
    /// Columns of z and y.
    pub(crate) plane: Option<(usize, usize)>,
    pub(crate) trigger_row: Option<usize>,
}

/// A panel's possible lines: suffix, unit factor, label, colour (after the paper's:
/// detected T yellow, ideal T purple, ρ blue, dρ/dt red, the estimates green and light
/// blue).
pub(crate) type Spec = (&'static str, f64, &'static str, RGBColor);

pub(crate) const TRANSMISSION: [Spec; 3] = [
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
pub(crate) const RHO: [Spec; 2] = [
    (".rho", 1e6, "ρ", RGBColor(0x1F, 0x4F, 0xD8)),
    (".rho_est", 1e6, "ρ_est", RGBColor(0x2C, 0xA0, 0x2C)),
];
/// m/s is µm/µs.
pub(crate) const RHO_DOT: [Spec; 2] = [
    (".rho_dot", 1.0, "dρ/dt", RGBColor(0xD6, 0x27, 0x28)),
    (
        ".rho_dot_est",
        1.0,
        "(dρ/dt)_est",
        RGBColor(0x17, 0xBE, 0xCF),
    ),
];
pub(crate) const DRIVE: Spec = (".drive", 1.0, "drive", RGBColor(0x33, 0x33, 0x33));
pub(crate) const TRAJECTORY_COLOR: RGBColor = RGBColor(0x2B, 0x2B, 0x80);
pub(crate) const WAIST_COLOR: RGBColor = RGBColor(0x99, 0x99, 0x99);
pub(crate) const TRIGGER_COLOR: RGBColor = RGBColor(0x88, 0x88, 0x88);
pub(crate) const TRIGGER_MARK_COLOR: RGBColor = RGBColor(0xD6, 0x27, 0x28);

impl Layout {
    pub(crate) fn choose(path: &Path, table: &Table) -> Result<Layout, PlotError> {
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
