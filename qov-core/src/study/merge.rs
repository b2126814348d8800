//! Merging shard CSVs into the CSV of the whole study, checking they hold every run exactly once.

use crate::study::StudyError;
use crate::study::csv::CSV_MAGIC;

/// A study's CSV split into its header (every line up to and including the column names) and rows.
struct Parsed<'a> {
    header: &'a str,
    runs: usize,
    columns: usize,
    rows: Vec<(usize, &'a str, usize)>,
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
/// in run order, each row as it was.
pub fn merge_csv(files: &[(String, String)]) -> Result<String, StudyError> {
    let Some((first_name, first_text)) = files.first() else {
        return Err(StudyError::Merge(
            "nothing to merge: give the shards' CSV files".into(),
        ));
    };
    let first = parse_csv(first_name, first_text)?;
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
