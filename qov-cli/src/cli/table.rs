//! The one text-table layout of the readable outputs: each column padded to its widest cell (at least its
//! minimum width), left- or right-aligned, with its own gap before it; a row's last cell, when
//! left-aligned, is not padded.

/// How a column's cells line up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Padded on the right.
    Left,
    /// Padded on the left.
    Right,
}

#[derive(Debug, Clone)]
struct Column {
    align: Align,
    min_width: usize,
    gap: &'static str,
    /// Padded to `min_width` exactly: a longer cell overflows it instead of widening the column.
    fixed: bool,
}

/// Rows of cells laid out in aligned columns.
#[derive(Debug, Clone, Default)]
pub struct TextTable {
    indent: String,
    columns: Vec<Column>,
    rows: Vec<Vec<String>>,
    trim: bool,
}

impl TextTable {
    /// A table whose every line starts with `indent`.
    pub fn new(indent: &str) -> Self {
        TextTable {
            indent: indent.to_string(),
            ..TextTable::default()
        }
    }

    /// Adds a column aligned `align`, as wide as its widest cell and at least `min_width`, `gap` before
    /// it (ignored for the first).
    pub fn column(mut self, align: Align, min_width: usize, gap: &'static str) -> Self {
        self.columns.push(Column {
            align,
            min_width,
            gap,
            fixed: false,
        });
        self
    }

    /// Adds a column of width `width` whatever its cells (a longer one overflows its place, as a fixed
    /// `format!` width does), `gap` before it.
    pub fn fixed(mut self, align: Align, width: usize, gap: &'static str) -> Self {
        self.columns.push(Column {
            align,
            min_width: width,
            gap,
            fixed: true,
        });
        self
    }

    /// Cuts trailing whitespace off every line (for rows whose last cells may be empty).
    pub fn trimmed(mut self) -> Self {
        self.trim = true;
        self
    }

    /// Adds a row; it may have fewer cells than there are columns (more are an error of the caller's).
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    /// The laid-out lines, each ending in a newline.
    pub fn render(&self) -> String {
        let ncols = self.rows.iter().map(Vec::len).max().unwrap_or(0);
        let column = |c: usize| {
            self.columns.get(c).cloned().unwrap_or(Column {
                align: Align::Left,
                min_width: 0,
                gap: "  ",
                fixed: false,
            })
        };
        let widths: Vec<usize> = (0..ncols)
            .map(|c| {
                if column(c).fixed {
                    return column(c).min_width;
                }
                self.rows
                    .iter()
                    .filter_map(|r| r.get(c))
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
                    .max(column(c).min_width)
            })
            .collect();
        let mut out = String::new();
        for row in &self.rows {
            let mut line = self.indent.clone();
            for (c, cell) in row.iter().enumerate() {
                let col = column(c);
                if c > 0 {
                    line.push_str(col.gap);
                }
                let width = widths[c];
                match col.align {
                    Align::Left if c + 1 == row.len() => line.push_str(cell),
                    align => pad(&mut line, cell, width, align),
                }
            }
            if self.trim {
                line.truncate(line.trim_end().len());
            }
            out.push_str(&line);
            out.push('\n');
        }
        out
    }
}

/// Appends `cell` to `line` padded with spaces to `width` characters, aligned `align` (by hand: a
/// `format!` width above 65,535 panics, and a name may be that long).
pub(crate) fn pad(line: &mut String, cell: &str, width: usize, align: Align) {
    let fill = width.saturating_sub(cell.chars().count());
    if align == Align::Right {
        line.extend(std::iter::repeat_n(' ', fill));
    }
    line.push_str(cell);
    if align == Align::Left {
        line.extend(std::iter::repeat_n(' ', fill));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_line_up_and_the_last_left_cell_is_not_padded() {
        let mut t = TextTable::new("  ")
            .column(Align::Left, 0, "")
            .column(Align::Right, 5, "  ")
            .column(Align::Left, 0, "  ");
        t.row(["a", "1.5", "first"]);
        t.row(["longer", "12345.5", "x"]);
        assert_eq!(
            t.render(),
            "  a           1.5  first\n  longer  12345.5  x\n"
        );
    }

    #[test]
    fn a_fixed_column_lets_a_long_cell_overflow() {
        let mut t = TextTable::new("")
            .fixed(Align::Right, 4, "")
            .column(Align::Left, 0, " ");
        t.row(["1", "a"]);
        t.row(["123456", "b"]);
        assert_eq!(t.render(), "   1 a\n123456 b\n");
    }
}
