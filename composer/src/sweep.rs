//! Parameter sweeps: `--set` assignments whose value is a list or a range, expanded to the
//! product of their values, one point per combination.
//!
//! ```text
//! controller.lim=0.02,0.04,0.08     a list (or `{0.02, 0.04, 0.08}` as in Modelica)
//! plant.drive_hi=0.2:0.1:0.5        a range start:step:stop, stop included: 0.2 0.3 0.4 0.5
//! seed=7                            one value: not swept
//! ```
//!
//! The points are ordered as nested loops, the first swept assignment outermost. Each
//! point is a list of plain assignments (`name=value`), applied with
//! [`cosim_system::System::set`] like any `--set`. Commas inside parentheses or braces
//! of an expression (`max(a, b)`) do not split the value.

/// One `--set` with every value it takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The assigned name, `comp.p` or a system parameter.
    pub name: String,
    /// The values, as the expressions to assign (one for an unswept assignment).
    pub values: Vec<String>,
}

/// A mistake in a sweep assignment.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("--set `{assignment}`: {message}")]
pub struct SweepError {
    pub assignment: String,
    pub message: String,
}

/// `sweep.json` that cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[error("{}: {error}", path.display())]
pub struct LayoutError {
    pub path: std::path::PathBuf,
    #[source]
    pub error: std::io::Error,
}

/// The most points a sweep may have: a guard against a mistyped step (`0:1e-9:1`).
pub const MAX_POINTS: usize = 10_000;

/// Splits `s` at the commas outside parentheses, brackets and braces.
fn split_top_level(s: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, c) in s.char_indices() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

/// The values of a range `start:step:stop`, stop included when the steps reach it
/// within a millionth of a step.
fn range(err: &dyn Fn(String) -> SweepError, text: &str) -> Result<Vec<String>, SweepError> {
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let number = |p: &str, what: &str| {
        p.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| err(format!("the range's {what} `{p}` is not a finite number")))
    };
    let [start, step, stop] = parts[..] else {
        return Err(err(format!(
            "a range is start:step:stop (three numbers), not `{text}`"
        )));
    };
    let (start, step, stop) = (
        number(start, "start")?,
        number(step, "step")?,
        number(stop, "stop")?,
    );
    if step == 0.0 || (stop - start) * step < 0.0 {
        return Err(err(format!(
            "the step {step} does not lead from {start} to {stop}"
        )));
    }
    let steps = ((stop - start) / step + 1e-6).floor();
    if steps + 1.0 > MAX_POINTS as f64 {
        return Err(err(format!(
            "{} values, more than the {MAX_POINTS} a sweep may have",
            steps + 1.0
        )));
    }
    // start + k·step, not a running sum: no drift, and the values print shortest.
    Ok((0..=steps as u64)
        .map(|k| format!("{}", start + k as f64 * step))
        .collect())
}

impl Axis {
    /// Parses one `--set` assignment.
    pub fn parse(assignment: &str) -> Result<Axis, SweepError> {
        let err = |message: String| SweepError {
            assignment: assignment.to_string(),
            message,
        };
        let Some((name, value)) = assignment.split_once('=') else {
            return Err(err("an assignment is `name=value`".into()));
        };
        let (name, mut value) = (name.trim(), value.trim());
        if name.is_empty() {
            return Err(err("the name before `=` is empty".into()));
        }
        let braced = value.starts_with('{') && value.ends_with('}');
        if braced {
            value = &value[1..value.len() - 1];
        }
        let parts = split_top_level(value);
        let values = if parts.len() > 1 || braced {
            let values: Vec<String> = parts.iter().map(|p| p.trim().to_string()).collect();
            if let Some(i) = values.iter().position(String::is_empty) {
                return Err(err(format!("value {} of the list is empty", i + 1)));
            }
            values
        } else if value.contains(':') && !value.contains('(') {
            range(&err, value)?
        } else {
            vec![value.to_string()]
        };
        Ok(Axis {
            name: name.to_string(),
            values,
        })
    }

    /// Whether this assignment takes more than one value.
    pub fn is_swept(&self) -> bool {
        self.values.len() > 1
    }
}

/// One point of a sweep: its plain assignments, in the order given.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Point {
    /// 0-based, in nested-loop order.
    pub index: usize,
    pub assignments: Vec<String>,
    /// The swept assignments only (what tells this point from the others).
    pub swept: Vec<String>,
}

impl Point {
    /// The point's sub-folder: its index and its swept assignments, with every character
    /// that is not a letter, digit, `.`, `=`, `+` or `-` replaced by `_`.
    pub fn folder(&self, width: usize) -> String {
        let label: String = self
            .swept
            .join("_")
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || ".=+-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .take(120)
            .collect();
        format!("{:0width$}_{label}", self.index)
    }
}

/// The sub-folder of point `p` of `points` (indices padded to the same width).
pub fn folder(points: &[Point], p: &Point) -> String {
    p.folder((points.len().max(2) - 1).to_string().len())
}

/// `dir/sweep.json`: the points of a sweep (their index, folder and assignments), so that
/// `composer merge` and the Slurm tasks find them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    pub points: Vec<LayoutPoint>,
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LayoutPoint {
    pub folder: String,
    #[serde(flatten)]
    pub point: Point,
}

/// Writes `dir/sweep.json` for `points`.
pub fn write_layout(dir: &std::path::Path, points: &[Point]) -> Result<(), LayoutError> {
    std::fs::create_dir_all(dir).map_err(|error| LayoutError {
        path: dir.to_owned(),
        error,
    })?;
    let layout = Layout {
        points: points
            .iter()
            .map(|p| LayoutPoint {
                folder: folder(points, p),
                point: p.clone(),
            })
            .collect(),
    };
    let path = dir.join("sweep.json");
    let text = serde_json::to_string_pretty(&layout).expect("a layout encodes") + "\n";
    // Every task of a Slurm array writes it: each to its own file, renamed into place,
    // so a reader never sees half of one.
    let tmp = dir.join(format!("sweep.json.{}.tmp", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|error| LayoutError { path, error })
}

/// Reads `dir/sweep.json`, if the folder holds a sweep.
pub fn read_layout(dir: &std::path::Path) -> Result<Option<Layout>, LayoutError> {
    let path = dir.join("sweep.json");
    match std::fs::read(&path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| LayoutError {
                path,
                error: e.into(),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(error) => Err(LayoutError { path, error }),
    }
}

/// Writes `dir/sweep.csv`: one row per point of a sweep: its index, its folder, the
/// value of each swept name, then the study's `cells` under its `columns`; returns its
/// path.
pub fn write_table(
    dir: &std::path::Path,
    columns: &str,
    points: &[(Point, String, String)],
) -> Result<std::path::PathBuf, LayoutError> {
    let names: Vec<&str> = points.first().map_or(Vec::new(), |(p, _, _)| {
        p.swept
            .iter()
            .map(|a| a.split_once('=').map_or(a.as_str(), |x| x.0))
            .collect()
    });
    let mut text = format!(
        "point,folder,{}{}{columns}\n",
        names.join(","),
        if names.is_empty() { "" } else { "," }
    );
    // A value with a comma or a quote is quoted, as RFC 4180 has it.
    let field = |v: &str| {
        if v.contains([',', '"']) {
            format!("\"{}\"", v.replace('"', "\"\""))
        } else {
            v.to_string()
        }
    };
    for (p, folder, cells) in points {
        let values: Vec<String> = p
            .swept
            .iter()
            .map(|a| field(a.split_once('=').map_or("", |x| x.1)))
            .collect();
        text.push_str(&format!(
            "{},{},{}{}{cells}\n",
            p.index,
            field(folder),
            values.join(","),
            if values.is_empty() { "" } else { "," },
        ));
    }
    let path = dir.join("sweep.csv");
    std::fs::write(&path, text).map_err(|error| LayoutError {
        path: path.clone(),
        error,
    })?;
    Ok(path)
}

/// The points of the sweep of `assignments` (a single point when nothing is swept).
pub fn expand(assignments: &[String]) -> Result<Vec<Point>, SweepError> {
    let axes = assignments
        .iter()
        .map(|a| Axis::parse(a))
        .collect::<Result<Vec<_>, _>>()?;
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
        .filter(|n| *n <= MAX_POINTS)
        .ok_or_else(|| SweepError {
            assignment: assignments.join(" "),
            message: format!("the product has more than the {MAX_POINTS} points a sweep may have"),
        })?;
    Ok((0..total)
        .map(|index| {
            // Mixed-radix digits, the last axis fastest.
            let mut rest = index;
            let mut picks = vec![0; axes.len()];
            for (k, a) in axes.iter().enumerate().rev() {
                picks[k] = rest % a.values.len();
                rest /= a.values.len();
            }
            let pick = |k: usize| format!("{}={}", axes[k].name, axes[k].values[picks[k]]);
            Point {
                index,
                assignments: (0..axes.len()).map(pick).collect(),
                swept: (0..axes.len())
                    .filter(|&k| axes[k].is_swept())
                    .map(pick)
                    .collect(),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn lists_ranges_and_single_values() {
        assert_eq!(
            Axis::parse("controller.lim=0.02, 0.04,0.08")
                .unwrap()
                .values,
            s(&["0.02", "0.04", "0.08"])
        );
        assert_eq!(
            Axis::parse("a={1,2}").unwrap().values,
            s(&["1", "2"]),
            "Modelica braces"
        );
        assert_eq!(
            Axis::parse("p.drive_hi=0.2:0.1:0.5").unwrap().values,
            s(&["0.2", "0.30000000000000004", "0.4", "0.5"]),
            "start + k*step, stop included"
        );
        assert_eq!(Axis::parse("n=1:2:6").unwrap().values, s(&["1", "3", "5"]));
        assert_eq!(Axis::parse("n=5:-2:1").unwrap().values, s(&["5", "3", "1"]));
        let one = Axis::parse("controller.strategy=Strategy.naive").unwrap();
        assert!(!one.is_swept());
        assert_eq!(
            Axis::parse("x=max(1, 2)").unwrap().values,
            s(&["max(1, 2)"]),
            "a comma inside parentheses does not split"
        );
    }

    #[test]
    fn mistakes_name_the_assignment() {
        for (a, what) in [
            ("x", "name=value"),
            ("=3", "empty"),
            ("x=1,,2", "value 2 of the list is empty"),
            ("x=0:0:1", "does not lead"),
            ("x=1:1:0", "does not lead"),
            ("x=0:1", "start:step:stop"),
            ("x=0:a:1", "step `a`"),
            ("x=0:1e-9:1", "more than"),
        ] {
            let e = Axis::parse(a).unwrap_err();
            assert_eq!(e.assignment, a);
            assert!(e.to_string().contains(what), "{a}: {e}");
        }
        let many = s(&["a=1:1:200", "b=1:1:200"]);
        assert!(expand(&many).unwrap_err().message.contains("more than"));
    }

    #[test]
    fn the_product_in_nested_loop_order() {
        let points = expand(&s(&["seed=3", "a=1,2", "b=x,y,z"])).unwrap();
        assert_eq!(points.len(), 6);
        assert_eq!(points[0].assignments, s(&["seed=3", "a=1", "b=x"]));
        assert_eq!(points[1].assignments, s(&["seed=3", "a=1", "b=y"]));
        assert_eq!(points[5].assignments, s(&["seed=3", "a=2", "b=z"]));
        assert_eq!(points[4].swept, s(&["a=2", "b=y"]));
        assert_eq!(points[4].folder(2), "04_a=2_b=y");
        let one = expand(&s(&["seed=3"])).unwrap();
        assert_eq!(one.len(), 1);
        assert!(one[0].swept.is_empty());
        assert_eq!(expand(&[]).unwrap().len(), 1, "no --set: one point");
        let odd = Point {
            index: 7,
            assignments: vec![],
            swept: s(&["c.s=Strategy.open loop/2"]),
        };
        assert_eq!(odd.folder(3), "007_c.s=Strategy.open_loop_2");
    }
}
