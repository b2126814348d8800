//! `qov export MODEL --to octave|python|json|latex|modelica`: the model for another tool.
//!
//! `json` is exactly `qov ss --format json` and `latex` exactly `qov show --format latex` (the same code);
//! the Octave, Python and Modelica writers live in `qov_core::export`. With `--out FILE` the file is
//! written whole or not at all ([`qov::core::output::FileOutput`]): a temporary file beside it, made
//! before any work (so an unwritable path fails at once), renamed over FILE at the end.

use super::error::CliError;
use super::load::{self, Origin};
use super::{show, ss};
use crate::cli::args::{output_error, print_notes};
use qov::core::export::{self, Export, Provenance};
use qov::core::output::{FileKind, FileOutput};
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
    /// Write to this file (whole or not at all; its folder is created if missing) instead of stdout
    /// (`-`: stdout). An existing file is replaced only if it is an export qov wrote, empty, or with
    /// --force; never the model or --params file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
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
        .map(|p| open_out(&args, p))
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
            let shown = pending.path().display().to_string();
            pending
                .write_all_and_commit(text.as_bytes())
                .map_err(output_error)?;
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

/// Whether a file's first bytes are an export qov wrote: a script or model with qov's `Generated by qov`
/// line among its first comment lines, the LaTeX of `qov show`, or the JSON of `qov ss`.
fn is_export(head: &[u8]) -> bool {
    let text = String::from_utf8_lossy(head);
    let generated = text.lines().take(40).any(|l| {
        ["% ", "# ", "// "]
            .iter()
            .any(|c| l.starts_with(&format!("{c}Generated by qov ")))
    });
    generated || text.starts_with("% qov show --format latex:") || text.starts_with("{\n  \"A\": [")
}

/// Opens `--out`'s file (a temporary file beside it, renamed over it on commit), refusing the inputs.
fn open_out(args: &ExportArgs, path: &Path) -> Result<FileOutput, CliError> {
    let inputs = [
        Some(Path::new(&args.model)),
        args.parameters.params.as_deref(),
    ];
    let policy = args.force.policy(inputs.into_iter().flatten());
    let kind = FileKind {
        what: "an export",
        recognise: is_export,
        example: match args.to {
            Target::Octave => "model.m",
            Target::Python => "model.py",
            Target::Json => "model.json",
            Target::Latex => "model.tex",
            Target::Modelica => "model.mo",
        },
    };
    let mut file = FileOutput::open(path, &kind, &policy).map_err(output_error)?;
    print_notes(file.take_notes());
    Ok(file)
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
