//! `qov export MODEL --to octave|python|json|latex|modelica`: the model for another tool.
//!
//! `json` is exactly `qov ss --format json` and `latex` exactly `qov show --format latex` (the same code);
//! the Octave, Python and Modelica writers live in `qov_core::export`. With `--out FILE` the file is
//! written whole or not at all: a temporary file beside it, made before any work (so an unwritable path
//! fails at once), renamed over FILE at the end.

use super::error::CliError;
use super::load::{self, Origin};
use super::{show, ss};
use qov::core::export::{self, Export, Provenance};
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `qov export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    pub model: String,
    /// What to write.
    #[arg(long, value_enum)]
    pub to: Target,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// Write to this file (whole or not at all) instead of stdout (`-`: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// An Octave/MATLAB script building `sys = ss(A, B, C, D)` with named states, inputs and outputs.
    Octave,
    /// A Python script building `sys = control.ss(...)` for python-control.
    Python,
    /// The JSON of `qov ss --format json`.
    Json,
    /// The LaTeX of `qov show --format latex`: Newton's equations and the symbolic A, Bu, Bw.
    Latex,
    /// A Modelica model (Modelica.Mechanics.Translational components, or equations for rigid bodies).
    Modelica,
}

impl Target {
    fn name(self) -> &'static str {
        match self {
            Target::Octave => "octave",
            Target::Python => "python",
            Target::Json => "json",
            Target::Latex => "latex",
            Target::Modelica => "modelica",
        }
    }
}

/// Runs `qov export`.
pub fn run(args: ExportArgs) -> Result<String, CliError> {
    // The output file first: an unwritable path is an error before any work.
    let pending = args
        .out
        .as_deref()
        .filter(|p| *p != Path::new("-"))
        .map(Pending::new)
        .transpose()?;
    let loaded = load::load(&args.model)?;
    let parameters = load::parameters(
        loaded.model(),
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    let provenance = Provenance {
        command: command(&args),
        source: match loaded.source() {
            Origin::Builtin(b) => format!("built-in model `{}` ({})", b.name, b.file),
            Origin::File(path) | Origin::Text(path) => format!("model file `{path}`"),
        },
    };
    let export = Export {
        model: loaded.model(),
        system: loaded.symbolic(),
        parameters: &parameters,
        provenance: &provenance,
    };
    let text = match args.to {
        Target::Octave => export::octave(&export),
        Target::Python => export::python(&export),
        Target::Modelica => export::modelica(&export),
        Target::Json => ss::run(&loaded, &parameters, ss::Format::Json)?,
        Target::Latex => show::run(&loaded, show::Format::Latex)?,
    };
    match pending {
        None => Ok(text),
        Some(pending) => {
            let shown = pending.target.display().to_string();
            pending.commit(&text)?;
            Ok(format!("wrote {shown} ({})\n", args.to.name()))
        }
    }
}

/// The command line that makes this export again (without `--out`), for the file's header.
fn command(args: &ExportArgs) -> String {
    let mut words = vec![
        "qov".to_string(),
        "export".into(),
        quote(&args.model),
        "--to".into(),
        args.to.name().into(),
    ];
    if let Some(path) = &args.parameters.params {
        words.push("--params".into());
        words.push(quote(&path.display().to_string()));
    }
    for set in &args.parameters.set {
        words.push("--set".into());
        words.push(quote(set));
    }
    words.join(" ")
}

/// A word as a POSIX shell would need it.
fn quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=+:,@%".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// A temporary file beside the target, renamed over it on commit and removed otherwise.
struct Pending {
    target: PathBuf,
    temporary: PathBuf,
    file: Option<File>,
}

impl Pending {
    fn new(target: &Path) -> Result<Pending, CliError> {
        super::check_replaceable(target, "--out")?;
        let error = |source| CliError::Write {
            path: target.display().to_string(),
            source,
        };
        if target.is_dir() {
            return Err(error(std::io::Error::other(
                "it is a folder; give a file name",
            )));
        }
        let Some(file_name) = target.file_name() else {
            return Err(error(std::io::Error::other("it names no file")));
        };
        let folder = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let pid = std::process::id();
        let mut attempt = 0u32;
        loop {
            let temporary = folder.join(format!(
                ".{}.qov-export-{pid}-{attempt}.tmp",
                file_name.to_string_lossy()
            ));
            match OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temporary)
            {
                Ok(file) => {
                    return Ok(Pending {
                        target: target.to_path_buf(),
                        temporary,
                        file: Some(file),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => return Err(error(e)),
            }
        }
    }

    fn commit(mut self, text: &str) -> Result<(), CliError> {
        let error = |source| CliError::Write {
            path: self.target.display().to_string(),
            source,
        };
        let mut file = self.file.take().expect("a pending file is committed once");
        file.write_all(text.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(error)?;
        drop(file);
        std::fs::rename(&self.temporary, &self.target).map_err(error)?;
        // Renamed: nothing left to remove.
        self.temporary = PathBuf::new();
        Ok(())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.temporary.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::quote;

    #[test]
    fn command_words_are_quoted_for_a_shell() {
        assert_eq!(quote("quarter-2dof"), "quarter-2dof");
        assert_eq!(quote("ksp=25000"), "ksp=25000");
        assert_eq!(quote("my car.qov"), "'my car.qov'");
        assert_eq!(quote("it's"), "'it'\\''s'");
    }
}
