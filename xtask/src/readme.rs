//! The FMU variable tables of docs/fmus.md, generated from the declarations: `cargo xtask readme`
//! rewrites the text between `<!-- variables:NAME -->` and `<!-- /variables:NAME -->`,
//! and a test fails when they are stale (values, not only names).

use crate::fmu::FMUS;
use anyhow::{bail, Context, Result};
use model_description::{Causality, ModelDescription, ScalarVariable, VarKind};
use std::path::Path;

/// The models whose tables docs/fmus.md carries (the example FMU is the layer's test model).
const DOCUMENTED: &[&str] = &["AtomCavity", "FeedbackController"];

/// The Markdown table of one model's variables (time left out).
pub fn table(md: &ModelDescription) -> String {
    let mut out = String::from(
        "| name | causality | type | unit | start | range | description |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for v in md
        .variables
        .iter()
        .filter(|v| v.causality != Causality::Independent)
    {
        let (unit, range) = match &v.kind {
            VarKind::Real { unit, min, max, .. } => (
                unit.clone().unwrap_or_default(),
                range(
                    min.map(|x| shown(x, unit.as_deref())),
                    max.map(|x| shown(x, unit.as_deref())),
                ),
            ),
            VarKind::Integer { min, max, .. } => (
                String::new(),
                range(min.map(|x| x.to_string()), max.map(|x| x.to_string())),
            ),
            VarKind::Enumeration { type_name, .. } => {
                let items = md
                    .enumeration(type_name)
                    .map(|e| {
                        e.items
                            .iter()
                            .map(|i| format!("`{}`", i.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .unwrap_or_default();
                (String::new(), items)
            }
            _ => (String::new(), String::new()),
        };
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {} |\n",
            v.name,
            v.causality,
            v.kind.type_name(),
            unit,
            start(md, v),
            range,
            v.description.as_deref().unwrap_or("").replace('|', "\\|"),
        ));
    }
    out
}

fn range(lo: Option<String>, hi: Option<String>) -> String {
    match (lo, hi) {
        (Some(lo), Some(hi)) => format!("[{lo}, {hi}]"),
        (Some(lo), None) => format!("≥ {lo}"),
        (None, Some(hi)) => format!("≤ {hi}"),
        (None, None) => String::new(),
    }
}

/// The start value as a physicist reads it: rates as 2π × MHz, lengths in µm or nm,
/// durations in µs, masses in u, temperatures in µK; the exact SI value otherwise.
fn start(md: &ModelDescription, v: &ScalarVariable) -> String {
    match &v.kind {
        VarKind::Real {
            start: Some(x),
            unit,
            ..
        } => shown(*x, unit.as_deref()),
        VarKind::Integer { start: Some(x), .. } => x.to_string(),
        VarKind::Boolean { start: Some(b) } => b.to_string(),
        VarKind::String { start: Some(s) } => format!("\"{s}\""),
        VarKind::Enumeration {
            type_name,
            start: Some(x),
            ..
        } => md
            .enumeration(type_name)
            .and_then(|e| e.items.iter().find(|i| i.value == *x))
            .map_or(x.to_string(), |i| format!("`{}`", i.name)),
        _ => String::new(),
    }
}

/// `x` [SI `unit`] in the unit a reader of the paper expects.
fn shown(x: f64, unit: Option<&str>) -> String {
    let g = |v: f64| format!("{}", (v * 1e6).round() / 1e6);
    match unit {
        _ if x == 0.0 => "0".into(),
        Some("rad/s") => {
            let mhz = g(x / (2.0 * std::f64::consts::PI) / 1e6);
            if x < 0.0 {
                format!("2π × ({mhz}) MHz")
            } else {
                format!("2π × {mhz} MHz")
            }
        }
        Some("m") if x.abs() < 1e-6 => format!("{} nm", g(x * 1e9)),
        Some("m") if x.abs() < 1e-3 => format!("{} µm", g(x * 1e6)),
        Some("m") => format!("{} mm", g(x * 1e3)),
        Some("s") if x.abs() < 1e-9 => format!("{} ps", g(x * 1e12)),
        Some("s") if x.abs() < 1e-6 => format!("{} ns", g(x * 1e9)),
        Some("s") if x.abs() < 1e-3 => format!("{} µs", g(x * 1e6)),
        Some("Hz") if x.abs() >= 1e3 => format!("{} kHz", g(x / 1e3)),
        Some("kg") => format!("{} u", g(x / 1.660_539_066_60e-27)),
        Some("K") if x.abs() < 1e-3 => format!("{} µK", g(x * 1e6)),
        Some(u) => format!("{x} {u}"),
        None => format!("{x}"),
    }
    .replace(" m/s2", " m/s²")
}

/// docs/fmus.md with every generated table replaced; errors name a missing marker.
pub fn regenerate(readme: &str) -> Result<String> {
    let mut out = readme.to_string();
    for spec in FMUS {
        let md = (spec.table)();
        if !DOCUMENTED.contains(&md.model_name.as_str()) {
            continue;
        }
        let (open, close) = (
            format!("<!-- variables:{} -->\n", md.model_name),
            format!("<!-- /variables:{} -->", md.model_name),
        );
        let (Some(a), Some(b)) = (out.find(&open), out.find(&close)) else {
            bail!(
                "docs/fmus.md lacks the markers {open:?} … {close:?} around the {} table",
                md.model_name
            );
        };
        out.replace_range(a + open.len()..b, &table(&md));
    }
    Ok(out)
}

/// `cargo xtask readme`: rewrites the variable tables of docs/fmus.md.
pub fn run(root: &Path) -> Result<()> {
    let path = root.join("docs/fmus.md");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let new = regenerate(&text)?;
    if new != text {
        std::fs::write(&path, new)?;
        println!("xtask: readme: rewrote the variable tables of docs/fmus.md");
    } else {
        println!("xtask: readme: docs/fmus.md is current");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn readme_variable_tables_are_current() {
        let path = crate::workspace_root().join("docs/fmus.md");
        let text = std::fs::read_to_string(path).unwrap();
        let new = super::regenerate(&text).unwrap();
        assert!(
            new == text,
            "docs/fmus.md's variable tables differ from the FMUs' declarations: run `cargo xtask \
             readme` and commit the result"
        );
    }

    #[test]
    fn start_values_read_in_the_papers_units() {
        use super::shown;
        assert_eq!(
            shown(2.0 * std::f64::consts::PI * 110e6, Some("rad/s")),
            "2π × 110 MHz"
        );
        assert_eq!(shown(14e-6, Some("m")), "14 µm");
        assert_eq!(shown(852.35e-9, Some("m")), "852.35 nm");
        assert_eq!(shown(4.5e-5, Some("s")), "45 µs");
        assert_eq!(shown(1e5, Some("Hz")), "100 kHz");
        assert_eq!(shown(0.3, None), "0.3");
    }
}
