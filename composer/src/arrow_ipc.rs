//! A run as an Arrow IPC file (Feather v2), which pandas (`read_feather`), polars
//! (`read_ipc`) and pyarrow read: `time` and one column per recorded variable, named
//! `component.variable`, typed as the variable is (Real → Float64, Integer and
//! Enumeration → Int32, Boolean → Boolean, String → Utf8), the values exactly as the
//! FMUs returned them. Rows are written in record batches of [`BATCH_ROWS`].

use crate::record::{Cell, Column, Recorder};
use crate::sink::Sink;
use arrow_array::builder::{
    ArrayBuilder, BooleanBuilder, Float64Builder, Int32Builder, StringBuilder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_ipc::writer::FileWriter;
use arrow_schema::{ArrowError, DataType, Field, Schema};
use cosim_master::{Kind, Value};
use std::io::{self, Write};
use std::sync::Arc;

/// Rows per record batch: large enough that a batch's fixed cost vanishes, small enough
/// that a batch in memory stays a few MB for a hundred columns.
pub const BATCH_ROWS: usize = 16_384;

/// One column's values of the batch being filled.
enum Builder {
    Real(Float64Builder),
    Integer(Int32Builder),
    Boolean(BooleanBuilder),
    String(StringBuilder),
}

impl Builder {
    fn of(kind: Kind) -> Builder {
        match kind {
            Kind::Real => Builder::Real(Float64Builder::with_capacity(BATCH_ROWS)),
            Kind::Integer => Builder::Integer(Int32Builder::with_capacity(BATCH_ROWS)),
            Kind::Boolean => Builder::Boolean(BooleanBuilder::with_capacity(BATCH_ROWS)),
            Kind::String => Builder::String(StringBuilder::new()),
        }
    }

    fn data_type(kind: Kind) -> DataType {
        match kind {
            Kind::Real => DataType::Float64,
            Kind::Integer => DataType::Int32,
            Kind::Boolean => DataType::Boolean,
            Kind::String => DataType::Utf8,
        }
    }

    /// Appends `cell`; a value of another type than the column's is an error (the
    /// master returns each variable in its declared type, so this is a defect).
    fn push(&mut self, cell: Cell<'_>) -> io::Result<()> {
        match (self, cell) {
            (Builder::Real(b), Cell::Real(x)) => b.append_value(x),
            (Builder::Integer(b), Cell::Other(Value::Integer(x)))
            | (Builder::Integer(b), Cell::Other(Value::Enumeration { value: x, .. })) => {
                b.append_value(*x)
            }
            (Builder::Boolean(b), Cell::Other(Value::Boolean(x))) => b.append_value(*x),
            (Builder::String(b), Cell::Other(Value::String(s))) => b.append_value(s),
            (_, cell) => {
                return Err(io::Error::other(format!(
                    "a value of another type than its column's: {cell:?}"
                )))
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> ArrayRef {
        match self {
            Builder::Real(b) => Arc::new(b.finish()),
            Builder::Integer(b) => Arc::new(b.finish()),
            Builder::Boolean(b) => Arc::new(b.finish()),
            Builder::String(b) => Arc::new(b.finish()),
        }
    }
}

/// The Arrow IPC sink: the schema at the header, a batch written every [`BATCH_ROWS`]
/// rows, the last batch and the file's footer at `finish`.
pub struct ArrowSink<W: Write> {
    /// The output until the header makes the writer.
    out: Option<W>,
    writer: Option<FileWriter<W>>,
    /// The batch being filled: its times (their count is the batch's rows) and columns.
    time: Float64Builder,
    columns: Vec<Builder>,
}

impl<W: Write> std::fmt::Debug for ArrowSink<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArrowSink")
            .field("schema", &self.writer.as_ref().map(FileWriter::schema))
            .field("rows", &self.time.len())
            .finish_non_exhaustive()
    }
}

fn io(e: ArrowError) -> io::Error {
    match e {
        ArrowError::IoError(_, e) => e,
        other => io::Error::other(other.to_string()),
    }
}

impl<W: Write> ArrowSink<W> {
    pub fn new(out: W) -> Self {
        ArrowSink {
            out: Some(out),
            writer: None,
            time: Float64Builder::with_capacity(BATCH_ROWS),
            columns: Vec::new(),
        }
    }

    fn flush_batch(&mut self) -> io::Result<()> {
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        if self.time.is_empty() {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = std::iter::once(Arc::new(self.time.finish()) as ArrayRef)
            .chain(self.columns.iter_mut().map(Builder::finish))
            .collect();
        let batch = RecordBatch::try_new(writer.schema().clone(), arrays).map_err(io)?;
        writer.write(&batch).map_err(io)?;
        Ok(())
    }
}

impl<W: Write> Sink for ArrowSink<W> {
    fn header(&mut self, columns: &[Column]) -> io::Result<()> {
        let fields: Vec<Field> = std::iter::once(Field::new("time", DataType::Float64, false))
            .chain(
                columns
                    .iter()
                    .map(|c| Field::new(&c.name, Builder::data_type(c.kind), false)),
            )
            .collect();
        let out = self
            .out
            .take()
            .ok_or_else(|| io::Error::other("the header of an Arrow file written twice"))?;
        self.writer = Some(FileWriter::try_new(out, &Schema::new(fields)).map_err(io)?);
        self.columns = columns.iter().map(|c| Builder::of(c.kind)).collect();
        Ok(())
    }

    fn row(&mut self, t: f64, recorder: &mut Recorder) -> io::Result<()> {
        self.time.append_value(t);
        for (b, cell) in self.columns.iter_mut().zip(recorder.cells()) {
            b.push(cell)?;
        }
        if self.time.len() == BATCH_ROWS {
            self.flush_batch()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.flush_batch()?;
        match self.writer.as_mut() {
            Some(w) => w.finish().map_err(io),
            None => Ok(()),
        }
    }
}
