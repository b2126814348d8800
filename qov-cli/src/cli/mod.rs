//! The command line: argument definitions, dispatch, and writing the result or the error.
//!
//! Each subcommand returns its whole output as a `String` (the outputs are small), which `main` writes in one
//! go; a closed stdout (`qov show ... | head`) ends the program quietly instead of panicking.

mod args;
mod check;
mod codegen;
mod compare;
mod error;
mod export;
mod freq;
mod json;
mod list;
mod load;
mod modes;
mod plot;
mod report;
mod show;
mod sim;
mod ss;
mod sweep;
mod table;

use clap::{Parser, Subcommand};
use error::CliError;
use std::io::{self, Write};
use std::process::ExitCode;

/// Lumped mass-spring-damper vehicle and seated-human vibration models.
#[derive(Debug, Parser)]
#[command(name = "qov", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the built-in models, one line each: name, DOF count, description.
    List,
    /// Show a model: parameters, DOFs, Newton's equations and the symbolic A, Bu, Bw, C, D.
    Show {
        /// A built-in model name (see `qov list`) or a path to a .qov file.
        model: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = show::Format::Text)]
        format: show::Format,
    },
    /// Print the numeric state-space matrices A, Bu, Bw, C, D at a parameter set.
    Ss {
        /// A built-in model name (see `qov list`) or a path to a .qov file.
        model: String,
        /// Output format.
        #[arg(long, value_enum, default_value_t = ss::Format::Text)]
        format: ss::Format,
        #[command(flatten)]
        parameters: args::ParameterArgs,
    },
    /// The paper's whole study in one run: figures, tables, CSVs and an index.html.
    Report(report::ReportArgs),
    /// Parameter studies over any parameters, in parallel, one CSV row per run.
    Sweep(sweep::SweepArgs),
    /// Variants side by side: modes, bump metrics, transmissibility peaks and random-road RMS.
    Compare(compare::CompareArgs),
    /// Simulate a model in the time domain: road input, controller, metrics.
    Sim(sim::SimArgs),
    /// Modal analysis: natural frequencies, damping ratios and mode shapes.
    Modes(modes::ModesArgs),
    /// Frequency response: transmissibility of every output, and the paper's criteria.
    Freq(freq::FreqArgs),
    /// Export a model to Octave/MATLAB, Python (python-control), JSON, LaTeX or Modelica.
    Export(export::ExportArgs),
    /// Print the Rust that `qov::model!` generates for a model, formatted.
    Codegen {
        /// A built-in model name (see `qov list`) or a path to a .qov file.
        model: String,
    },
    /// Validate a model file: a one-line summary and exit 0, or the diagnostics and exit 1.
    Check {
        /// A path to a .qov file (a built-in model name works too).
        file: String,
    },
}

fn run(command: Command) -> Result<String, CliError> {
    match command {
        Command::List => list::run(),
        Command::Show { model, format } => show::run(&load::load(&model)?, format),
        Command::Ss {
            model,
            format,
            parameters,
        } => {
            let loaded = load::load(&model)?;
            let parameters = load::parameters(
                loaded.model(),
                parameters.params.as_deref(),
                &parameters.set,
            )?;
            ss::run(&loaded, &parameters, format)
        }
        Command::Check { file } => check::run(&file),
        Command::Report(args) => report::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Modes(args) => modes::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Freq(args) => freq::run(args),
        Command::Export(args) => export::run(args),
        Command::Codegen { model } => codegen::run(&load::load(&model)?),
    }
}

/// Writes to stderr, ignoring failure: there is nowhere left to report it.
fn report(text: &str) {
    let mut stderr = io::stderr().lock();
    let _ = stderr.write_all(text.as_bytes());
    if !text.ends_with('\n') {
        let _ = stderr.write_all(b"\n");
    }
}

/// Parses the arguments, runs the subcommand and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version land here too, with exit code 0; a closed stdout is ignored.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match run(cli.command) {
        Ok(output) => {
            let mut stdout = io::stdout().lock();
            match stdout
                .write_all(output.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                // The reader went away (`| head`): not an error of ours.
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    report(&format!("error: cannot write the output: {e}"));
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            report(&e.render());
            ExitCode::FAILURE
        }
    }
}
