//! Diagnostics: an error at a place in a model text, with what was expected and a hint, rendered with a caret.

use crate::lang::lexer::is_invisible;
use crate::lang::span::{SourceFile, Span};
use serde::Serialize;
use std::fmt::{self, Write as _};

/// The most diagnostics [`Diagnostics::render`] shows; the rest are counted in one line.
pub const MAX_RENDERED: usize = 50;

/// The most characters of a source line a rendered diagnostic shows; longer lines are cut around the caret.
pub const MAX_LINE_SHOWN: usize = 160;

/// One error found in a model: where, what, what was expected there, and how to fix it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    /// The one-line message, e.g. "unknown parameter `k9`".
    pub message: String,
    /// Where in the text the error is.
    pub span: Span,
    /// A short label under the caret, e.g. "expected a unit such as N/m".
    pub label: Option<String>,
    /// A suggestion for the fix, when one exists.
    pub hint: Option<String>,
    /// Other places that explain the error, e.g. where a duplicate name was first declared.
    pub notes: Vec<(Span, String)>,
}

impl Diagnostic {
    /// An error with a message at a span.
    pub fn new(span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            message: message.into(),
            span,
            label: None,
            hint: None,
            notes: Vec::new(),
        }
    }

    /// Adds the label shown under the caret.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// Adds a hint.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// Adds a note pointing at another place, e.g. "first declared here".
    pub fn with_note(mut self, span: Span, note: impl Into<String>) -> Self {
        self.notes.push((span, note.into()));
        self
    }

    /// Adds a hint only when one is given.
    pub fn with_optional_hint(mut self, hint: Option<String>) -> Self {
        self.hint = hint;
        self
    }

    /// Renders the diagnostic against its source: `error: ...`, `--> file:line:col`, the line and a caret.
    ///
    /// Invisible characters of the line are shown as `\u{FFFD}`, and a line longer than
    /// [`MAX_LINE_SHOWN`] characters is cut to a window around the caret.
    pub fn render(&self, source: &SourceFile) -> String {
        let start = source.line_column(self.span.start);
        let line: Vec<char> = source.line_text(start.line).chars().collect();
        let width = if self.span.end > self.span.start {
            let end = source.line_column(self.span.end);
            if end.line == start.line {
                (end.column - start.column).max(1)
            } else {
                (line.len() + 1).saturating_sub(start.column).max(1)
            }
        } else {
            1
        };
        let col = (start.column - 1).min(line.len());
        let (from, to) = if line.len() > MAX_LINE_SHOWN {
            let from = col.saturating_sub(MAX_LINE_SHOWN / 3);
            (from, (from + MAX_LINE_SHOWN).min(line.len()))
        } else {
            (0, line.len())
        };
        let cut = "...";
        let mut line_text = String::new();
        if from > 0 {
            line_text.push_str(cut);
        }
        line_text.extend(line[from..to].iter().map(|&c| {
            if c != '\t' && is_invisible(c) {
                '\u{FFFD}'
            } else {
                c
            }
        }));
        if to < line.len() {
            line_text.push_str(cut);
        }
        let width = width.min((to.max(col + 1) - col).max(1));
        let gutter = start.line.to_string().len();
        let pad = " ".repeat(gutter);
        let mut out = String::new();
        let _ = writeln!(out, "error: {}", self.message);
        let _ = writeln!(
            out,
            "{pad}--> {}:{}:{}",
            source.name, start.line, start.column
        );
        let _ = writeln!(out, "{pad} |");
        let _ = writeln!(out, "{} | {}", start.line, line_text);
        let caret_indent: String = (if from > 0 { cut } else { "" })
            .chars()
            .chain(line[from..col].iter().copied())
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        let _ = write!(out, "{pad} | {caret_indent}{}", "^".repeat(width));
        if let Some(label) = &self.label {
            let _ = write!(out, " {label}");
        }
        out.push('\n');
        for (span, note) in &self.notes {
            let at = source.line_column(span.start);
            let _ = writeln!(
                out,
                "{pad} = note: {note} at {}:{}:{}",
                source.name, at.line, at.column
            );
        }
        if let Some(hint) = &self.hint {
            let _ = writeln!(out, "{pad} = hint: {hint}");
        }
        out
    }
}

/// Every error found in one model text, in the order of their places.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    /// The text the errors point into.
    pub source: SourceFile,
    /// The errors, sorted by position.
    pub errors: Vec<Diagnostic>,
}

impl Diagnostics {
    /// Collects errors against a source, sorting them by position.
    pub fn new(source: SourceFile, mut errors: Vec<Diagnostic>) -> Self {
        errors.sort_by_key(|d| (d.span.start, d.span.end));
        errors.dedup();
        Diagnostics { source, errors }
    }

    /// Renders the first [`MAX_RENDERED`] errors, a line counting the rest, then a count line.
    pub fn render(&self) -> String {
        self.render_first(MAX_RENDERED)
    }

    /// Renders the first `max` errors, a line counting the rest, then a count line.
    pub fn render_first(&self, max: usize) -> String {
        let mut out = String::new();
        for e in self.errors.iter().take(max) {
            out.push_str(&e.render(&self.source));
            out.push('\n');
        }
        let n = self.errors.len();
        if n > max {
            let more = n - max;
            let _ = writeln!(
                out,
                "... and {more} more error{} (the first {max} are shown)\n",
                if more == 1 { "" } else { "s" }
            );
        }
        let _ = write!(
            out,
            "{n} error{} in {}",
            if n == 1 { "" } else { "s" },
            self.source.name
        );
        out
    }

    /// Each error as (line, column, message), for tests and tools.
    pub fn positions(&self) -> Vec<(usize, usize, String)> {
        self.errors
            .iter()
            .map(|e| {
                let lc = self.source.line_column(e.span.start);
                (lc.line, lc.column, e.message.clone())
            })
            .collect()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

impl std::error::Error for Diagnostics {}

/// The closest of `candidates` to `name` by edit distance, if it is close enough to be a likely typo.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, c)| (*d, c.to_string()))
        .map(|(_, c)| format!("did you mean `{c}`?"))
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, &cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur.push((prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_caret_under_span() {
        let src = SourceFile::new("m.qov", "param k = 1 N/m\nspring k9 a -- b\n");
        let d = Diagnostic::new(Span::new(23, 25), "unknown parameter `k9`")
            .with_label("not declared")
            .with_hint("did you mean `k`?");
        let r = d.render(&src);
        assert_eq!(
            r,
            "error: unknown parameter `k9`\n --> m.qov:2:8\n  |\n2 | spring k9 a -- b\n  |        ^^ not declared\n  = hint: did you mean `k`?\n"
        );
    }

    #[test]
    fn invisible_characters_in_the_line_are_replaced() {
        let src = SourceFile::new("m.qov", "model \0x\u{1b}[2J\n");
        let d = Diagnostic::new(
            Span::new(6, 7),
            "unexpected character U+0000 (an invisible character)",
        );
        let r = d.render(&src);
        assert!(r.contains("1 | model \u{FFFD}x\u{FFFD}[2J\n"), "{r}");
        assert!(r.contains("  |       ^\n"), "{r}");
        assert!(!r.contains('\0') && !r.contains('\u{1b}'));
    }

    #[test]
    fn long_lines_are_cut_around_the_caret() {
        let text = format!(
            "param x = {} $ {}\n",
            "a".repeat(10_000),
            "b".repeat(10_000)
        );
        let src = SourceFile::new("m.qov", text.as_str());
        let at = 10 + 10_000 + 1;
        let d = Diagnostic::new(Span::new(at, at + 1), "unexpected character `$`");
        let r = d.render(&src);
        assert!(r.len() < 3 * MAX_LINE_SHOWN, "{} bytes", r.len());
        assert!(r.contains("--> m.qov:1:10012"), "{r}");
        let lines: Vec<&str> = r.lines().collect();
        let shown = lines[3].trim_start_matches("1 | ");
        let caret = lines[4].trim_start_matches("  | ");
        // The caret sits under the `$`.
        assert_eq!(
            shown.chars().nth(caret.find('^').unwrap()),
            Some('$'),
            "{r}"
        );
        assert!(shown.starts_with("...") && shown.ends_with("..."));
        assert_eq!(shown.chars().count(), MAX_LINE_SHOWN + 6);
    }

    #[test]
    fn only_the_first_errors_are_rendered() {
        let text = "$\n".repeat(120);
        let src = SourceFile::new("m.qov", text.as_str());
        let errors = (0..120)
            .map(|i| Diagnostic::new(Span::new(2 * i, 2 * i + 1), "bad"))
            .collect();
        let d = Diagnostics::new(src, errors);
        let r = d.render();
        assert_eq!(r.matches("error: bad").count(), MAX_RENDERED);
        assert!(
            r.contains("... and 70 more errors (the first 50 are shown)"),
            "{r}"
        );
        assert!(r.ends_with("120 errors in m.qov"), "{r}");
        assert!(r.contains("m.qov:50:1") && !r.contains("m.qov:51:1"));
        assert_eq!(d.render_first(200).matches("error: bad").count(), 120);
    }

    #[test]
    fn suggestions_only_for_near_names() {
        assert_eq!(
            did_you_mean("ksq", ["ksp", "kt"]).as_deref(),
            Some("did you mean `ksp`?")
        );
        assert_eq!(did_you_mean("zzzz", ["ksp", "kt"]), None);
    }
}

/// A name that is not among those there are, with the names and a suggestion.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{name}`; the {what}s are {}{}", known.join(", "), hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default())]
pub struct UnknownName {
    /// What kind of name (`output`, `parameter`, `DOF`, ...).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names there are.
    pub known: Vec<String>,
    /// A suggestion.
    pub hint: Option<String>,
}

impl UnknownName {
    /// `name` is not among `known`.
    pub fn new<'a>(
        what: &'static str,
        name: &str,
        known: impl IntoIterator<Item = &'a str>,
    ) -> Self {
        let known: Vec<String> = known.into_iter().map(str::to_string).collect();
        UnknownName {
            what,
            name: name.to_string(),
            hint: did_you_mean(name, known.iter().map(String::as_str)),
            known,
        }
    }
}
