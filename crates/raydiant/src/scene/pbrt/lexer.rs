//! pbrt-v4's tokens: words (directives, numbers, `true`/`false`), quoted strings and brackets,
//! with `#` comments to the end of the line. Each token keeps its byte offset, turned into a line
//! and column only for a message.

use crate::error::{Error, Location};
use std::path::Path;
use std::sync::Arc;

/// A token and where it starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Token<'a> {
    /// What it is.
    pub kind: Kind<'a>,
    /// Its first byte in the file.
    pub at: usize,
}

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind<'a> {
    /// An unquoted word: a directive, a number, `true` or `false`.
    Word(&'a str),
    /// A quoted string, without its quotes (escapes are resolved when it is read).
    Str(&'a str),
    /// `[`.
    Open,
    /// `]`.
    Close,
}

/// A file's text, cut into tokens on demand.
pub struct Lexer<'a> {
    /// The file, for messages.
    pub file: Arc<Path>,
    src: &'a str,
    pos: usize,
    peeked: Option<Token<'a>>,
    /// Byte offsets at which lines start, for line and column.
    line_starts: Vec<usize>,
}

impl<'a> Lexer<'a> {
    /// Tokens of `src`, the text of `file`.
    pub fn new(file: Arc<Path>, src: &'a str) -> Lexer<'a> {
        let mut line_starts = vec![0];
        line_starts.extend(
            src.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Lexer {
            file,
            src,
            pos: 0,
            peeked: None,
            line_starts,
        }
    }

    /// The place of byte `at`.
    pub fn location(&self, at: usize) -> Location {
        let line = self.line_starts.partition_point(|&s| s <= at).max(1);
        let start = self.line_starts[line - 1];
        let column = self.src[start..at.min(self.src.len()).max(start)]
            .chars()
            .count()
            + 1;
        Location::new(&self.file, line as u32, column as u32)
    }

    /// An error at byte `at`.
    pub fn error(&self, at: usize, message: impl Into<String>) -> Error {
        self.location(at).error(message)
    }

    /// The place after the last token (for "the file ends ...").
    pub fn end(&self) -> usize {
        self.src.len()
    }

    /// The next token, without taking it.
    pub fn peek(&mut self) -> Result<Option<Token<'a>>, Error> {
        if self.peeked.is_none() {
            self.peeked = self.scan()?;
        }
        Ok(self.peeked)
    }

    /// The next token.
    pub fn next(&mut self) -> Result<Option<Token<'a>>, Error> {
        match self.peeked.take() {
            Some(t) => Ok(Some(t)),
            None => self.scan(),
        }
    }

    fn scan(&mut self) -> Result<Option<Token<'a>>, Error> {
        let b = self.src.as_bytes();
        loop {
            while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos < b.len() && b[self.pos] == b'#' {
                while self.pos < b.len() && b[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        if self.pos >= b.len() {
            return Ok(None);
        }
        let at = self.pos;
        let kind = match b[at] {
            b'[' => {
                self.pos += 1;
                Kind::Open
            }
            b']' => {
                self.pos += 1;
                Kind::Close
            }
            b'"' => {
                let mut i = at + 1;
                loop {
                    match b.get(i) {
                        None => return Err(self.error(at, "a string that is never closed")),
                        Some(b'\n') => {
                            return Err(
                                self.error(at, "a string that runs past the end of its line")
                            )
                        }
                        Some(b'\\') => i += 2,
                        Some(b'"') => break,
                        Some(_) => i += 1,
                    }
                }
                self.pos = i + 1;
                Kind::Str(&self.src[at + 1..i.min(self.src.len())])
            }
            _ => {
                let mut i = at;
                while i < b.len()
                    && !b[i].is_ascii_whitespace()
                    && !matches!(b[i], b'[' | b']' | b'"' | b'#')
                {
                    i += 1;
                }
                // (a multi-byte character is part of a word: find its end on a char boundary)
                while !self.src.is_char_boundary(i) {
                    i += 1;
                }
                self.pos = i;
                Kind::Word(&self.src[at..i])
            }
        };
        Ok(Some(Token { kind, at }))
    }
}

/// A quoted string's text with its escapes (`\n`, `\t`, `\\`, `\"` ...) resolved.
pub fn unescape(s: &str) -> String {
    if !s.contains('\\') {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some('r') => out.push('\r'),
            Some('b') => out.push('\u{8}'),
            Some('f') => out.push('\u{c}'),
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_with_their_places() {
        let src = "Shape \"sphere\" # a comment [ \"no\"\n  \"float radius\" [ 2.5 ]\n";
        let mut l = Lexer::new(Arc::from(Path::new("a.pbrt")), src);
        let mut kinds = Vec::new();
        while let Some(t) = l.next().unwrap() {
            kinds.push((t.kind, l.location(t.at).to_string()));
        }
        assert_eq!(
            kinds,
            vec![
                (Kind::Word("Shape"), "a.pbrt:1:1".to_string()),
                (Kind::Str("sphere"), "a.pbrt:1:7".into()),
                (Kind::Str("float radius"), "a.pbrt:2:3".into()),
                (Kind::Open, "a.pbrt:2:18".into()),
                (Kind::Word("2.5"), "a.pbrt:2:20".into()),
                (Kind::Close, "a.pbrt:2:24".into()),
            ]
        );
        let mut l = Lexer::new(Arc::from(Path::new("b.pbrt")), "Shape \"sph");
        l.next().unwrap();
        let e = l.next().unwrap_err().to_string();
        assert_eq!(e, "b.pbrt:1:7: a string that is never closed");
        assert_eq!(unescape(r#"a\"b\\c\n"#), "a\"b\\c\n");
    }
}
