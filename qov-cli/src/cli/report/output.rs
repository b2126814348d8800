//! Writing the report: the folder is built in a sibling temporary folder and moved into place at the end,
//! so a failed run leaves the previous report (or nothing), never a half-written one; and the CSV text of
//! the study's figures and tables.

use qov::core::study::report::Columns;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// A report being written: files go into `staging`, which replaces `target` on [`Staged::commit`].
pub struct Staged {
    target: PathBuf,
    staging: PathBuf,
}

impl Staged {
    /// Creates the staging folder beside `target`; fails early if the parent cannot be written.
    pub fn new(target: &Path) -> Result<Self, String> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.exists() && !target.is_dir() {
            return Err(format!(
                "`{}` exists and is not a folder; choose another --out",
                target.display()
            ));
        }
        fs::create_dir_all(&parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "report".into());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = fs::remove_dir_all(&staging);
        fs::create_dir(&staging)
            .map_err(|e| format!("cannot write in `{}`: {e}", parent.display()))?;
        Ok(Staged {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Writes one file into the staging folder.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> Result<(), String> {
        let path = self.staging.join(name);
        fs::write(&path, contents).map_err(|e| format!("cannot write `{}`: {e}", path.display()))
    }

    /// Replaces the target folder with the finished report.
    pub fn commit(self) -> Result<PathBuf, String> {
        let old = self.staging.with_extension("old");
        if self.target.exists() {
            fs::rename(&self.target, &old)
                .map_err(|e| format!("cannot replace `{}`: {e}", self.target.display()))?;
        }
        fs::rename(&self.staging, &self.target)
            .map_err(|e| format!("cannot move the report to `{}`: {e}", self.target.display()))?;
        let _ = fs::remove_dir_all(&old);
        Ok(self.target.clone())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // Reached with the staging folder still present only when the report failed part-way.
        let _ = fs::remove_dir_all(&self.staging);
    }
}

/// A CSV with a header row: the x column, then one column per series (a missing value is `NaN`).
pub fn columns_csv(data: &Columns) -> String {
    let mut out = String::new();
    out.push_str(&data.x_name);
    for (name, _) in &data.columns {
        out.push(',');
        out.push_str(name);
    }
    out.push('\n');
    for (i, xi) in data.x.iter().enumerate() {
        let _ = write!(out, "{xi}");
        for (_, v) in &data.columns {
            let _ = write!(out, ",{}", v.get(i).copied().unwrap_or(f64::NAN));
        }
        out.push('\n');
    }
    out
}

/// A table as CSV: the header row, then one line per row (cells as shown, joined by commas).
pub fn table_csv(header: &[String], rows: &[Vec<String>]) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r.join(","));
        out.push('\n');
    }
    out
}
