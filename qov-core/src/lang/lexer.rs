//! The .qov tokenizer: identifiers, numbers, strings, punctuation and line breaks, with spans.

use crate::lang::diagnostic::Diagnostic;
use crate::lang::span::Span;

/// What kind of token.
#[derive(Debug, Clone, PartialEq)]
pub enum TokenKind {
    /// A name: letters, digits and `_`, not starting with a digit.
    Ident(String),
    /// A decimal number as written (sign not included).
    Number(String),
    /// A double-quoted string, escapes resolved.
    Str(String),
    /// `--`, the link between two ends of an element.
    Link,
    /// One of `= ( ) , * / + - ^ :`.
    Punct(char),
    /// The end of a line (statements end at line breaks).
    Newline,
    /// The end of the text.
    Eof,
}

/// A token with its place in the text.
#[derive(Debug, Clone, PartialEq)]
pub struct Token {
    /// The kind and payload.
    pub kind: TokenKind,
    /// Where it was written.
    pub span: Span,
}

impl TokenKind {
    /// A short description for "expected X, found Y" messages.
    pub fn describe(&self) -> String {
        match self {
            TokenKind::Ident(s) => format!("`{s}`"),
            TokenKind::Number(s) => format!("number `{s}`"),
            TokenKind::Str(_) => "a string".into(),
            TokenKind::Link => "`--`".into(),
            TokenKind::Punct(c) => format!("`{c}`"),
            TokenKind::Newline => "end of line".into(),
            TokenKind::Eof => "end of file".into(),
        }
    }
}

/// The byte-order mark, skipped at the start of a text.
pub const BOM: char = '\u{feff}';

/// Whether a character shows as nothing (or moves the cursor) on a terminal: control characters,
/// spaces other than the plain one, and format characters such as zero-width spaces and bidi marks.
pub fn is_invisible(c: char) -> bool {
    c.is_control()
        || (c.is_whitespace() && c != ' ')
        || matches!(c,
            '\u{00ad}' | '\u{034f}' | '\u{061c}' | '\u{115f}' | '\u{1160}' | '\u{17b4}' | '\u{17b5}'
            | '\u{180b}'..='\u{180f}' | '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}'
            | '\u{2060}'..='\u{206f}' | '\u{3164}' | '\u{fe00}'..='\u{fe0f}' | '\u{feff}'
            | '\u{ffa0}' | '\u{fff0}'..='\u{fffb}' | '\u{e0000}'..='\u{e0fff}')
}

/// The largest model text the tokenizer reads, in bytes.
pub const MAX_MODEL_BYTES: usize = 4 << 20;

/// The most errors collected from one text; reading stops after them with one more error saying so.
pub const MAX_ERRORS: usize = 1000;

/// The error that ends reading at byte `at` after [`MAX_ERRORS`] errors.
pub fn stopped(at: usize) -> Diagnostic {
    Diagnostic::new(
        Span::new(at, at),
        format!("too many errors: reading stopped here after {MAX_ERRORS}"),
    )
    .with_hint("fix the errors above and check the file again")
}

/// A character's code point as `U+0000`.
pub fn code_point(c: char) -> String {
    format!("U+{:04X}", u32::from(c))
}

/// Splits a text into tokens; lexical errors are collected and the bad characters skipped.
pub fn tokenize(text: &str) -> (Vec<Token>, Vec<Diagnostic>) {
    let bytes = text.as_bytes();
    let mut tokens = Vec::new();
    let mut errors = Vec::new();
    // A byte-order mark at the start (as some editors write) is not part of the model.
    let mut i = if text.starts_with(BOM) {
        BOM.len_utf8()
    } else {
        0
    };
    if text.len() > MAX_MODEL_BYTES {
        errors.push(
            Diagnostic::new(
                Span::new(0, 0),
                format!(
                    "model text too large: {} bytes, more than the limit of {} MiB",
                    text.len(),
                    MAX_MODEL_BYTES >> 20
                ),
            )
            .with_hint("a model file is a few kilobytes; check that this is the file you meant"),
        );
        i = bytes.len();
    }
    while i < bytes.len() {
        if errors.len() >= MAX_ERRORS && !matches!(bytes[i], b' ' | b'\t' | b'\r' | b'\n') {
            errors.push(stopped(i));
            break;
        }
        let c = text[i..].chars().next().unwrap_or('\0');
        let start = i;
        match c {
            '\n' => {
                tokens.push(Token {
                    kind: TokenKind::Newline,
                    span: Span::new(i, i + 1),
                });
                i += 1;
            }
            ' ' | '\t' | '\r' => i += 1,
            '#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            '"' => {
                i += 1;
                let mut s = String::new();
                let mut closed = false;
                while i < bytes.len() {
                    let ch = text[i..].chars().next().unwrap_or('\0');
                    match ch {
                        '"' => {
                            i += 1;
                            closed = true;
                            break;
                        }
                        '\n' => break,
                        '\\' => {
                            let next = text[i + 1..].chars().next();
                            match next {
                                Some('"') => s.push('"'),
                                Some('\\') => s.push('\\'),
                                Some('n') => s.push('\n'),
                                Some(other) => {
                                    errors.push(
                                        Diagnostic::new(
                                            Span::new(i, i + 1 + other.len_utf8()),
                                            if is_invisible(other) {
                                                format!(
                                                    "unknown escape: `\\` before {} (an invisible character) in a string",
                                                    code_point(other)
                                                )
                                            } else {
                                                format!("unknown escape `\\{other}` in a string")
                                            },
                                        )
                                        .with_hint("the escapes are \\\" \\\\ and \\n"),
                                    );
                                }
                                None => {}
                            }
                            i += 1 + next.map_or(0, char::len_utf8);
                        }
                        _ => {
                            s.push(ch);
                            i += ch.len_utf8();
                        }
                    }
                }
                if !closed {
                    errors.push(
                        Diagnostic::new(Span::new(start, i), "unterminated string")
                            .with_label("this string has no closing `\"` on its line")
                            .with_hint(
                                "close the description with `\"` before the end of the line",
                            ),
                    );
                }
                tokens.push(Token {
                    kind: TokenKind::Str(s),
                    span: Span::new(start, i),
                });
            }
            '-' if bytes.get(i + 1) == Some(&b'-') => {
                tokens.push(Token {
                    kind: TokenKind::Link,
                    span: Span::new(i, i + 2),
                });
                i += 2;
            }
            '=' | '(' | ')' | ',' | '*' | '/' | '+' | '-' | '^' | ':' => {
                tokens.push(Token {
                    kind: TokenKind::Punct(c),
                    span: Span::new(i, i + 1),
                });
                i += 1;
            }
            c if c.is_ascii_digit()
                || (c == '.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) =>
            {
                while i < bytes.len()
                    && (bytes[i].is_ascii_digit() || bytes[i] == b'.' || bytes[i] == b'_')
                {
                    i += 1;
                }
                if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                    let mut j = i + 1;
                    if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                        j += 1;
                    }
                    if j < bytes.len() && bytes[j].is_ascii_digit() {
                        i = j;
                        while i < bytes.len() && bytes[i].is_ascii_digit() {
                            i += 1;
                        }
                    }
                }
                tokens.push(Token {
                    kind: TokenKind::Number(text[start..i].to_string()),
                    span: Span::new(start, i),
                });
            }
            c if c.is_alphabetic() || c == '_' => {
                while i < bytes.len() {
                    let ch = text[i..].chars().next().unwrap_or('\0');
                    if ch.is_alphanumeric() || ch == '_' {
                        i += ch.len_utf8();
                    } else {
                        break;
                    }
                }
                tokens.push(Token {
                    kind: TokenKind::Ident(text[start..i].to_string()),
                    span: Span::new(start, i),
                });
            }
            other => {
                i += other.len_utf8();
                let (shown, hint) = if is_invisible(other) {
                    (
                        format!("{} (an invisible character)", code_point(other)),
                        "remove it: it may have come from copying text; comments start with `#`",
                    )
                } else {
                    (
                        format!("`{other}`"),
                        "comments start with `#`; names use letters, digits and `_`",
                    )
                };
                errors.push(
                    Diagnostic::new(Span::new(start, i), format!("unexpected character {shown}"))
                        .with_hint(hint),
                );
            }
        }
    }
    tokens.push(Token {
        kind: TokenKind::Eof,
        span: Span::new(text.len(), text.len()),
    });
    (tokens, errors)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(t: &str) -> Vec<TokenKind> {
        tokenize(t).0.into_iter().map(|t| t.kind).collect()
    }

    #[test]
    fn tokens_of_a_line() {
        use TokenKind::*;
        assert_eq!(
            kinds("spring k1 head -- pelvis # c\nparam m = 1.5e3 kg \"a \\\"b\\\"\""),
            vec![
                Ident("spring".into()),
                Ident("k1".into()),
                Ident("head".into()),
                Link,
                Ident("pelvis".into()),
                Newline,
                Ident("param".into()),
                Ident("m".into()),
                Punct('='),
                Number("1.5e3".into()),
                Ident("kg".into()),
                Str("a \"b\"".into()),
                Eof
            ]
        );
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        use TokenKind::*;
        let (tokens, errs) = tokenize("\u{feff}model m\n");
        assert!(errs.is_empty(), "{errs:?}");
        assert_eq!(tokens[0].kind, Ident("model".into()));
        assert_eq!(tokens[0].span, Span::new(3, 8));
        // Anywhere else it is an invisible character, shown by its code point.
        let (_, errs) = tokenize("model \u{feff}m\n");
        assert_eq!(
            errs[0].message,
            "unexpected character U+FEFF (an invisible character)"
        );
    }

    #[test]
    fn invisible_characters_are_named_by_code_point() {
        for (text, shown) in [
            ("a \0 b", "U+0000"),
            ("a \u{1b} b", "U+001B"),
            ("a \u{200b} b", "U+200B"),
            ("a \u{a0} b", "U+00A0"),
            ("a \u{202e} b", "U+202E"),
        ] {
            let (_, errs) = tokenize(text);
            assert_eq!(errs.len(), 1, "{text:?}");
            assert_eq!(
                errs[0].message,
                format!("unexpected character {shown} (an invisible character)")
            );
            assert!(!errs[0].message.chars().any(is_invisible));
        }
        let (_, errs) = tokenize("a $ b");
        assert_eq!(errs[0].message, "unexpected character `$`");
    }

    #[test]
    fn bad_characters_and_open_strings_are_errors() {
        let (_, errs) = tokenize("a $ b\n\"open\nx");
        assert_eq!(errs.len(), 2);
        assert_eq!(errs[0].span, Span::new(2, 3));
        assert!(errs[1].message.contains("unterminated"));
    }
}
