//! The output of `qov sweep` (a file written beside its target and renamed into place when whole, or
//! stdout, streamed), and `qov sweep --merge`, which joins the CSVs of a study's shards.

use crate::cli::args::{ForceArg, output_error, print_notes};
use crate::cli::error::CliError;
use qov::core::output::{FileKind, FileOutput, Policy};
use qov::core::study;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Whether a file's first bytes are a study's CSV.
fn is_study_csv(head: &[u8]) -> bool {
    head.starts_with(study::CSV_MAGIC.as_bytes())
}

/// The study's CSV as an output file: a file starting with `# qov sweep` is a previous one, which
/// `--out` replaces.
const STUDY_CSV: FileKind = FileKind {
    what: "a sweep CSV",
    recognise: is_study_csv,
    example: "sweep.csv",
};

/// Opens `--out`'s file (a temporary file beside it) before any work, with `inputs` protected.
pub fn open_out<'a>(
    path: &Path,
    force: ForceArg,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<FileOutput, CliError> {
    let policy: Policy = force.policy(inputs);
    let mut file = FileOutput::open(path, &STUDY_CSV, &policy).map_err(output_error)?;
    print_notes(file.take_notes());
    Ok(file)
}

/// Where the CSV goes: the output file, or stdout as the rows come (none is held in memory).
pub enum Sink {
    /// `--out FILE`.
    File(FileOutput),
    /// Stdout; `closed` once the reader has gone (`| head`).
    Stdout {
        out: std::io::BufWriter<std::io::StdoutLock<'static>>,
        closed: bool,
    },
}

impl Sink {
    /// Stdout, buffered.
    pub fn stdout() -> Sink {
        Sink::Stdout {
            out: std::io::BufWriter::new(std::io::stdout().lock()),
            closed: false,
        }
    }

    /// Whether stdout's reader has gone: the rest of the study would be lost, so it stops.
    pub fn closed(&self) -> bool {
        matches!(self, Sink::Stdout { closed: true, .. })
    }

    /// Appends `text` to the CSV.
    pub fn write(&mut self, text: &str) -> Result<(), CliError> {
        match self {
            Sink::Stdout { out, closed } => match out.write_all(text.as_bytes()) {
                Ok(()) => Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                    *closed = true;
                    Ok(())
                }
                Err(e) => Err(CliError::Invalid(format!("cannot write the output: {e}"))),
            },
            Sink::File(f) => f
                .write_all(text.as_bytes())
                .map_err(|source| CliError::Write {
                    path: f.path().display().to_string(),
                    source,
                }),
        }
    }

    /// Renames the file into place, or flushes stdout.
    pub fn finish(self) -> Result<(), CliError> {
        match self {
            Sink::Stdout { mut out, .. } => match out.flush() {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    Err(CliError::Invalid(format!("cannot write the output: {e}")))
                }
                _ => Ok(()),
            },
            Sink::File(f) => f.commit().map_err(output_error),
        }
    }
}

/// Joins the shard CSVs `files` into the study's CSV: to `out` (giving a summary), else returned.
pub fn merge(files: &[PathBuf], out: Option<&Path>, force: ForceArg) -> Result<String, CliError> {
    // The shards are inputs: `--out` naming one of them is refused.
    let out = out
        .map(|p| open_out(p, force, files.iter().map(PathBuf::as_path)))
        .transpose()?;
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
    let path = out.path().display().to_string();
    let mut sink = Sink::File(out);
    sink.write(&merged)?;
    sink.finish()?;
    let rows = merged.lines().filter(|l| !l.starts_with('#')).count() - 1;
    Ok(format!(
        "merged {} files: {rows} runs; wrote {path}\n",
        files.len()
    ))
}
