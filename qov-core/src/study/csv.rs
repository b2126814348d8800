//! The study's CSV: the header (the study's definition and the column names) and one row per run.

use std::fmt::Write as _;

/// The first line of every study's CSV.
pub const CSV_MAGIC: &str = "# qov sweep";

/// A number for the CSV: the shortest text that reads back to the same `f64` (of two such texts equally
/// near, the one ending in an even digit, in plain notation), in plain notation for magnitudes from 1e-4
/// to 1e15 and in exponent notation (`1.5e-7`) outside; `None` is empty.
pub fn format_number(value: Option<f64>) -> String {
    let mut out = String::new();
    write_number(&mut out, value);
    out
}

/// [`format_number`] appended to `out` (no string of its own).
fn write_number(out: &mut String, value: Option<f64>) {
    // Writing to a String cannot fail.
    let _ = match value {
        None => Ok(()),
        Some(v) if v == 0.0 || !v.is_finite() => write!(out, "{v}"),
        Some(v) if (1e-4..1e15).contains(&v.abs()) => {
            // The shortest round-trip digits by zmij (Schubfach), several times faster than `{v}`,
            // which prints the same digits but for a tie (it rounds up, zmij to even); zmij writes
            // whole numbers with ".0", which `{v}` does not (tested against `{v}`).
            let mut buffer = zmij::Buffer::new();
            let text = buffer.format_finite(v);
            if text.contains('e') {
                write!(out, "{v}")
            } else {
                out.push_str(text.strip_suffix(".0").unwrap_or(text));
                Ok(())
            }
        }
        Some(v) => write!(out, "{v:e}"),
    };
}

/// The CSV header: the magic line, `# runs: T`, one `# ` line per comment, and the column names
/// (`run`, the varied names, the metric names).
pub fn csv_header<'a>(
    runs: usize,
    comments: &[String],
    columns: impl IntoIterator<Item = &'a str>,
) -> String {
    let mut out = format!("{CSV_MAGIC}\n# runs: {runs}\n");
    for c in comments {
        for line in c.lines() {
            let _ = writeln!(out, "# {line}");
        }
    }
    out.push_str("run");
    for c in columns {
        out.push(',');
        out.push_str(c);
    }
    out.push('\n');
    out
}

/// One CSV row: the run index, its varied values, its metrics.
pub fn csv_row(run: usize, values: &[f64], metrics: &[Option<f64>]) -> String {
    // About 24 characters a number (a full-precision f64 and its comma).
    let mut out = String::with_capacity(8 + 24 * (values.len() + metrics.len()));
    let _ = write!(out, "{run}");
    for v in values {
        out.push(',');
        write_number(&mut out, Some(*v));
    }
    for m in metrics {
        out.push(',');
        write_number(&mut out, *m);
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly() {
        for v in [0.1, 1.0 / 3.0, 1e-7, -2.5e-12, 6.02e23, 12345.678, -0.0] {
            let t = format_number(Some(v));
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{t}");
        }
        assert_eq!(format_number(Some(1e-7)), "1e-7");
        assert_eq!(format_number(Some(2500.0)), "2500");
        assert_eq!(format_number(None), "");
    }

    /// The CSV's numbers as `{v}` and `{v:e}` print them, but for a tie between two shortest texts in
    /// plain notation, which [`format_number`] rounds to even: for random values of every magnitude and
    /// sign and the values at and around the notation's boundaries and powers of ten.
    #[test]
    fn numbers_print_as_the_standard_formatting_does() {
        let reference = |v: f64| {
            if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
                format!("{v}")
            } else {
                format!("{v:e}")
            }
        };
        let mut values = vec![
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.0,
            -0.0,
            1e-4,
            1e15,
        ];
        for e in -330..=310 {
            let p = 10f64.powi(e);
            for v in [p, p.next_up(), p.next_down(), 3.0 * p, 0.1 * 7.0 * p] {
                values.extend([v, -v]);
            }
        }
        let mut rng = crate::time::road::SplitMix64::new(7);
        for _ in 0..200_000 {
            // Random bits: every exponent equally likely.
            values.push(f64::from_bits(rng.next_u64()));
            // Random values of the magnitudes metrics have.
            values.push((rng.next_f64() - 0.5) * 10f64.powi((rng.next_u64() % 20) as i32 - 8));
            // Whole numbers and short decimals.
            values.push(
                (rng.next_u64() % 100_000) as f64
                    / [1.0, 10.0, 100.0, 1000.0][(rng.next_u64() % 4) as usize],
            );
        }
        let mut ties = 0;
        for v in values {
            let (text, expected) = (format_number(Some(v)), reference(v));
            if text != expected {
                // Only a tie between two shortest texts may differ (zmij rounds it to even, `{v}`
                // up): both read back to v exactly, and they differ in their last digit only, by one,
                // the CSV's even.
                assert_eq!(
                    text.parse::<f64>().map(f64::to_bits),
                    Ok(v.to_bits()),
                    "{text}"
                );
                let (head, last) = text.split_at(text.len() - 1);
                let (expected_head, expected_last) = expected.split_at(expected.len() - 1);
                let digit = |s: &str| s.parse::<u32>().ok();
                let one_below_and_even = digit(last)
                    .zip(digit(expected_last))
                    .is_some_and(|(d, e)| d % 2 == 0 && d + 1 == e);
                assert!(
                    head == expected_head && one_below_and_even,
                    "{v:?}: {text} against {expected}"
                );
                ties += 1;
            }
        }
        println!("{ties} ties printed differently from {{v}}");
        // Some (the random values include ties, which only the zmij path prints differently), few.
        assert!((1..1000).contains(&ties), "{ties}");
    }
}
