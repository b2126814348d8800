//! The output of `qov sweep` (a temporary file renamed into place when whole, or stdout), and
//! `qov sweep --merge`, which joins the CSVs of a study's shards.

use crate::cli::error::CliError;
use qov::core::study;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The output file: a temporary file beside it, opened before any work and renamed into place when
/// complete.
pub struct OutFile {
    path: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl OutFile {
    /// Checks `path` and opens a temporary file beside it.
    pub fn open(path: &Path) -> Result<Self, CliError> {
        crate::cli::check_replaceable(path, "--out")?;
        if path.is_dir() {
            return Err(CliError::Invalid(format!(
                "--out `{}` is a folder; give a file name, e.g. `{}`",
                path.display(),
                path.join("sweep.csv").display()
            )));
        }
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if dir.exists() && !dir.is_dir() {
            return Err(CliError::Invalid(format!(
                "cannot write --out `{}`: `{}` is a file, not a folder",
                path.display(),
                dir.display()
            )));
        }
        let fail = |source| CliError::Write {
            path: path.display().to_string(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(fail)?;
        let temp = tempfile::Builder::new()
            .prefix(".qov-sweep-")
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(fail)?;
        Ok(OutFile {
            path: path.to_path_buf(),
            temp,
        })
    }

    /// Renames the temporary file into place.
    fn persist(self) -> Result<(), CliError> {
        let path = self.path.display().to_string();
        self.temp.persist(&self.path).map_err(|e| CliError::Write {
            path,
            source: e.error,
        })?;
        Ok(())
    }
}

/// Where the CSV goes: the temporary file, or a string for stdout.
pub enum Sink {
    File(std::io::BufWriter<OutFile>),
    Stdout(String),
}

impl std::io::Write for OutFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.temp.as_file_mut().write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.temp.as_file_mut().flush()
    }
}

impl Sink {
    /// Appends `text` to the CSV.
    pub fn write(&mut self, text: &str) -> Result<(), CliError> {
        match self {
            Sink::Stdout(s) => {
                s.push_str(text);
                Ok(())
            }
            Sink::File(w) => w
                .write_all(text.as_bytes())
                .map_err(|source| CliError::Write {
                    path: w.get_ref().path.display().to_string(),
                    source,
                }),
        }
    }

    /// Renames the file into place (returns `None`), or gives the CSV for stdout.
    pub fn finish(self) -> Result<Option<String>, CliError> {
        match self {
            Sink::Stdout(s) => Ok(Some(s)),
            Sink::File(w) => {
                let path = w.get_ref().path.display().to_string();
                let file = w.into_inner().map_err(|e| CliError::Write {
                    path,
                    source: e.into_error(),
                })?;
                file.persist()?;
                Ok(None)
            }
        }
    }
}

/// Joins the shard CSVs `files` into the study's CSV: to `out` (giving a summary), else returned.
pub fn merge(files: &[PathBuf], out: Option<&Path>) -> Result<String, CliError> {
    let out = out.map(OutFile::open).transpose()?;
    let texts = files
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|source| CliError::Read {
                    path: p.display().to_string(),
                    source,
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let merged =
        study::merge_csv(&texts).map_err(|e| CliError::Invalid(format!("--merge: {e}")))?;
    let Some(out) = out else { return Ok(merged) };
    let path = out.path.display().to_string();
    let mut sink = Sink::File(std::io::BufWriter::new(out));
    sink.write(&merged)?;
    sink.finish()?;
    let rows = merged.lines().filter(|l| !l.starts_with('#')).count() - 1;
    Ok(format!(
        "merged {} files: {rows} runs; wrote {path}\n",
        files.len()
    ))
}
