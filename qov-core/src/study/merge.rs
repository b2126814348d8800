//! Merging shard CSVs into the CSV of the whole study, checking they hold every run exactly once.

use crate::study::csv::CSV_MAGIC;
use crate::study::{Design, Range, RunList, StudyError};

/// A study's CSV split into its header (every line up to and including the column names) and rows.
struct Parsed<'a> {
    header: &'a str,
    runs: usize,
    columns: usize,
    rows: Vec<(usize, &'a str, usize)>,
}

/// The run list a header defines (its `# design:` and `# vary:` lines), checked against its columns.
fn run_list(name: &str, header: &str, runs: usize) -> Result<RunList, StudyError> {
    let fail = |m: String| StudyError::Merge(format!("`{name}`: {m}"));
    let line = |key: &str| {
        header
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .map(str::trim)
            .ok_or_else(|| fail(format!("the header has no `{key}` line")))
    };
    let design_text = line("# design: ")?;
    let vary = line("# vary: ")?;
    let ranges = vary
        .split_whitespace()
        .map(Range::parse)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| fail(format!("its `# vary:` line: {e}")))?;
    let design = if design_text.starts_with("grid") {
        Design::Grid
    } else {
        // `random, N samples, seed S (SplitMix64)`
        let number = |after: &str| {
            design_text
                .split(after)
                .nth(1)
                .and_then(|t| t.trim_start_matches([',', ' ']).split([' ', ',']).next())
                .and_then(|t| t.parse::<u64>().ok())
        };
        let samples = design_text
            .strip_prefix("random, ")
            .and_then(|t| t.split(' ').next())
            .and_then(|t| t.parse::<usize>().ok());
        match (samples, number("seed")) {
            (Some(samples), Some(seed)) => Design::Random { samples, seed },
            _ => {
                return Err(fail(format!(
                    "its `# design:` line `{design_text}` is neither `grid ...` nor `random, N samples, seed S ...`"
                )));
            }
        }
    };
    let list = RunList::new(ranges, design).map_err(|e| fail(format!("its header: {e}")))?;
    if list.len() != runs {
        return Err(fail(format!(
            "its `# runs: {runs}` line disagrees with its design, which has {} runs",
            list.len()
        )));
    }
    let columns: Vec<&str> = header
        .lines()
        .last()
        .unwrap_or_default()
        .split(',')
        .collect();
    for (j, n) in list.names().enumerate() {
        if columns.get(j + 1) != Some(&n) {
            return Err(fail(format!(
                "column {} is `{}` but the `# vary:` line varies `{n}` there",
                j + 2,
                columns.get(j + 1).copied().unwrap_or("(nothing)")
            )));
        }
    }
    Ok(list)
}

/// Checks every field of a row (`line` of file `name`, line `number`, under `columns`) of run `run`: the varied values
/// are the study's values for that run, the metrics are numbers or empty (undefined).
fn check_row(
    name: &str,
    columns: &[&str],
    list: &RunList,
    run: usize,
    line: &str,
    number: usize,
) -> Result<(), StudyError> {
    let expected = list.run_values(run);
    let fields = line.trim_end_matches(['\n', '\r']).split(',');
    for (c, field) in fields.enumerate().skip(1) {
        let at = || {
            format!(
                "`{name}` line {number}, column {} (`{}`)",
                c + 1,
                columns.get(c).copied().unwrap_or_default()
            )
        };
        let value = if field.is_empty() && c > expected.len() {
            None
        } else {
            Some(field.parse::<f64>().map_err(|_| {
                StudyError::Merge(format!(
                    "{}: `{field}` is not a number{}",
                    at(),
                    if c > expected.len() {
                        " (a metric is a number, or empty where undefined)"
                    } else {
                        ""
                    }
                ))
            })?)
        };
        if let (Some(v), Some(&want)) = (value, expected.get(c - 1))
            && v != want
        {
            return Err(StudyError::Merge(format!(
                "{}: run {run} has `{field}`, but the study's {} gives it {want}; is the file edited, or from another study?",
                at(),
                match list.design() {
                    Design::Grid => "grid",
                    Design::Random { .. } => "random design",
                }
            )));
        }
    }
    Ok(())
}

fn parse_csv<'a>(name: &str, text: &'a str) -> Result<Parsed<'a>, StudyError> {
    let fail = |m: String| StudyError::Merge(format!("`{name}`: {m}"));
    if !text.starts_with(CSV_MAGIC) {
        return Err(fail(format!(
            "not a `qov sweep` CSV (its first line is not `{CSV_MAGIC}`)"
        )));
    }
    let mut offset = 0;
    let mut runs = None;
    let mut header_lines = 0;
    let mut columns = None;
    for line in text.split_inclusive('\n') {
        offset += line.len();
        header_lines += 1;
        let l = line.trim_end_matches(['\n', '\r']);
        if let Some(n) = l.strip_prefix("# runs: ") {
            runs = n.trim().parse::<usize>().ok();
        }
        if !l.starts_with('#') {
            columns = Some(l.split(',').count());
            break;
        }
    }
    let columns = columns
        .ok_or_else(|| fail("the header has no column line (is the file cut short?)".into()))?;
    let runs = runs.ok_or_else(|| fail("the header has no `# runs: N` line".into()))?;
    let header = &text[..offset];
    let mut rows = Vec::new();
    for (k, line) in text[offset..].split_inclusive('\n').enumerate() {
        let number = header_lines + k + 1;
        let l = line.trim_end_matches(['\n', '\r']);
        if l.is_empty() {
            continue;
        }
        if !line.ends_with('\n') {
            return Err(fail(format!(
                "line {number} does not end with a newline (is the file cut short?)"
            )));
        }
        let fields = l.split(',').count();
        if fields != columns {
            return Err(fail(format!(
                "line {number} has {fields} fields but the header has {columns} columns"
            )));
        }
        let first = l.split(',').next().unwrap_or_default();
        let run: usize = first
            .parse()
            .map_err(|_| fail(format!("line {number}: `{first}` is not a run index")))?;
        if run >= runs {
            return Err(fail(format!(
                "line {number}: run {run} is beyond the study's {runs} runs (0 to {})",
                runs.saturating_sub(1)
            )));
        }
        rows.push((run, line, number));
    }
    Ok(Parsed {
        header,
        runs,
        columns,
        rows,
    })
}

/// `0-4, 9, 12-13` (at most `limit` spans, then `...`).
fn spans(indices: &[usize], limit: usize) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        if parts.len() == limit {
            parts.push("...".into());
            break;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// Joins the CSVs of a study's shards (`(name, text)` pairs, in any order) into the CSV of the whole
/// study: checks that every file has the same header (so the same study), that no run is in two files
/// (or twice in one) and that none of the header's `runs` is missing, and writes the header and the rows
/// in run order, each row as it was. Every field of every row is checked: the varied values must be
/// the study's values of that run (from the header's design and ranges), the metrics numbers or empty.
pub fn merge_csv(files: &[(String, String)]) -> Result<String, StudyError> {
    let Some((first_name, first_text)) = files.first() else {
        return Err(StudyError::Merge(
            "nothing to merge: give the shards' CSV files".into(),
        ));
    };
    let first = parse_csv(first_name, first_text)?;
    let list = run_list(first_name, first.header, first.runs)?;
    let columns: Vec<&str> = first
        .header
        .lines()
        .last()
        .unwrap_or_default()
        .split(',')
        .collect();
    let mut seen: Vec<Option<(usize, usize)>> = vec![None; first.runs];
    let mut rows: Vec<Option<&str>> = vec![None; first.runs];
    for (f, (name, text)) in files.iter().enumerate() {
        let parsed = if f == 0 {
            None
        } else {
            Some(parse_csv(name, text)?)
        };
        let p = parsed.as_ref().unwrap_or(&first);
        if p.header != first.header {
            let a: Vec<&str> = first.header.lines().collect();
            let b: Vec<&str> = p.header.lines().collect();
            let at = (0..a.len().max(b.len()))
                .find(|&i| a.get(i) != b.get(i))
                .unwrap_or(0);
            return Err(StudyError::Merge(format!(
                "`{name}` is not a shard of the same study as `{first_name}`: header line {} reads\n  {}\nagainst\n  {}",
                at + 1,
                b.get(at).copied().unwrap_or("(nothing)"),
                a.get(at).copied().unwrap_or("(nothing)"),
            )));
        }
        debug_assert_eq!(p.columns, first.columns);
        for &(run, line, number) in &p.rows {
            check_row(name, &columns, &list, run, line, number)?;
            if let Some((other, other_line)) = seen[run] {
                return Err(StudyError::Merge(format!(
                    "run {run} is in `{}` (line {other_line}) and again in `{name}` (line {number}); \
                     was a shard given twice?",
                    files[other].0
                )));
            }
            seen[run] = Some((f, number));
            rows[run] = Some(line);
        }
    }
    let missing: Vec<usize> = (0..first.runs).filter(|&r| seen[r].is_none()).collect();
    if !missing.is_empty() {
        return Err(StudyError::Merge(format!(
            "the files hold {} of the study's {} runs; missing: {} (is a shard's file missing?)",
            first.runs - missing.len(),
            first.runs,
            spans(&missing, 8)
        )));
    }
    let mut out = String::with_capacity(files.iter().map(|(_, t)| t.len()).sum());
    out.push_str(first.header);
    for line in rows.into_iter().flatten() {
        out.push_str(line);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{csv_header, csv_row};

    /// A study's whole CSV: `a` and `b` varied, one metric (undefined for every third run).
    fn study(design: Design, vary: &[&str]) -> (RunList, String) {
        let ranges = vary.iter().map(|t| Range::parse(t).unwrap()).collect();
        let list = RunList::new(ranges, design).unwrap();
        let texts: Vec<String> = list.ranges().iter().map(Range::text).collect();
        let comments = vec![
            "model: toy".to_string(),
            format!("design: {}", list.describe()),
            format!("vary: {}", texts.join(" ")),
        ];
        let names: Vec<&str> = list.names().chain(["m.peak"]).collect();
        let mut out = csv_header(list.len(), &comments, names.iter().copied());
        for r in 0..list.len() {
            let v = list.run_values(r);
            out.push_str(&csv_row(r, &v, &[(r % 3 != 0).then_some(v[0] + v[1])]));
        }
        (list, out)
    }

    /// The CSV with field `column` (0-based) of run `run`'s row replaced by `field`.
    fn edit(csv: &str, run: usize, column: usize, field: &str) -> String {
        csv.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                if !l.starts_with('#') && f[0] == run.to_string() {
                    f[column] = field;
                }
                f.join(",") + "\n"
            })
            .collect()
    }

    fn merge(text: String) -> Result<String, StudyError> {
        merge_csv(&[("s.csv".to_string(), text)])
    }

    #[test]
    fn every_field_of_every_row_is_checked() {
        let (_, whole) = study(Design::Grid, &["a=0:1:4", "b=10:20:3"]);
        assert_eq!(merge(whole.clone()).unwrap(), whole);
        // Header: 2 + 3 comment lines and the columns (line 6); run 4 is on line 11.
        let e = merge(edit(&whole, 4, 3, "abc")).unwrap_err().to_string();
        assert!(
            e.contains("`s.csv` line 11, column 4 (`m.peak`)")
                && e.contains("`abc` is not a number"),
            "{e}"
        );
        let e = merge(edit(&whole, 4, 1, "x1")).unwrap_err().to_string();
        assert!(e.contains("line 11, column 2 (`a`)"), "{e}");
        // Run 4 is a = 1/3, b = 15: a value off the grid is named with the grid's.
        let e = merge(edit(&whole, 4, 2, "16")).unwrap_err().to_string();
        assert!(
            e.contains("column 3 (`b`)")
                && e.contains("run 4 has `16`")
                && e.contains("gives it 15"),
            "{e}"
        );
        let e = merge(edit(&whole, 4, 2, "")).unwrap_err().to_string();
        assert!(
            e.contains("column 3 (`b`)") && e.contains("not a number"),
            "{e}"
        );
        // A metric may be empty (undefined) or any number.
        assert!(merge(edit(&whole, 4, 3, "")).is_ok());
        assert!(merge(edit(&whole, 4, 3, "-1.5e-300")).is_ok());
        // A random design is checked against its seed's draws.
        let random = Design::Random {
            samples: 6,
            seed: 7,
        };
        let (list, csv) = study(random, &["a=0:1", "b=-5:5"]);
        assert_eq!(merge(csv.clone()).unwrap(), csv);
        let e = merge(edit(&csv, 2, 1, "0.5")).unwrap_err().to_string();
        let want = list.run_values(2)[0];
        assert!(e.contains(&format!("gives it {want}")), "{e}");
        // A header whose design and columns disagree.
        let e = merge(csv.replace("run,a,b", "run,b,a"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column 2 is `b`"), "{e}");
    }
}
