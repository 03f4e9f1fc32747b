//! Tokens of the Modelica subset (Modelica Language Specification §2.3): identifiers,
//! reserved words, numbers, strings and symbols; whitespace and both comment styles
//! are skipped.

use super::diagnostics::{Diagnostic, Kind, Source, Span};
use std::sync::Arc;

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TokenKind {
    Ident,
    /// A reserved word (`model`, `end`, `parameter`, `true`, ...).
    Keyword,
    /// An unsigned integer literal.
    Integer,
    /// An unsigned real literal (with `.` or an exponent).
    Real,
    /// A string literal; the token's text keeps the quotes.
    Str,
    LParen,
    RParen,
    Comma,
    Semi,
    Dot,
    Equals,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    /// A Modelica symbol outside the subset (`{`, `:=`, `<`, ...), so that the parser
    /// can say it does not expect it.
    Other,
    /// The end of the text (always the last token).
    Eof,
}

/// One token: its kind, its text and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Token<'s> {
    pub kind: TokenKind,
    pub text: &'s str,
    pub span: Span,
}

impl winnow::stream::Location for Token<'_> {
    fn previous_token_end(&self) -> usize {
        self.span.end
    }
    fn current_token_start(&self) -> usize {
        self.span.start
    }
}

impl Token<'_> {
    /// The token as the parser's messages name it.
    pub fn describe(&self) -> String {
        match self.kind {
            TokenKind::Eof => "the end of the file".into(),
            TokenKind::Keyword => format!("keyword `{}`", self.text),
            TokenKind::Str => "a string".into(),
            _ => format!("`{}`", self.text),
        }
    }
}

/// Modelica's reserved words (MLS §2.3.3).
const KEYWORDS: &[&str] = &[
    "algorithm",
    "and",
    "annotation",
    "block",
    "break",
    "class",
    "connect",
    "connector",
    "constant",
    "constrainedby",
    "der",
    "discrete",
    "each",
    "else",
    "elseif",
    "elsewhen",
    "encapsulated",
    "end",
    "enumeration",
    "equation",
    "expandable",
    "extends",
    "external",
    "false",
    "final",
    "flow",
    "for",
    "function",
    "if",
    "import",
    "impure",
    "in",
    "initial",
    "inner",
    "input",
    "loop",
    "model",
    "not",
    "operator",
    "or",
    "outer",
    "output",
    "package",
    "parameter",
    "partial",
    "protected",
    "public",
    "pure",
    "record",
    "redeclare",
    "replaceable",
    "return",
    "stream",
    "then",
    "true",
    "type",
    "when",
    "while",
    "within",
];

/// Splits `source` into tokens, ending with [`TokenKind::Eof`].
pub fn lex(source: &Arc<Source>) -> Result<Vec<Token<'_>>, Diagnostic> {
    Lexer {
        source,
        text: source.text(),
        pos: 0,
    }
    .run()
}

struct Lexer<'s> {
    source: &'s Arc<Source>,
    text: &'s str,
    pos: usize,
}

impl<'s> Lexer<'s> {
    fn run(mut self) -> Result<Vec<Token<'s>>, Diagnostic> {
        let mut tokens = Vec::new();
        loop {
            self.skip_trivia()?;
            let start = self.pos;
            let Some(c) = self.peek(0) else {
                tokens.push(Token {
                    kind: TokenKind::Eof,
                    text: "",
                    span: start..start,
                });
                return Ok(tokens);
            };
            let kind = match c {
                c if c.is_ascii_alphabetic() || c == '_' => self.word(),
                c if c.is_ascii_digit() => self.number()?,
                '"' => self.string()?,
                '\'' => self.quoted()?,
                _ => self.symbol(c)?,
            };
            tokens.push(Token {
                kind,
                text: &self.text[start..self.pos],
                span: start..self.pos,
            });
        }
    }

    fn peek(&self, ahead: usize) -> Option<char> {
        self.text[self.pos..].chars().nth(ahead)
    }

    fn bump_while(&mut self, f: impl Fn(char) -> bool) {
        let rest = &self.text[self.pos..];
        self.pos += rest.find(|c| !f(c)).unwrap_or(rest.len());
    }

    fn error(&self, span: Span, message: &str, label: &str, hint: &str) -> Diagnostic {
        Diagnostic::error(Kind::Syntax, self.source, span, message)
            .label(label)
            .hint(hint)
    }

    fn skip_trivia(&mut self) -> Result<(), Diagnostic> {
        loop {
            self.bump_while(char::is_whitespace);
            let rest = &self.text[self.pos..];
            if rest.starts_with("//") {
                self.bump_while(|c| c != '\n');
            } else if rest.starts_with("/*") {
                match rest.strip_prefix("/*").and_then(|r| r.find("*/")) {
                    Some(end) => self.pos += end + 4,
                    None => {
                        return Err(self.error(
                            self.pos..self.pos + 2,
                            "this comment is never closed",
                            "the comment starts here",
                            "close it with `*/` (Modelica comments do not nest)",
                        ))
                    }
                }
            } else {
                return Ok(());
            }
        }
    }

    fn word(&mut self) -> TokenKind {
        let start = self.pos;
        self.bump_while(|c| c.is_ascii_alphanumeric() || c == '_');
        if KEYWORDS.contains(&&self.text[start..self.pos]) {
            TokenKind::Keyword
        } else {
            TokenKind::Ident
        }
    }

    /// `digits [ "." [digits] ] [ ("e"|"E") ["+"|"-"] digits ]` (MLS §2.4.1).
    fn number(&mut self) -> Result<TokenKind, Diagnostic> {
        let start = self.pos;
        let digit = |c: char| c.is_ascii_digit();
        self.bump_while(digit);
        let mut kind = TokenKind::Integer;
        if self.peek(0) == Some('.') {
            self.pos += 1;
            self.bump_while(digit);
            kind = TokenKind::Real;
        }
        if matches!(self.peek(0), Some('e' | 'E')) {
            self.pos += 1;
            if matches!(self.peek(0), Some('+' | '-')) {
                self.pos += 1;
            }
            let exponent = self.pos;
            self.bump_while(digit);
            if self.pos == exponent {
                return Err(self.error(
                    start..self.pos,
                    "a number's exponent has no digits",
                    "this number is cut short",
                    "write the exponent's digits, as in `2e-3`",
                ));
            }
            kind = TokenKind::Real;
        }
        if kind == TokenKind::Integer && self.text[start..self.pos].parse::<i32>().is_err() {
            return Err(self.error(
                start..self.pos,
                "this integer does not fit a 32-bit Integer",
                "too large",
                "Integer values lie in [-2147483648, 2147483647]; write a Real (e.g. `3e9`) where a Real is meant",
            ));
        }
        Ok(kind)
    }

    /// A quoted identifier `'...'` (MLS §2.3.1), which may spell a reserved word:
    /// `Strategy.'constant'`.
    fn quoted(&mut self) -> Result<TokenKind, Diagnostic> {
        let start = self.pos;
        let mut chars = self.text[start + 1..].char_indices();
        while let Some((i, c)) = chars.next() {
            match c {
                '\'' if i > 0 => {
                    self.pos = start + 1 + i + 1;
                    return Ok(TokenKind::Ident);
                }
                '\\' => {
                    chars.next();
                }
                '\n' | '\'' => break,
                _ => {}
            }
        }
        Err(self.error(
            start..start + 1,
            "this quoted identifier is never closed",
            "the identifier starts here",
            "close it with `'` on the same line, as in `Strategy.'constant'`",
        ))
    }

    /// A string literal with the escapes of MLS §2.4.6.
    fn string(&mut self) -> Result<TokenKind, Diagnostic> {
        let start = self.pos;
        let mut chars = self.text[start + 1..].char_indices();
        while let Some((i, c)) = chars.next() {
            match c {
                '"' => {
                    self.pos = start + 1 + i + 1;
                    return Ok(TokenKind::Str);
                }
                '\\' => {
                    chars.next();
                }
                _ => {}
            }
        }
        Err(self.error(
            start..start + 1,
            "this string is never closed",
            "the string starts here",
            "close it with `\"`; write `\\\"` for a quote inside it",
        ))
    }

    fn symbol(&mut self, c: char) -> Result<TokenKind, Diagnostic> {
        use TokenKind::*;
        let start = self.pos;
        let two = self.text[start..].get(..2).unwrap_or("");
        if matches!(
            two,
            ":=" | "==" | "<=" | ">=" | "<>" | ".+" | ".-" | ".*" | "./" | ".^"
        ) {
            self.pos += 2;
            return Ok(Other);
        }
        self.pos += c.len_utf8();
        Ok(match c {
            '(' => LParen,
            ')' => RParen,
            ',' => Comma,
            ';' => Semi,
            '.' => Dot,
            '=' => Equals,
            '+' => Plus,
            '-' => Minus,
            '*' => Star,
            '/' => Slash,
            '^' => Caret,
            '{' | '}' | '[' | ']' | ':' | '<' | '>' => Other,
            _ => {
                return Err(self.error(
                    start..self.pos,
                    &format!("`{c}` is not a character of Modelica outside strings and comments"),
                    "unexpected character",
                    "remove it, or put it in a string or a comment",
                ))
            }
        })
    }
}

/// How Modelica writes `name`: as it is, or quoted where it is a reserved word or not
/// an identifier (`constant` → `'constant'`).
pub fn written(name: &str) -> String {
    let plain = name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&name);
    if plain {
        name.to_string()
    } else {
        format!("'{}'", name.replace('\\', "\\\\").replace('\'', "\\'"))
    }
}

/// An identifier's name: a quoted identifier without its quotes (`'constant'` names
/// the FMU's `constant`).
pub fn ident_name(text: &str) -> String {
    if text.starts_with('\'') {
        unquote(text)
    } else {
        text.to_string()
    }
}

/// The value of a string literal's (or quoted identifier's) text: quotes removed,
/// escapes resolved.
pub fn unquote(text: &str) -> String {
    let inner = &text[1..text.len() - 1];
    let mut out = String::with_capacity(inner.len());
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some('r') => out.push('\r'),
            Some('a') => out.push('\x07'),
            Some('b') => out.push('\x08'),
            Some('f') => out.push('\x0c'),
            Some('v') => out.push('\x0b'),
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<(TokenKind, String)> {
        let source = Source::new("t.mo", text);
        lex(&source)
            .unwrap()
            .into_iter()
            .map(|t| (t.kind, t.text.to_string()))
            .collect()
    }

    #[test]
    fn numbers_words_strings_and_comments() {
        use TokenKind::*;
        let k = kinds("model m // c\n /* a\n b */ x = 2e-3 + 1. + 7 \"a \\\" b\" := 'constant';");
        let expect = [
            (Keyword, "model"),
            (Ident, "m"),
            (Ident, "x"),
            (Equals, "="),
            (Real, "2e-3"),
            (Plus, "+"),
            (Real, "1."),
            (Plus, "+"),
            (Integer, "7"),
            (Str, "\"a \\\" b\""),
            (Other, ":="),
            (Ident, "'constant'"),
            (Semi, ";"),
            (Eof, ""),
        ];
        assert_eq!(k.len(), expect.len());
        for ((kind, text), (ek, et)) in k.iter().zip(expect) {
            assert_eq!((kind, text.as_str()), (&ek, et));
        }
        assert_eq!(unquote("\"a \\\" b\\n\""), "a \" b\n");
        assert_eq!(ident_name("'constant'"), "constant");
        assert_eq!(
            (written("constant"), written("wait_cycle")),
            ("'constant'".into(), "wait_cycle".into())
        );
    }

    #[test]
    fn errors_point_at_the_start() {
        let source = Source::new("t.mo", "x = 1;\n  /* open");
        let e = lex(&source).unwrap_err();
        assert_eq!((e.location(), e.text()), ("t.mo:2:3".into(), "/*"));
        let source = Source::new("t.mo", "x = 5e-;");
        let e = lex(&source).unwrap_err();
        assert_eq!((e.location(), e.text()), ("t.mo:1:5".into(), "5e-"));
    }
}
