//! Writing the report: the folder is built beside its target and swapped in whole when complete
//! ([`qov::core::output::FolderOutput`]), so a failed or killed run leaves the previous report (or
//! nothing), never a half-written one; and the CSV text of the study's figures and tables.

use qov::core::output::{FolderKind, FolderOutput, Ownership, Policy};
use qov::core::study::report::Columns;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The report folder: qov's marker file in it lists the files it wrote, so that a later report
/// replaces it and a folder holding anything else is refused.
pub const REPORT_FOLDER: FolderKind = FolderKind {
    what: "part of a report",
    ownership: Ownership::Marker(".qov-report"),
};

/// A report being written: files go into the partial folder, which replaces the target on
/// [`Staged::commit`].
pub struct Staged {
    dir: PathBuf,
    folder: RefCell<FolderOutput>,
}

impl Staged {
    /// Checks the target and creates the partial folder beside it; fails early if it cannot be written.
    pub fn new(target: &Path, policy: &Policy) -> Result<Self, String> {
        let mut folder =
            FolderOutput::open(target, &REPORT_FOLDER, policy).map_err(|e| e.to_string())?;
        crate::cli::args::print_notes(folder.take_notes());
        Ok(Staged {
            dir: folder.dir().to_path_buf(),
            folder: RefCell::new(folder),
        })
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes one file into the partial folder.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> Result<(), String> {
        self.folder
            .borrow_mut()
            .write(name, contents)
            .map_err(|e| e.to_string())
    }

    /// Replaces the target folder with the finished report.
    pub fn commit(self) -> Result<PathBuf, String> {
        let mut folder = self.folder.into_inner();
        // The figures' pictures are written into the folder by the plotting code: list them all.
        let entries = std::fs::read_dir(&self.dir)
            .map_err(|e| format!("cannot read `{}`: {e}", self.dir.display()))?;
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if !name.starts_with('.') {
                folder.record(&name);
            }
        }
        let shown = folder.path().to_path_buf();
        folder.commit().map_err(|e| e.to_string())?;
        Ok(shown)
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
