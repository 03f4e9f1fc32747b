//! The parser: winnow combinators over the lexer's tokens, building the [`super::ast`] nodes.
//!
//! A syntax error stops the parse at the first mistake (no cascade of follow-on
//! errors): it names what was expected and what was found, where.

use super::ast::*;
use super::diagnostics::{did_you_mean, Diagnostic, Kind, Source, Span};
use super::lexer::{ident_name, lex, unquote, Token, TokenKind};
use std::sync::Arc;
use winnow::combinator::{alt, cut_err, opt, preceded, repeat, separated, terminated};
use winnow::error::{AddContext, ErrMode, ParserError};
use winnow::prelude::*;
use winnow::stream::{Stream, TokenSlice};
use winnow::token::any;

type Tokens<'i> = TokenSlice<'i, Token<'i>>;
type PResult<O> = ModalResult<O, SyntaxError>;

/// What a parser expected, as its messages say it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    /// A literal token, shown in backticks.
    Tok(&'static str),
    /// A description ("an expression").
    What(&'static str),
}

/// Context attached to parsers with `.context`.
#[derive(Clone, Copy, Debug)]
enum Ctx {
    /// Added to the expected set when the parser failed on its first token.
    Expected(Expect),
    /// What was being read (the innermost one is reported).
    While(&'static str),
}

/// The parser's error: where it failed and what would have fitted there (the token
/// found is looked up from `remaining` when the error is reported).
#[derive(Clone, Debug)]
pub(crate) struct SyntaxError {
    /// Tokens left at the failure (smaller: further into the file).
    remaining: usize,
    expected: Vec<Expect>,
    reading: Option<&'static str>,
}

impl<'i> ParserError<Tokens<'i>> for SyntaxError {
    type Inner = Self;

    fn from_input(input: &Tokens<'i>) -> Self {
        Self {
            remaining: input.eof_offset(),
            expected: Vec::new(),
            reading: None,
        }
    }

    fn or(mut self, other: Self) -> Self {
        match self.remaining.cmp(&other.remaining) {
            std::cmp::Ordering::Less => self,
            std::cmp::Ordering::Greater => other,
            std::cmp::Ordering::Equal => {
                for e in other.expected {
                    if !self.expected.contains(&e) {
                        self.expected.push(e);
                    }
                }
                self.reading = self.reading.or(other.reading);
                self
            }
        }
    }

    fn into_inner(self) -> Result<Self, Self> {
        Ok(self)
    }
}

impl<'i> AddContext<Tokens<'i>, Ctx> for SyntaxError {
    fn add_context(
        mut self,
        input: &Tokens<'i>,
        start: &<Tokens<'i> as Stream>::Checkpoint,
        ctx: Ctx,
    ) -> Self {
        let mut at_start = input.clone();
        at_start.reset(start);
        match ctx {
            Ctx::Expected(e) if at_start.eof_offset() == self.remaining => {
                if !self.expected.contains(&e) {
                    self.expected.push(e);
                }
            }
            Ctx::Expected(_) => {}
            Ctx::While(what) => self.reading = self.reading.or(Some(what)),
        }
        self
    }
}

fn token<'i>(
    kind: TokenKind,
    expect: Expect,
) -> impl Parser<Tokens<'i>, &'i Token<'i>, ErrMode<SyntaxError>> {
    any.verify(move |t: &Token| t.kind == kind)
        .context(Ctx::Expected(expect))
}

fn sym<'i>(
    kind: TokenKind,
    text: &'static str,
) -> impl Parser<Tokens<'i>, &'i Token<'i>, ErrMode<SyntaxError>> {
    token(kind, Expect::Tok(text))
}

fn kw<'i>(word: &'static str) -> impl Parser<Tokens<'i>, &'i Token<'i>, ErrMode<SyntaxError>> {
    any.verify(move |t: &Token| t.kind == TokenKind::Keyword && t.text == word)
        .context(Ctx::Expected(Expect::Tok(word)))
}

fn ident_as<'i>(what: &'static str) -> impl Parser<Tokens<'i>, Ident, ErrMode<SyntaxError>> {
    token(TokenKind::Ident, Expect::What(what)).map(|t| Ident {
        name: ident_name(t.text),
        span: t.span.clone(),
    })
}

fn semi(i: &mut Tokens<'_>) -> PResult<()> {
    cut_err(sym(TokenKind::Semi, ";")).void().parse_next(i)
}

/// `model Name "description" {element ";"} [equation {connect ";"}] [annotation ";"] end Name ";"`
fn model(i: &mut Tokens<'_>) -> PResult<Model> {
    kw("model").parse_next(i)?;
    let name = cut_err(ident_as("the model's name")).parse_next(i)?;
    let description = string_comment(i)?;
    let elements = repeat(0.., terminated(element, semi)).parse_next(i)?;
    let equation = opt(kw("equation")).parse_next(i)?.is_some();
    let connections = match equation {
        true => repeat(0.., terminated(connect, semi)).parse_next(i)?,
        false => Vec::new(),
    };
    let annotation = opt(terminated(annotation, semi))
        .parse_next(i)?
        .unwrap_or_default();
    let end_expected = if annotation.is_empty() {
        Expect::What(if !equation {
            "a declaration, `equation`, `annotation` or `end`"
        } else {
            "`connect(...)`, `annotation` or `end`"
        })
    } else {
        Expect::Tok("end")
    };
    cut_err(
        any.verify(|t: &Token| t.kind == TokenKind::Keyword && t.text == "end")
            .context(Ctx::Expected(end_expected)),
    )
    .parse_next(i)?;
    let end_name = cut_err(ident_as("the model's name")).parse_next(i)?;
    semi(i)?;
    cut_err(token(
        TokenKind::Eof,
        Expect::What("the end of the file (one model per file)"),
    ))
    .parse_next(i)?;
    Ok(Model {
        name,
        description,
        elements,
        connections,
        annotation,
        end_name,
    })
}

fn element(i: &mut Tokens<'_>) -> PResult<Element> {
    alt((
        parameter.map(Element::Parameter),
        component.map(Element::Component),
    ))
    .parse_next(i)
}

/// `parameter (Real|Integer|Boolean) name = expression description`
fn parameter(i: &mut Tokens<'_>) -> PResult<Parameter> {
    kw("parameter").parse_next(i)?;
    cut_err(|i: &mut Tokens<'_>| {
        let ty = token(
            TokenKind::Ident,
            Expect::What("`Real`, `Integer` or `Boolean`"),
        )
        .verify(|t: &Token| matches!(t.text, "Real" | "Integer" | "Boolean"))
        .map(|t| Ident {
            name: t.text.to_string(),
            span: t.span.clone(),
        })
        .parse_next(i)?;
        let name = ident_as("the parameter's name").parse_next(i)?;
        sym(TokenKind::Equals, "=").parse_next(i)?;
        let value = expression(i)?;
        let description = string_comment(i)?;
        Ok(Parameter {
            ty,
            name,
            value,
            description,
        })
    })
    .context(Ctx::While("a parameter declaration"))
    .parse_next(i)
}

/// `TypeName name [(modification {, modification})] description [annotation]`
fn component(i: &mut Tokens<'_>) -> PResult<Component> {
    let type_name = ident_as("a declaration").parse_next(i)?;
    cut_err(move |i: &mut Tokens<'_>| {
        let name = ident_as("the component's name").parse_next(i)?;
        let modifications = opt(arguments(modification))
            .parse_next(i)?
            .unwrap_or_default();
        let description = string_comment(i)?;
        let annotation = opt(annotation).parse_next(i)?.unwrap_or_default();
        Ok(Component {
            type_name: type_name.clone(),
            name,
            modifications,
            description,
            annotation,
        })
    })
    .context(Ctx::While("a component declaration"))
    .parse_next(i)
}

/// `( [item {, item}] )`
fn arguments<'i, O>(
    item: impl Parser<Tokens<'i>, O, ErrMode<SyntaxError>>,
) -> impl Parser<Tokens<'i>, Vec<O>, ErrMode<SyntaxError>> {
    preceded(
        sym(TokenKind::LParen, "("),
        cut_err(terminated(
            separated(0.., item, sym(TokenKind::Comma, ",")),
            // Where `)` fails, a `,` would have fitted as well.
            sym(TokenKind::RParen, ")").context(Ctx::Expected(Expect::Tok(","))),
        )),
    )
}

/// `name = expression`
fn modification(i: &mut Tokens<'_>) -> PResult<Modification> {
    let name = ident_as("a variable name").parse_next(i)?;
    cut_err(sym(TokenKind::Equals, "=")).parse_next(i)?;
    let value = cut_err(expression).parse_next(i)?;
    Ok(Modification { name, value })
}

/// `connect(a.x, b.y) description`
fn connect(i: &mut Tokens<'_>) -> PResult<Connect> {
    let start = kw("connect").parse_next(i)?.span.start;
    cut_err(move |i: &mut Tokens<'_>| {
        sym(TokenKind::LParen, "(").parse_next(i)?;
        let a = var_ref(i)?;
        sym(TokenKind::Comma, ",").parse_next(i)?;
        let b = var_ref(i)?;
        let end = sym(TokenKind::RParen, ")").parse_next(i)?.span.end;
        string_comment(i)?;
        Ok(Connect {
            a,
            b,
            span: start..end,
        })
    })
    .context(Ctx::While("a connect equation"))
    .parse_next(i)
}

/// `component.variable`
fn var_ref(i: &mut Tokens<'_>) -> PResult<VarRef> {
    let component = ident_as("a component name").parse_next(i)?;
    sym(TokenKind::Dot, ".").parse_next(i)?;
    let variable = ident_as("a variable name").parse_next(i)?;
    Ok(VarRef {
        span: component.span.start..variable.span.end,
        component,
        variable,
    })
}

/// `[STRING {+ STRING}]`
fn string_comment(i: &mut Tokens<'_>) -> PResult<Option<String>> {
    let string =
        || token(TokenKind::Str, Expect::What("a description string")).map(|t| unquote(t.text));
    let Some(first) = opt(string()).parse_next(i)? else {
        return Ok(None);
    };
    let rest: Vec<String> =
        repeat(0.., preceded(sym(TokenKind::Plus, "+"), cut_err(string()))).parse_next(i)?;
    Ok(Some(first + &rest.concat()))
}

/// `annotation(arg {, arg})`
fn annotation(i: &mut Tokens<'_>) -> PResult<Vec<AnnotationArg>> {
    preceded(kw("annotation"), cut_err(arguments(annotation_arg)))
        .context(Ctx::While("an annotation"))
        .parse_next(i)
}

/// `name [(arg {, arg})] [= expression]`
fn annotation_arg(i: &mut Tokens<'_>) -> PResult<AnnotationArg> {
    let name = ident_as("an annotation name").parse_next(i)?;
    let args = opt(arguments(annotation_arg))
        .parse_next(i)?
        .unwrap_or_default();
    let value = opt(preceded(sym(TokenKind::Equals, "="), cut_err(expression))).parse_next(i)?;
    let end = value.as_ref().map_or_else(
        || {
            i.previous_tokens()
                .next()
                .map_or(name.span.end, |t| t.span.end)
        },
        |v| v.span.end,
    );
    Ok(AnnotationArg {
        span: name.span.start..end,
        name,
        args,
        value,
    })
}

fn binary(op: BinOp, lhs: Expr, rhs: Expr) -> Expr {
    Expr {
        span: lhs.span.start..rhs.span.end,
        kind: ExprKind::Binary(op, Box::new(lhs), Box::new(rhs)),
    }
}

/// `[+|-] term {(+|-) term}` (MLS §3.2: the sign applies to the first term)
fn expression(i: &mut Tokens<'_>) -> PResult<Expr> {
    let sign = opt(alt((sym(TokenKind::Plus, "+"), sym(TokenKind::Minus, "-")))).parse_next(i)?;
    let mut lhs = term(i)?;
    if let Some(sign) = sign {
        if sign.kind == TokenKind::Minus {
            lhs = Expr {
                span: sign.span.start..lhs.span.end,
                kind: ExprKind::Neg(Box::new(lhs)),
            };
        }
    }
    binary_level(
        i,
        lhs,
        [
            (TokenKind::Plus, "+", BinOp::Add),
            (TokenKind::Minus, "-", BinOp::Sub),
        ],
        term,
    )
}

/// `factor {(*|/) factor}`
fn term(i: &mut Tokens<'_>) -> PResult<Expr> {
    let lhs = factor(i)?;
    binary_level(
        i,
        lhs,
        [
            (TokenKind::Star, "*", BinOp::Mul),
            (TokenKind::Slash, "/", BinOp::Div),
        ],
        factor,
    )
}

/// `lhs {op operand}`, left-associative, for the two operators `ops`.
fn binary_level(
    i: &mut Tokens<'_>,
    lhs: Expr,
    ops: [(TokenKind, &'static str, BinOp); 2],
    operand: fn(&mut Tokens<'_>) -> PResult<Expr>,
) -> PResult<Expr> {
    let [(k1, t1, op1), (k2, t2, op2)] = ops;
    let op = alt((sym(k1, t1).value(op1), sym(k2, t2).value(op2)));
    let rest: Vec<(BinOp, Expr)> = repeat(0.., (op, cut_err(operand))).parse_next(i)?;
    Ok(rest.into_iter().fold(lhs, |l, (op, r)| binary(op, l, r)))
}

/// `primary [^ primary]` (not associative, as in Modelica)
fn factor(i: &mut Tokens<'_>) -> PResult<Expr> {
    let base = primary(i)?;
    match opt(preceded(sym(TokenKind::Caret, "^"), cut_err(primary))).parse_next(i)? {
        Some(exponent) => Ok(binary(BinOp::Pow, base, exponent)),
        None => Ok(base),
    }
}

/// A number, string, `true`/`false`, a name, or `( expression )`.
fn primary(i: &mut Tokens<'_>) -> PResult<Expr> {
    let literal = any.verify_map(|t: &Token| {
        let kind = match t.kind {
            TokenKind::Integer => ExprKind::Integer(t.text.parse().ok()?),
            TokenKind::Real => ExprKind::Real(t.text.parse().ok()?),
            TokenKind::Str => ExprKind::Str(unquote(t.text)),
            TokenKind::Keyword if t.text == "true" => ExprKind::Bool(true),
            TokenKind::Keyword if t.text == "false" => ExprKind::Bool(false),
            _ => return None,
        };
        Some(Expr {
            kind,
            span: t.span.clone(),
        })
    });
    let name = (
        ident_as("a name"),
        repeat(
            0..,
            preceded(sym(TokenKind::Dot, "."), cut_err(ident_as("a name"))),
        ),
    )
        .map(|(first, rest): (Ident, Vec<Ident>)| {
            let parts: Vec<Ident> = std::iter::once(first).chain(rest).collect();
            Expr {
                span: parts[0].span.start..parts[parts.len() - 1].span.end,
                kind: ExprKind::Name(parts),
            }
        });
    let parens = (
        sym(TokenKind::LParen, "("),
        cut_err((expression, sym(TokenKind::RParen, ")"))),
    )
        .map(|(open, (e, close)): (&Token, (Expr, &Token))| Expr {
            span: open.span.start..close.span.end,
            kind: e.kind,
        });
    alt((literal, name, parens))
        .context(Ctx::Expected(Expect::What("an expression")))
        .parse_next(i)
}

/// `name[.name] = expression`: one override as the command line's `--set` gives it.
fn assignment(i: &mut Tokens<'_>) -> PResult<(Vec<Ident>, Expr)> {
    let target = separated(1.., ident_as("a name"), sym(TokenKind::Dot, ".")).parse_next(i)?;
    cut_err(sym(TokenKind::Equals, "=")).parse_next(i)?;
    let value = cut_err(expression).parse_next(i)?;
    cut_err(token(TokenKind::Eof, Expect::What("the end of the value"))).parse_next(i)?;
    Ok((target, value))
}

fn run<O>(
    source: &Arc<Source>,
    parser: impl FnOnce(&mut Tokens<'_>) -> PResult<O>,
) -> Result<O, Diagnostic> {
    let tokens = lex(source)?;
    within_limits(source, &tokens)?;
    let mut input = Tokens::new(&tokens);
    parser(&mut input).map_err(|e| match e {
        ErrMode::Backtrack(e) | ErrMode::Cut(e) => report(source, &tokens, e),
        ErrMode::Incomplete(_) => unreachable!("token slices are complete"),
    })
}

/// Parses a whole system file.
pub fn parse_model(source: &Arc<Source>) -> Result<Model, Diagnostic> {
    let m = run(source, model)?;
    if m.end_name.name != m.name.name {
        return Err(Diagnostic::error(
            Kind::EndName,
            source,
            m.end_name.span.clone(),
            format!("`end {};` closes `model {}`", m.end_name.name, m.name.name),
        )
        .label("not the model's name")
        .note(m.name.span.clone(), "the model is declared here")
        .hint(format!("write `end {};`", m.name.name)));
    }
    Ok(m)
}

/// Parses `name = expression` or `component.variable = expression`.
pub fn parse_assignment(source: &Arc<Source>) -> Result<(Vec<Ident>, Expr), Diagnostic> {
    run(source, assignment)
}

/// The deepest nesting of parentheses the parser accepts.
pub(crate) const MAX_NESTING: usize = 32;
/// The most operators one declaration, equation or `--set` value may hold.
pub(crate) const MAX_OPERATORS: usize = 1000;

/// Refuses input nested or chained beyond the limits before it is parsed: the parser and
/// the evaluator recurse once per level, and a hostile file must not exhaust the stack.
fn within_limits(source: &Arc<Source>, tokens: &[Token]) -> Result<(), Diagnostic> {
    let (mut depth, mut operators) = (0usize, 0usize);
    for t in tokens {
        match t.kind {
            TokenKind::LParen => depth += 1,
            TokenKind::RParen => depth = depth.saturating_sub(1),
            TokenKind::Semi => operators = 0,
            TokenKind::Plus
            | TokenKind::Minus
            | TokenKind::Star
            | TokenKind::Slash
            | TokenKind::Caret => operators += 1,
            _ => {}
        }
        if depth > MAX_NESTING {
            return Err(Diagnostic::error(
                Kind::Syntax,
                source,
                t.span.clone(),
                format!("parentheses nested more than {MAX_NESTING} deep"),
            )
            .label("too deep here")
            .hint(format!(
                "the system language accepts at most {MAX_NESTING} levels of parentheses"
            )));
        }
        if operators > MAX_OPERATORS {
            return Err(Diagnostic::error(
                Kind::Syntax,
                source,
                t.span.clone(),
                format!("more than {MAX_OPERATORS} operators in one statement"),
            )
            .label("too many here")
            .hint(format!(
                "the system language accepts at most {MAX_OPERATORS} operators in a \
                 declaration, an equation or a --set value; compute long expressions \
                 in parameters"
            )));
        }
    }
    Ok(())
}

fn render(e: &Expect) -> String {
    match e {
        Expect::Tok(t) => format!("`{t}`"),
        Expect::What(w) => (*w).to_string(),
    }
}

fn report(source: &Arc<Source>, tokens: &[Token], e: SyntaxError) -> Diagnostic {
    let at = tokens
        .len()
        .saturating_sub(e.remaining)
        .min(tokens.len() - 1);
    let (kind, text, span) = (tokens[at].kind, tokens[at].text, tokens[at].span.clone());
    let found = tokens[at].describe();
    let previous = at.checked_sub(1).map(|p| tokens[p].span.clone());
    // The identifiers just before the failure, where a misspelt keyword shows.
    let before = tokens[at.saturating_sub(3)..at]
        .iter()
        .filter(|t| t.kind == TokenKind::Ident)
        .map(|t| t.text);
    let expected: Vec<String> = e.expected.iter().map(render).collect();
    let expected = match expected.split_last() {
        None => "something else".to_string(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    };
    let reading = e.reading.map_or(String::new(), |r| format!(" in {r}"));
    let message = format!("expected {expected}{reading}, found {found}");
    let on_new_line = |prev: &Span| source.line_col(prev.end).0 < source.line_col(span.start).0;
    match &previous {
        // A forgotten `;` shows at the end of the line it belongs to, not on the next.
        Some(prev) if e.expected.contains(&Expect::Tok(";")) && on_new_line(prev) => {
            Diagnostic::error(Kind::Syntax, source, prev.clone(), message)
                .label("`;` missing after this")
                .hint("end every declaration and equation with `;`")
        }
        _ => {
            let misspelt = before.clone().find_map(|w| {
                did_you_mean(
                    w,
                    [
                        "parameter",
                        "equation",
                        "connect",
                        "annotation",
                        "model",
                        "end",
                    ],
                )
                .map(|k| (w, k))
            });
            let hint = match (misspelt, kind) {
                (Some((w, k)), _) => {
                    format!("`{w}` is read as a name here; did you mean the keyword `{k}`?")
                }
                (None, TokenKind::Keyword) if previous.as_ref().is_some_and(|p| &source.text()[p.clone()] == ".") => format!(
                    "`{text}` is a reserved word of Modelica: write the name quoted, as in `Strategy.'{text}'`"
                ),
                (None, TokenKind::Keyword) => format!(
                    "`{text}` is a reserved word of Modelica; the system language uses only \
                     model, parameter, equation, connect, annotation, end, true and false"
                ),
                (None, TokenKind::Other) => format!(
                    "`{text}` is Modelica, but not part of the system language's subset \
                     (see SYSTEM_LANGUAGE.md)"
                ),
                _ => "the system language is a subset of Modelica; its grammar is in \
                      SYSTEM_LANGUAGE.md"
                    .to_string(),
            };
            Diagnostic::error(Kind::Syntax, source, span, message)
                .label(if found.starts_with("a ") || found.starts_with("the ") {
                    format!("{found} is not expected here")
                } else {
                    format!("unexpected {found}")
                })
                .hint(hint)
        }
    }
}
