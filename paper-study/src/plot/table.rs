//! The CSV of a run as columns of numbers, found by the suffix of their names.

use std::path::Path;

use super::*;

/// The CSV as columns of numbers.
#[derive(Debug)]
pub(crate) struct Table {
    pub(crate) names: Vec<String>,
    pub(crate) columns: Vec<Vec<f64>>,
}

impl Table {
    pub(crate) fn parse(path: &Path, text: &str) -> Result<Table, PlotError> {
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
            let cells = composer::csv::fields(row);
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

    pub(crate) fn rows(&self) -> usize {
        self.columns[0].len()
    }

    /// Index of the first column named `*<suffix>`.
    pub(crate) fn find(&self, suffix: &str) -> Option<usize> {
        self.names.iter().position(|n| n.ends_with(suffix))
    }
}

/// The column names of a header line: `time` first, then distinct non-empty names (a
/// name may be in double quotes).
pub(crate) fn parse_header(header: &str) -> Result<Vec<String>, String> {
    let names: Vec<String> = composer::csv::fields(header)
        .into_iter()
        .map(|c| c.trim().to_owned())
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
