//! The `--plot` of each command: the file opened and the names checked before any work, the figure
//! drawn and committed after it.

use super::PlotFile;
use super::figures::{self, Signal};
use crate::cli::error::CliError;
use crate::cli::load::Loaded;
use crate::cli::sim::{self, Plan, SimArgs};
use qov::core::time::control::{Law, Suspension};
use qov::core::time::simulate::Trajectory;
use qov::{Model, ParameterSet};
use std::path::Path;

/// `qov sim --plot FILE`: the picture file and the signals to draw.
#[derive(Debug)]
pub struct SimPlot {
    file: PlotFile,
    signals: Vec<Signal>,
    /// The road as given (`bump`, `iso8608:class=C`), for the title.
    road: String,
}

impl SimPlot {
    /// Checks `--plot-outputs` against `model` and opens `--plot`'s file; `None` without `--plot`.
    pub fn open(args: &SimArgs, model: &Model) -> Result<Option<SimPlot>, CliError> {
        let Some(path) = args.plot.as_deref() else {
            return Ok(None);
        };
        let signals = figures::signals(model, &args.plot_outputs).map_err(CliError::Invalid)?;
        let inputs = [
            Some(Path::new(&args.model)),
            args.parameters.params.as_deref(),
            crate::cli::args::road_file(&args.road),
        ];
        let policy = args.force.policy(inputs.into_iter().flatten());
        let file = PlotFile::open(path, &policy, "--plot")?;
        Ok(Some(SimPlot {
            file,
            signals,
            road: args.road.clone(),
        }))
    }

    /// Draws the run's `trajectory` (of `plan`) and, when its controller is not passive, the passive
    /// run on the same road beside it.
    pub fn finish(
        self,
        loaded: &Loaded,
        params: &ParameterSet,
        plan: &Plan<'_>,
        trajectory: &Trajectory,
    ) -> Result<(), CliError> {
        let model = plan.model;
        let law = *plan.controller.law();
        let limits = *plan.controller.limits();
        let road = &self.road;
        let described = sim::describe(&law, &limits);
        let passive_run;
        let mut runs: Vec<(String, &Trajectory)> = Vec::new();
        let title = if matches!(law, Law::Passive) {
            runs.push((described, trajectory));
            format!("{} on {road}: passive", model.name)
        } else {
            let mut passive = plan.clone();
            passive.controller = Suspension::new(model, &plan.values, Law::Passive, limits)
                .map_err(|e| CliError::Invalid(e.to_string()))?;
            passive_run = sim::run_model(loaded, params, &passive)?.0;
            runs.push(("passive".into(), &passive_run.trajectory));
            runs.push((described.clone(), trajectory));
            format!("{} on {road}: passive and {}", model.name, law.name())
        };
        let figure = figures::time_series(title, model, &self.signals, &runs);
        self.file.write(&figure)
    }
}
