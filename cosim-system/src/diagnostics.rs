//! Located errors and warnings: each names its file, line and column, shows the
//! offending text, and gives a hint; [`ariadne`] renders them.

use std::fmt;
use std::ops::Range;
use std::sync::Arc;

/// A byte range into a [`Source`].
pub type Span = Range<usize>;

/// One text that diagnostics point into: a system file, or the text of one `--set`.
#[derive(Debug, PartialEq, Eq)]
pub struct Source {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl Source {
    /// A source called `name` (shown in diagnostics, e.g. the file's path).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Arc<Self> {
        let text = text.into();
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Arc::new(Self {
            name: name.into(),
            text,
            line_starts,
        })
    }

    /// The name shown in diagnostics.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let end = offset.min(self.text.len());
        let column = self.text.get(start..end).map_or(0, |s| s.chars().count());
        (line + 1, column + 1)
    }
}

/// Whether a diagnostic stops the system from loading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    /// The system loads; something is probably not what was meant.
    Warning,
}

/// What went wrong, for programs (the message says it for people).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// The system file cannot be read.
    Unreadable,
    /// Not valid in the language (including an unterminated comment or string).
    Syntax,
    /// `end X;` does not name the model.
    EndName,
    /// A name declared twice, a variable modified twice.
    Duplicate,
    /// A component's type names no FMU the catalog finds.
    UnknownType,
    /// The FMU was found but cannot be used (unreadable, not FMI 2.0, another model).
    BadFmu,
    /// `connect` names no component of this system.
    UnknownComponent,
    /// The FMU has no variable of that name.
    UnknownVariable,
    /// An expression names no parameter of this system.
    UnknownParameter,
    /// A parameter's value depends on itself.
    CyclicParameter,
    /// Both ends of a `connect` are outputs.
    OutputToOutput,
    /// Both ends of a `connect` are inputs.
    InputToInput,
    /// A `connect` end is neither an input nor an output.
    NotConnectable,
    /// One input is fed by two connections.
    InputConnectedTwice,
    /// The two ends of a `connect` have different types.
    TypeMismatch,
    /// The two ends of a `connect` have incompatible units.
    UnitMismatch,
    /// An input that is neither connected nor given a value (a warning).
    UnconnectedInput,
    /// A value outside the variable's `min`/`max`.
    OutOfRange,
    /// A value that is not an item of the variable's enumeration.
    NotAnItem,
    /// A modification of an output, a calculated parameter, a local or a constant.
    NotSettable,
    /// A value of the wrong type (e.g. a Real for an Integer).
    WrongType,
    /// An expression without a usable value (not finite, overflow).
    BadValue,
    /// A missing or invalid `experiment` annotation.
    BadExperiment,
}

/// One located error or warning.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    pub severity: Severity,
    pub kind: Kind,
    /// One sentence: what is wrong.
    pub message: Box<str>,
    /// The text the span points into.
    pub source: Arc<Source>,
    /// The offending text.
    pub span: Span,
    /// What the underline says.
    pub label: Box<str>,
    /// How to fix it.
    pub hint: Option<Box<str>>,
    /// Other places that explain this one (e.g. the first of two connections).
    pub notes: Vec<(Span, String)>,
    /// Shown as one line among others of its kind, its hint once after them (a warning
    /// that may come many times, such as unconnected inputs).
    pub compact: bool,
}

impl Diagnostic {
    /// An error of `kind` at `span` of `source`.
    pub fn error(kind: Kind, source: &Arc<Source>, span: Span, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Error,
            kind,
            message: message.into().into_boxed_str(),
            source: Arc::clone(source),
            span,
            label: "".into(),
            hint: None,
            notes: Vec::new(),
            compact: false,
        }
    }

    /// Rendered as one line (see [`Diagnostic::compact`]).
    pub fn compact(self) -> Self {
        Self {
            compact: true,
            ..self
        }
    }

    /// The same as a warning.
    pub fn warning(self) -> Self {
        Self {
            severity: Severity::Warning,
            ..self
        }
    }

    /// Sets the underline's text.
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into().into_boxed_str();
        self
    }

    /// Sets the hint.
    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into().into_boxed_str());
        self
    }

    /// Sets the hint if there is one.
    pub fn maybe_hint(mut self, hint: Option<String>) -> Self {
        self.hint = hint.map(String::into_boxed_str).or(self.hint);
        self
    }

    /// Adds a secondary place in the same source.
    pub fn note(mut self, span: Span, text: impl Into<String>) -> Self {
        self.notes.push((span, text.into()));
        self
    }

    /// The second `what` of something allowed once ("`x` is declared twice"): `again`
    /// is underlined, `first` marked; `verb` is the participle ("declared").
    pub(crate) fn twice(
        kind: Kind,
        source: &Arc<Source>,
        what: &str,
        verb: &str,
        again: Span,
        first: Span,
    ) -> Self {
        Self::error(kind, source, again, format!("{what} is {verb} twice"))
            .label(format!("{verb} again here"))
            .note(first, format!("first {verb} here"))
    }

    /// `file:line:column` of the start of the span.
    pub fn location(&self) -> String {
        let (line, column) = self.source.line_col(self.span.start);
        format!("{}:{line}:{column}", self.source.name())
    }

    /// The offending text.
    pub fn text(&self) -> &str {
        self.source.text().get(self.span.clone()).unwrap_or("")
    }

    /// The report as text, with or without terminal colours.
    pub fn render(&self, color: bool) -> String {
        use ariadne::{Config, IndexType, Label, Report, ReportKind};
        let name = self.source.name();
        let kind = match self.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let label = if self.label.is_empty() {
            &self.message
        } else {
            &self.label
        };
        let mut report = Report::build(kind, (name, self.span.clone()))
            .with_config(
                Config::default()
                    .with_color(color)
                    .with_index_type(IndexType::Byte),
            )
            .with_message(&self.message)
            .with_label(Label::new((name, self.span.clone())).with_message(label));
        for (span, text) in &self.notes {
            report.add_label(Label::new((name, span.clone())).with_message(text));
        }
        if let Some(hint) = &self.hint {
            report.set_help(hint);
        }
        let mut out = Vec::new();
        let cache = (name, ariadne::Source::from(self.source.text()));
        // Writing into a Vec cannot fail; a failure would only lose the drawing.
        let _ = report.finish().write(cache, &mut out);
        String::from_utf8_lossy(&out).into_owned()
    }
}

impl fmt::Display for Diagnostic {
    /// One line: `file:line:column: error: message`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let severity = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{}: {severity}: {}", self.location(), self.message)
    }
}

/// Everything a load found: errors and warnings, in source order.
#[derive(Clone, Debug, Default)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// Adds one.
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }

    /// All of them.
    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.0.iter()
    }

    /// Whether any is an error.
    pub fn has_errors(&self) -> bool {
        self.iter().any(|d| d.severity == Severity::Error)
    }

    /// None at all.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Sorts by source and position, so reports read top to bottom.
    pub(crate) fn sort(&mut self) {
        self.0
            .sort_by(|a, b| (a.source.name(), a.span.start).cmp(&(b.source.name(), b.span.start)));
    }

    /// All reports as text, one after the other: each in full with its source lines,
    /// except the compact ones, one line each and every distinct hint once after them.
    pub fn render(&self, color: bool) -> String {
        let mut out: String = self
            .iter()
            .filter(|d| !d.compact)
            .map(|d| d.render(color))
            .collect();
        let mut hints: Vec<&str> = Vec::new();
        for d in self.iter().filter(|d| d.compact) {
            out.push_str(&format!("{d}\n"));
            if let Some(h) = d.hint.as_deref() {
                if !hints.contains(&h) {
                    hints.push(h);
                }
            }
        }
        for h in hints {
            out.push_str(&format!("  help: {h}\n"));
        }
        out
    }
}

impl fmt::Display for Diagnostics {
    /// The rendered reports without colours.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(false))
    }
}

impl std::error::Error for Diagnostics {}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Self(vec![d])
    }
}

/// The candidate closest to a misspelt `name`, if one is close enough to suggest.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| {
            (
                strsim::jaro_winkler(&name.to_lowercase(), &c.to_lowercase()),
                c,
            )
        })
        .filter(|(score, _)| *score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// "did you mean `x`?" for [`Diagnostic::maybe_hint`].
pub(crate) fn suggest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    did_you_mean(name, candidates).map(|c| format!("did you mean `{c}`?"))
}

/// Names as a readable list: "`a`, `b` or `c`".
pub(crate) fn list<'a>(names: impl IntoIterator<Item = &'a str>, or: &str) -> String {
    let names: Vec<String> = names.into_iter().map(|n| format!("`{n}`")).collect();
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} {or} {last}", rest.join(", ")),
    }
}
