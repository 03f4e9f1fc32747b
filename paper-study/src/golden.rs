//! Golden regression runs: a few systems and seeds whose `composer run` CSV is kept in
//! `paper-study/tests/golden/` as the FNV-1a-128 hash of the whole file, its row count and
//! every [`EVERY`]th row (and the last). The test `paper-study/tests/golden_runs.rs` runs
//! them again; when a result moves it names the first variable that deviates, the time,
//! both values and their relative difference. `cargo xtask golden --update` rewrites
//! the files (after a change that is meant to move results).

use composer::csv::fields;
use composer::run::{run, RunOptions};
use cosim_master::fmus::FmuCache;
use cosim_system::{self as system, SearchPath};
use std::fmt;
use std::path::Path;

/// Every how many rows one is kept.
pub const EVERY: usize = 50;

/// The command that rewrites the golden files.
pub const UPDATE: &str = "cargo xtask golden --update";

/// A golden run that cannot be run, or a golden file that cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct GoldenError(pub String);

/// One golden run: a system file of `examples/` and its `--set` overrides.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// The golden file's stem.
    pub name: &'static str,
    /// The system file, relative to the workspace root.
    pub system: &'static str,
    pub set: &'static [&'static str],
}

/// The golden runs: the 3D closed loop (a drop with the wait-cycle switching, one without
/// a trigger), the 2D constant exhi drive and the frozen plant.
pub const CASES: &[Case] = &[
    Case {
        name: "WaitCycle3D-seed8",
        system: "examples/WaitCycle3D.mo",
        set: &["seed=8"],
    },
    Case {
        name: "WaitCycle3D-seed3",
        system: "examples/WaitCycle3D.mo",
        set: &["seed=3"],
    },
    Case {
        name: "ConstantExhi2D-seed3",
        system: "examples/ConstantExhi2D.mo",
        set: &["seed=3"],
    },
    Case {
        name: "FrozenAtom-seed2",
        system: "examples/FrozenAtom.mo",
        set: &["plant.seed=2"],
    },
];

impl Case {
    /// The command line that writes this run's CSV.
    pub fn command(&self) -> String {
        let mut c = format!("composer run {}", self.system);
        for s in self.set {
            c.push_str(&format!(" --set {s}"));
        }
        c
    }

    /// Runs the case from the workspace at `root` (its FMUs found as `composer run`
    /// finds them, e.g. in `target/fmu/`); returns the CSV.
    pub fn run(&self, root: &Path) -> Result<String, GoldenError> {
        self.run_case(root).map_err(GoldenError)
    }
    fn run_case(&self, root: &Path) -> Result<String, String> {
        let path = root.join(self.system);
        let catalog = SearchPath::standard(&path, &[]);
        let mut s = system::load(&path, &catalog).map_err(|d| d.render(false))?;
        for a in self.set {
            s.set(a).map_err(|d| d.render(false))?;
        }
        let mut csv = Vec::new();
        run(
            &s,
            &mut FmuCache::default(),
            &RunOptions::default(),
            &mut csv,
        )
        .map_err(|e| e.to_string())?;
        String::from_utf8(csv).map_err(|e| e.to_string())
    }
}

/// What is kept of one run's CSV.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Golden {
    pub command: String,
    /// Data rows (without the header).
    pub rows: usize,
    /// FNV-1a-128 of the whole CSV text, as 32 hex digits.
    pub hash: String,
    pub header: Vec<String>,
    /// (row index, cells): rows 0, EVERY, 2·EVERY, ... and the last.
    pub samples: Vec<(usize, Vec<String>)>,
}

impl Golden {
    /// The golden record of a CSV written by `composer run`.
    pub fn of_csv(command: &str, csv: &str) -> Golden {
        let mut lines = csv.lines();
        let header = fields(lines.next().unwrap_or(""));
        let rows: Vec<&str> = lines.collect();
        let mut samples: Vec<(usize, Vec<String>)> = rows
            .iter()
            .enumerate()
            .filter(|(i, _)| i % EVERY == 0 || *i + 1 == rows.len())
            .map(|(i, r)| (i, fields(r)))
            .collect();
        samples.dedup_by_key(|(i, _)| *i);
        Golden {
            command: command.to_owned(),
            rows: rows.len(),
            hash: format!("{:032x}", model_description::fnv1a_128(csv.as_bytes())),
            header,
            samples,
        }
    }

    /// The file's text: `#` lines with the command, the row count and the hash, then a
    /// CSV of the kept rows with their index in front.
    pub fn to_text(&self) -> String {
        let mut t = format!(
            "# Golden run of `{}`: every {EVERY}th row and the last.\n\
             # Regenerate with `{UPDATE}` when a change is meant to move results.\n\
             # command: {}\n# rows: {}\n# fnv1a128: {}\n",
            self.command, self.command, self.rows, self.hash
        );
        t.push_str("row,");
        t.push_str(&self.header.join(","));
        t.push('\n');
        for (i, cells) in &self.samples {
            t.push_str(&format!("{i},{}\n", cells.join(",")));
        }
        t
    }

    /// Reads [`Golden::to_text`]'s format.
    pub fn parse(text: &str) -> Result<Golden, GoldenError> {
        Self::parse_text(text).map_err(GoldenError)
    }
    fn parse_text(text: &str) -> Result<Golden, String> {
        let mut meta = std::collections::HashMap::new();
        let mut lines = text.lines().peekable();
        while let Some(l) = lines.next_if(|l| l.starts_with('#')) {
            if let Some((k, v)) = l[1..].trim().split_once(": ") {
                meta.insert(k.to_owned(), v.to_owned());
            }
        }
        let get = |k: &str| {
            meta.get(k)
                .cloned()
                .ok_or_else(|| format!("no `# {k}:` line"))
        };
        let header_line = lines.next().ok_or("no header row")?;
        let header = fields(
            header_line
                .strip_prefix("row,")
                .ok_or("the header does not start with `row,`")?,
        );
        let samples = lines
            .map(|l| {
                let (i, rest) = l.split_once(',').ok_or(format!("bad row {l:?}"))?;
                let i = i.parse().map_err(|_| format!("bad row index in {l:?}"))?;
                Ok((i, fields(rest)))
            })
            .collect::<Result<_, String>>()?;
        Ok(Golden {
            command: get("command")?,
            rows: get("rows")?.parse().map_err(|_| "bad `# rows:`")?,
            hash: get("fnv1a128")?,
            header,
            samples,
        })
    }

    /// `Ok` when `now` is this run exactly, else where it first moved.
    pub fn compare(&self, now: &Golden) -> Result<(), Box<Deviation>> {
        let same = Golden {
            command: self.command.clone(),
            ..now.clone()
        };
        if *self == same {
            return Ok(());
        }
        let mut d = Box::new(Deviation {
            command: self.command.clone(),
            first: None,
            columns: None,
            rows: (self.rows, now.rows),
            hashes: (self.hash.clone(), now.hash.clone()),
        });
        if self.header != now.header {
            d.columns = Some((self.header.clone(), now.header.clone()));
            return Err(d);
        }
        'rows: for (i, golden) in &self.samples {
            let Some((_, cells)) = now.samples.iter().find(|(j, _)| j == i) else {
                continue;
            };
            for (c, (g, n)) in golden.iter().zip(cells).enumerate() {
                if g != n {
                    let x = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
                    d.first = Some(First {
                        row: *i,
                        time: golden.first().cloned().unwrap_or_default(),
                        variable: self.header.get(c).cloned().unwrap_or_default(),
                        golden: g.clone(),
                        now: n.clone(),
                        relative: (x(n) - x(g)).abs() / x(g).abs().max(f64::MIN_POSITIVE),
                    });
                    break 'rows;
                }
            }
        }
        Err(d)
    }
}

/// Where a run moved away from its golden record.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    pub command: String,
    /// The first kept cell that differs.
    pub first: Option<First>,
    /// The columns, when they differ (golden, now).
    pub columns: Option<(Vec<String>, Vec<String>)>,
    /// Data rows (golden, now).
    pub rows: (usize, usize),
    /// Hashes (golden, now).
    pub hashes: (String, String),
}

/// The first kept cell that differs.
#[derive(Clone, Debug, PartialEq)]
pub struct First {
    pub row: usize,
    /// The row's `time` cell, as the golden file has it.
    pub time: String,
    pub variable: String,
    pub golden: String,
    pub now: String,
    /// |now − golden| / |golden|.
    pub relative: f64,
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` moved: ", self.command)?;
        if let Some((g, n)) = &self.columns {
            write!(
                f,
                "the columns differ (golden: {}; now: {})",
                g.join(","),
                n.join(",")
            )?;
        } else if let Some(x) = &self.first {
            write!(
                f,
                "`{}` first deviates at t = {} (row {}): golden {}, now {} (relative \
                 difference {})",
                x.variable,
                x.time
                    .parse::<f64>()
                    .map_or(format!("{} s", x.time), readable::seconds),
                x.row,
                x.golden,
                x.now,
                readable::number(x.relative)
            )?;
        } else {
            write!(
                f,
                "every kept row (each {EVERY}th) agrees, but the whole CSV does not (hash \
                 {} golden, {} now): the change lies between kept rows or after the last \
                 common one",
                self.hashes.0, self.hashes.1
            )?;
        }
        if self.rows.0 != self.rows.1 {
            write!(
                f,
                "; the run has {} rows now, {} in the golden file",
                self.rows.1, self.rows.0
            )?;
        }
        write!(
            f,
            ". If the change is intended, run `{UPDATE}` and review the diff of \
             paper-study/tests/golden/"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "time,a.x,a.y\n0,1,2\n0.000001,1.5,2\n0.000002,1.25,3\n";

    #[test]
    fn the_text_round_trips_and_a_deviation_is_named() {
        let g = Golden::of_csv("composer run x.mo", CSV);
        assert_eq!(g.rows, 3);
        assert_eq!(g.samples.len(), 2, "row 0 and the last");
        assert_eq!(Golden::parse(&g.to_text()).unwrap(), g);
        assert!(g.compare(&g).is_ok());

        let moved = Golden::of_csv(
            "composer run x.mo",
            "time,a.x,a.y\n0,1,2\n0.000001,1.5,2\n0.000002,1.2500001,3\n",
        );
        let m = g.compare(&moved).unwrap_err().to_string();
        assert!(
            m.contains("`a.x` first deviates at t = 2 µs (row 2): golden 1.25, now 1.2500001")
                && m.contains("relative difference 8e-8")
                && m.contains(UPDATE),
            "{m}"
        );

        // A change between kept rows: only the hash tells.
        let rows: String = (0..120).map(|i| format!("{i},0,0\n")).collect();
        let a = Golden::of_csv("c", &format!("time,a.x,a.y\n{rows}"));
        let b = Golden::of_csv(
            "c",
            &format!("time,a.x,a.y\n{}", rows.replace("7,0,0", "7,1,0")),
        );
        let m = a.compare(&b).unwrap_err().to_string();
        assert!(m.contains("every kept row"), "{m}");
        let c = Golden::of_csv("c", &format!("time,a.x,a.y\n{rows}120,0,0\n"));
        let m = a.compare(&c).unwrap_err().to_string();
        assert!(m.contains("121 rows now, 120 in the golden file"), "{m}");
    }
}
