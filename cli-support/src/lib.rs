//! What the workspace's command lines (`cavity-qed`, `composer`) share: value parsers
//! for finite numbers and lists, one-line errors with exit status 2, and a quiet exit when
//! standard output is closed early (`… | head -1`).

use std::fmt::Display;
use std::io::{self, Write};
use std::process::ExitCode;

/// Why a command stopped early.
#[derive(Debug)]
pub enum Failure {
    /// A command-line mistake: one line naming the flag, exit status 2.
    Usage(String),
    /// Standard output was closed by the reader: stop quietly, exit status 0.
    ClosedPipe,
    /// Anything else (a write error): one line, exit status 1.
    Other(String),
}

impl Failure {
    /// A mistake in `flag` (e.g. `--drops`), described by `message`.
    pub fn flag(flag: &str, message: impl Display) -> Self {
        Failure::Usage(format!("{flag}: {message}"))
    }

    /// Any other failure, as its message.
    pub fn other(e: impl Display) -> Self {
        Failure::Other(e.to_string())
    }

    /// A mistake of the user's, as its message.
    pub fn usage(e: impl Display) -> Self {
        Failure::Usage(e.to_string())
    }

    /// `flag` was given `value` (in the flag's own units), which is not in `allowed`.
    pub fn invalid(flag: &str, value: impl Display, allowed: impl Display) -> Self {
        Failure::flag(flag, format!("{value} is invalid: allowed {allowed}"))
    }
}

impl From<io::Error> for Failure {
    fn from(e: io::Error) -> Self {
        if e.kind() == io::ErrorKind::BrokenPipe {
            Failure::ClosedPipe
        } else {
            Failure::Other(format!("cannot write the output: {e}"))
        }
    }
}

/// Parses the command line. `--help` and `--version` print and exit 0; a command line
/// without its subcommand prints the help and exits 2; any other parse error prints one
/// line (`program: message`, with clap's tip if it has one) and exits 2.
pub fn parse<P: clap::Parser>(program: &str) -> P {
    use clap::error::ErrorKind;
    P::try_parse().unwrap_or_else(|e| match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
        _ => {
            eprintln!("{program}: {}", one_line(&e.render().to_string()));
            std::process::exit(2)
        }
    })
}

/// clap's message without its `error: ` prefix and usage block, with the possible values
/// and the tip it gives appended.
fn one_line(rendered: &str) -> String {
    let mut lines = rendered.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("invalid command line");
    let mut out = first.strip_prefix("error: ").unwrap_or(first).to_string();
    for line in lines {
        if line.starts_with("[possible values:") {
            out.push_str(&format!(" {line}"));
        } else if let Some(tip) = line.strip_prefix("tip: ") {
            out.push_str(&format!(" ({tip})"));
        }
    }
    out
}

/// The exit status of a command's result, after printing its error (if any).
pub fn finish(program: &str, result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) | Err(Failure::ClosedPipe) => ExitCode::SUCCESS,
        Err(Failure::Usage(m)) => {
            eprintln!("{program}: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Other(m)) => {
            eprintln!("{program}: {m}");
            ExitCode::from(1)
        }
    }
}

/// Writes `text` to standard output (a closed pipe becomes [`Failure::ClosedPipe`]).
pub fn print(text: &str) -> Result<(), Failure> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

/// Fails now, before any work, if `path` (given with `flag`) cannot be written: opens it
/// for appending, and removes it again if it did not exist.
pub fn check_writable(flag: &str, path: &std::path::Path) -> Result<(), Failure> {
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| Failure::flag(flag, format!("cannot write `{}`: {e}", path.display())))?;
    if !existed {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}

/// A number as a user would write it: plain decimals, or exponent notation when that is
/// shorter to read (1e-9 rather than 0.000000001).
pub fn shown(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A value that is not a finite number.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct NotFinite(pub String);

/// A finite number (clap value parser).
pub fn finite(s: &str) -> Result<f64, NotFinite> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| NotFinite(format!("`{s}` is not a finite number")))
}

/// Comma-separated finite numbers (clap value parser).
pub fn finite_list(s: &str) -> Result<List, NotFinite> {
    s.split(',').map(finite).collect::<Result<_, _>>().map(List)
}

/// A comma-separated list of numbers, as one flag value.
#[derive(Clone, Debug, PartialEq)]
pub struct List(pub Vec<f64>);

/// A finished run of a command-line binary, for the CLIs' tests.
#[derive(Debug)]
pub struct Outcome {
    /// The exit status (-1 if killed by a signal).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Outcome {
    /// Runs the binary at `path` with `args` to its end.
    pub fn of(path: &str, args: &[&str]) -> Self {
        let out = std::process::Command::new(path)
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {path}: {e}"));
        Outcome {
            code: out.status.code().unwrap_or(-1),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// Panics unless this is a usage error: status 2, nothing on standard output, one
    /// line on standard error that contains `needle` (typically the flag).
    pub fn assert_usage_error(&self, needle: &str) {
        let (out, err) = (&self.stdout, &self.stderr);
        assert_eq!(self.code, 2, "status {}: {err}", self.code);
        assert!(out.is_empty(), "printed {out}");
        assert_eq!(err.lines().count(), 1, "not one line: {err}");
        assert!(err.contains(needle), "does not name {needle}: {err}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_reject_what_is_not_a_finite_number() {
        assert_eq!(finite(" 2.5 "), Ok(2.5));
        for bad in ["NaN", "inf", "-inf", "", "1,2", "abc"] {
            assert!(
                finite(bad).unwrap_err().0.contains("not a finite number"),
                "{bad}"
            );
        }
        assert_eq!(finite_list("0.05,0.3"), Ok(List(vec![0.05, 0.3])));
        assert!(finite_list("0.05,,0.3").is_err());
        assert_eq!(shown(1e-9), "1e-9");
        assert_eq!(shown(-5.0), "-5");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(2e12), "2e12");
    }

    #[test]
    fn a_closed_pipe_is_not_an_error() {
        let e: Failure = io::Error::from(io::ErrorKind::BrokenPipe).into();
        assert!(matches!(e, Failure::ClosedPipe));
        let e: Failure = io::Error::from(io::ErrorKind::PermissionDenied).into();
        assert!(matches!(e, Failure::Other(_)));
    }

    #[test]
    fn clap_errors_become_one_line_with_the_tip() {
        let rendered = "error: unexpected argument '--plott' found\n\n  tip: a similar argument exists: '--plot'\n\nUsage: x [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "unexpected argument '--plott' found (a similar argument exists: '--plot')"
        );
    }
}
