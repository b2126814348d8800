//! Argument groups several subcommands share (flattened into their argument structs).

use qov::core::time::simulate::{Integrator, Options};
use std::path::PathBuf;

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
