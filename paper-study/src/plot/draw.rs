//! Drawing the figure: the panel sizes and fonts, the time panels, the plane and the
//! legend, on plotters' SVG backend.

use std::fmt;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::*;

// Figure geometry in SVG pixels.
pub(crate) const STACK_WIDTH: u32 = 780;
pub(crate) const PANEL_HEIGHT: u32 = 190;
pub(crate) const BOTTOM_EXTRA: u32 = 24;
pub(crate) const PLANE_SIDE: u32 = 470;
pub(crate) const TITLE_HEIGHT: u32 = 34;
pub(crate) const LEGEND_MARGIN: u32 = 22;
pub(crate) const LABEL_FONT: f64 = 15.0;
pub(crate) const DESC_FONT: f64 = 17.0;
pub(crate) const FONT: &str = "sans-serif";

/// (min, max) of the finite values, widened by 5 % (or by 1 for a constant).
pub(crate) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

pub(crate) fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Legend entries right-aligned in the top margin of `area`, right to left.
pub(crate) fn legend(
    area: &Area<'_>,
    right: i32,
    entries: &[(String, RGBColor)],
) -> Result<(), String> {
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
pub(crate) fn drawing(e: impl fmt::Display) -> String {
    e.to_string()
}

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The figure as SVG text, and what it shows.
pub(crate) fn draw(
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
pub(crate) struct TimeAxis {
    pub(crate) t_us: Vec<f64>,
    pub(crate) range: (f64, f64),
    pub(crate) trigger: Option<f64>,
}

/// The grid, tick labels and axis descriptions every panel shares.
pub(crate) fn draw_mesh(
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
pub(crate) fn draw_time_panel(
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
pub(crate) fn draw_plane(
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
pub(crate) fn format_um(v: f64) -> String {
    trim(format!("{v:.3}"))
}

/// A tick label: at most 6 decimals, no trailing zeros, no "-0" (ticks are round
/// numbers, so this undoes only binary rounding such as 0.30000000000000004).
pub(crate) fn tick(v: &f64) -> String {
    trim(format!("{v:.6}"))
}

pub(crate) fn trim(s: String) -> String {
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
