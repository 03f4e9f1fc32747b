//! Where a run's rows go: a CSV file (the default) or an Arrow IPC file
//! ([`crate::arrow_ipc`]), chosen by the output file's extension.

use crate::arrow_ipc::ArrowSink;
use crate::record::{Column, Recorder};
use std::io::{self, Write};
use std::path::Path;

/// Receives a run's rows: the header once, a row per communication point, and `finish`
/// at the end of the run, also of a run that failed (so the rows up to the failure stay
/// readable).
pub trait Sink {
    fn header(&mut self, columns: &[Column]) -> io::Result<()>;
    /// The row of communication point `t` [s], read into `recorder`.
    fn row(&mut self, t: f64, recorder: &mut Recorder) -> io::Result<()>;
    fn finish(&mut self) -> io::Result<()>;
}

/// The file formats of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `time,component.variable,...`, Reals in their shortest exact form.
    Csv,
    /// The Arrow IPC file format (Feather v2): one typed column per variable.
    ArrowIpc,
}

impl Format {
    /// The format a file's extension names: `.arrow`, `.feather` and `.ipc` are Arrow
    /// IPC, `.parquet` is refused with the format to use instead, anything else is CSV.
    pub fn of(path: &Path) -> Result<Format, String> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("arrow" | "feather" | "ipc") => Ok(Format::ArrowIpc),
            Some("parquet") => Err(
                "Parquet is not written; name the file .arrow for the Arrow IPC file format \
                 (Feather v2), which pandas.read_feather, polars.read_ipc and pyarrow read, or \
                 .csv"
                    .into(),
            ),
            _ => Ok(Format::Csv),
        }
    }

    /// A sink of this format writing to `out`.
    pub fn sink<'w>(self, out: &'w mut dyn Write) -> Box<dyn Sink + 'w> {
        match self {
            Format::Csv => Box::new(CsvSink::new(out)),
            Format::ArrowIpc => Box::new(ArrowSink::new(out)),
        }
    }
}

/// A run as CSV: the header `time,component.variable,...`, then one line per row.
pub struct CsvSink<W: Write> {
    out: W,
    line: String,
}

impl<W: Write> std::fmt::Debug for CsvSink<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvSink").finish_non_exhaustive()
    }
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink {
            out,
            line: String::new(),
        }
    }
}

impl<W: Write> Sink for CsvSink<W> {
    fn header(&mut self, columns: &[Column]) -> io::Result<()> {
        let header: Vec<&str> = std::iter::once("time")
            .chain(columns.iter().map(|c| c.name.as_str()))
            .collect();
        writeln!(self.out, "{}", header.join(","))
    }

    fn row(&mut self, t: f64, recorder: &mut Recorder) -> io::Result<()> {
        self.line.clear();
        recorder.csv(t, &mut self.line);
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_names_the_format() {
        for (name, want) in [
            ("run.csv", Some(Format::Csv)),
            ("run", Some(Format::Csv)),
            ("run.txt", Some(Format::Csv)),
            ("run.arrow", Some(Format::ArrowIpc)),
            ("run.FEATHER", Some(Format::ArrowIpc)),
            ("run.ipc", Some(Format::ArrowIpc)),
            ("run.parquet", None),
        ] {
            assert_eq!(Format::of(Path::new(name)).ok(), want, "{name}");
        }
        let refused = Format::of(Path::new("x.parquet")).unwrap_err();
        assert!(refused.contains(".arrow"), "{refused}");
    }
}
