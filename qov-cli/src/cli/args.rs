//! Argument groups several subcommands share (flattened into their argument structs).

use super::error::CliError;
use qov::core::output::{Note, Policy};
use qov::core::time::simulate::{Integrator, Options};
use std::path::{Path, PathBuf};

/// `--force`: let `--out` replace what qov did not write.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct ForceArg {
    /// Let --out replace a file or folder that is not a previous output of this command (by default
    /// qov refuses and names it). The run's own input files are never written over.
    #[arg(long)]
    pub force: bool,
}

impl ForceArg {
    /// The output policy: this flag, and the run's input files (none of which `--out` may replace).
    pub fn policy<'a>(&self, inputs: impl IntoIterator<Item = &'a Path>) -> Policy {
        Policy {
            force: self.force,
            inputs: inputs.into_iter().map(Path::to_path_buf).collect(),
        }
    }
}

/// The profile file of a `--road csv:FILE,...` spec (an input, which `--out` may not replace).
pub fn road_file(road: &str) -> Option<&Path> {
    let rest = road.strip_prefix("csv:")?;
    Some(Path::new(rest.split(',').next().unwrap_or(rest)))
}

/// Prints what the output step did by itself (leftovers of interrupted runs removed or restored).
pub fn print_notes(notes: Vec<Note>) {
    for note in notes {
        eprintln!("note: {note}");
    }
}

/// Refuses `--out -` for an output that is a folder: `what` is the folder (`qov sim --out` writes ...),
/// `hint` what prints on stdout instead.
pub fn refuse_stdout(out: &Path, what: &str, hint: Option<&str>) -> Result<(), CliError> {
    if out == Path::new("-") {
        return Err(CliError::Invalid(format!(
            "--out -: {what}, which cannot go to stdout; give a folder, e.g. `--out ./out`{}",
            hint.map(|h| format!("\n  hint: {h}")).unwrap_or_default()
        )));
    }
    Ok(())
}

/// Whether a file's first bytes are JSON as qov writes it (pretty, keys sorted) whose first top-level
/// keys are `keys`, in order (how qov recognises the JSON files it wrote; the head may be cut short).
pub fn json_begins_with(head: &[u8], keys: &[&str]) -> bool {
    let text = String::from_utf8_lossy(head);
    if !text.starts_with("{\n") {
        return false;
    }
    let seen: Vec<&str> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.strip_prefix("  \"")?.split_once("\": ").map(|(k, _)| k))
        .take(keys.len())
        .collect();
    seen == keys
}

/// The library's output error worded for the command line.
pub fn output_error(e: qov::core::output::Error) -> CliError {
    CliError::Invalid(e.to_string())
}

/// `--set` and `--params`: the model's parameter values, for every subcommand that evaluates a model.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ParameterArgs {
    /// Override a parameter, e.g. `--set ksp=25000`; repeatable, applied in order after --params.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A TOML file of `name = number` parameters (or a `[parameters]` table), and optionally a
    /// `[controller]` table (kind, csky, cgnd, alpha, variant, semi_active, max_force); applied before --set.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
}

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum IntegratorArg {
    /// Classical fourth-order Runge-Kutta; the step is checked against the fastest mode first.
    Rk4,
    /// Exact discretisation (matrix exponential), force held and road interpolated over each step.
    Zoh,
}

/// `--duration`, `--dt` and `--integrator`: how each time-domain run is simulated (`sim`, `sweep`).
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Simulated time of each run, s; a run that ends before the road's bump, step, sine or chirp
    /// starts is an error.
    #[arg(long, value_name = "S", default_value_t = 5.0)]
    pub duration: f64,
    /// Time step, s (any integrator): it must divide --duration and be no longer than the bump (or
    /// the step's rise), else the run is an error naming a step that fits.
    #[arg(long, value_name = "S", default_value_t = 1e-4)]
    pub dt: f64,
    /// The integrator.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Rk4)]
    pub integrator: IntegratorArg,
}

impl RunArgs {
    /// The simulation options these flags give.
    pub fn options(&self) -> Options {
        Options {
            dt: self.dt,
            duration: self.duration,
            integrator: match self.integrator {
                IntegratorArg::Rk4 => Integrator::Rk4,
                IntegratorArg::Zoh => Integrator::Zoh,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qovs_json_is_recognised_by_its_first_keys() {
        let text =
            b"{\n  \"band_hz\": [0.2, 56.6],\n  \"channels\": [\n    {\n      \"name\": \"zr\"\n";
        assert!(json_begins_with(text, &["band_hz", "channels"]));
        // Cut short after the first key: not enough to tell.
        assert!(!json_begins_with(&text[..30], &["band_hz", "channels"]));
        assert!(!json_begins_with(text, &["channels", "band_hz"]));
        assert!(!json_begins_with(
            b"{\"band_hz\": 1, \"channels\": 2}",
            &["band_hz"]
        ));
        assert!(!json_begins_with(b"band_hz,channels\n", &["band_hz"]));
    }

    #[test]
    fn a_csv_road_names_its_file() {
        assert_eq!(road_file("csv:p.csv,speed=20"), Some(Path::new("p.csv")));
        assert_eq!(road_file("csv:dir/p.csv"), Some(Path::new("dir/p.csv")));
        assert_eq!(road_file("bump"), None);
    }
}
