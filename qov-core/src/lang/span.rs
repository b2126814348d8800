//! Byte spans into model text and their line/column positions.

use serde::Serialize;

/// A half-open byte range `start..end` into one source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
pub struct Span {
    /// First byte of the range.
    pub start: usize,
    /// One past the last byte of the range.
    pub end: usize,
}

impl Span {
    /// A span covering `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both `self` and `other`.
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

/// A model text with its name (a path or a built-in model name), able to map spans to lines and columns.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The name shown in diagnostics, e.g. `models/quarter-7dof.qov`.
    pub name: String,
    /// The full text.
    pub text: String,
    line_starts: Vec<usize>,
}

/// A 1-based line and column (columns count characters, not bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LineColumn {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column number, in characters.
    pub column: usize,
}

impl SourceFile {
    /// Wraps a text under a display name.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// The line and column of a byte offset (clamped to the text).
    pub fn line_column(&self, offset: usize) -> LineColumn {
        let offset = self.clamp(offset);
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        // A leading byte-order mark is skipped by the tokenizer and is no column of line 1.
        let from = if line == 0 {
            self.bom_len().min(offset)
        } else {
            self.line_starts[line]
        };
        let column = self.text[from..offset].chars().count() + 1;
        LineColumn {
            line: line + 1,
            column,
        }
    }

    /// The text of a 1-based line, without its line break.
    pub fn line_text(&self, line: usize) -> &str {
        let start = if line == 1 {
            self.bom_len()
        } else {
            self.line_starts[line - 1]
        };
        let end = self
            .line_starts
            .get(line)
            .map(|&e| e - 1)
            .unwrap_or(self.text.len());
        self.text[start..end].trim_end_matches('\r')
    }

    /// The text under a span.
    pub fn slice(&self, span: Span) -> &str {
        &self.text[self.clamp(span.start)..self.clamp(span.end)]
    }

    fn bom_len(&self) -> usize {
        if self.text.starts_with(crate::lang::lexer::BOM) {
            crate::lang::lexer::BOM.len_utf8()
        } else {
            0
        }
    }

    fn clamp(&self, mut offset: usize) -> usize {
        offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        offset
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_of_offsets() {
        let f = SourceFile::new("t", "ab\ncdé\n\nx");
        assert_eq!(f.line_column(0), LineColumn { line: 1, column: 1 });
        assert_eq!(f.line_column(3), LineColumn { line: 2, column: 1 });
        assert_eq!(f.line_column(5), LineColumn { line: 2, column: 3 });
        assert_eq!(f.line_column(8), LineColumn { line: 3, column: 1 });
        assert_eq!(f.line_column(9), LineColumn { line: 4, column: 1 });
        assert_eq!(f.line_column(100), LineColumn { line: 4, column: 2 });
        assert_eq!(f.line_text(2), "cdé");
        assert_eq!(f.line_text(4), "x");
    }

    #[test]
    fn a_byte_order_mark_is_no_column() {
        let f = SourceFile::new("t", "\u{feff}ab\ncd");
        assert_eq!(f.line_column(3), LineColumn { line: 1, column: 1 });
        assert_eq!(f.line_column(4), LineColumn { line: 1, column: 2 });
        assert_eq!(f.line_column(0), LineColumn { line: 1, column: 1 });
        assert_eq!(f.line_text(1), "ab");
        assert_eq!(f.line_column(6), LineColumn { line: 2, column: 1 });
    }
}
