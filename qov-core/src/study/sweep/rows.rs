//! One scalar run on either engine, a finished sweep's rows, and the names of the metrics a sweep can have.

use super::*;

/// One scalar run on whatever implements the model's state space (only its setup when `dry`).
pub(super) struct Job<'s> {
    pub(crate) model: &'s crate::Model,
    pub(crate) values: &'s [f64],
    pub(crate) road: &'s RoadInput,
    pub(crate) controller: Suspension,
    pub(crate) options: Options,
    pub(crate) selection: &'s Selection,
    pub(crate) dry: bool,
}

impl Visitor for Job<'_> {
    type Output = std::result::Result<RunMetrics, SimulateError>;
    fn visit<M: StateSpace + Sync>(self, system: &M) -> Self::Output {
        if self.dry {
            Simulation::new(system, self.road, self.controller, self.options)?;
            return Ok(None);
        }
        crate::study::simulate(
            system,
            self.model,
            self.values,
            self.road,
            self.controller,
            self.options,
            self.selection,
        )
        .map(Some)
    }
}

/// A finished sweep: the header, the column names and every run's row, in run order.
#[derive(Debug, Clone)]
pub struct SweepRows {
    pub(crate) header: String,
    pub(crate) names: Vec<String>,
    pub(crate) metrics: Vec<String>,
    pub(crate) kernel: &'static str,
    pub(crate) engine: Engine,
    pub(crate) rows: Vec<SweepRow>,
}

impl SweepRows {
    /// Collects the rows of every run of `sweep` (its kernel chosen and its corners checked, which gave
    /// `engine`).
    pub fn collect<R: Registry>(sweep: &Sweep<'_, R>, engine: Engine) -> Result<Self> {
        let mut rows = Vec::with_capacity(sweep.runs.len());
        sweep.for_each(
            0..sweep.runs.len(),
            |row| row,
            |row| {
                rows.push(row);
                Ok::<(), Error>(())
            },
        )?;
        Ok(SweepRows {
            header: sweep.header(engine),
            names: sweep.runs.names().map(str::to_string).collect(),
            metrics: sweep.selection.names().map(str::to_string).collect(),
            kernel: sweep.kernel_name(),
            engine,
            rows,
        })
    }

    /// The varied names, in the order of each row's values.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The metric names, in the order of each row's metrics.
    pub fn metrics(&self) -> &[String] {
        &self.metrics
    }

    /// `batched` or `scalar`: the kernel that ran the study.
    pub fn kernel(&self) -> &'static str {
        self.kernel
    }

    /// The engine of the scalar path: the generated type of a built-in model, else the run-time evaluator.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// Every run's row, in run order.
    pub fn rows(&self) -> &[SweepRow] {
        &self.rows
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no runs.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The rows, in run order.
    pub fn iter(&self) -> std::slice::Iter<'_, SweepRow> {
        self.rows.iter()
    }

    /// The study's CSV: the header, then one row per run.
    pub fn csv(&self) -> String {
        let mut out = self.header.clone();
        for row in &self.rows {
            out.push_str(&row.csv());
        }
        out
    }
}

impl<'a> IntoIterator for &'a SweepRows {
    type Item = &'a SweepRow;
    type IntoIter = std::slice::Iter<'a, SweepRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.rows.iter()
    }
}

impl IntoIterator for SweepRows {
    type Item = SweepRow;
    type IntoIter = std::vec::IntoIter<SweepRow>;
    fn into_iter(self) -> Self::IntoIter {
        self.rows.into_iter()
    }
}

/// The metrics a sweep of `model` over `road` for `duration` s can have, each with whether it is a
/// default column; ISO 2631-1 comfort counts when `comfort_at` is a DOF of the model (without it, when
/// the model has a seat or a sprung mass).
pub fn available_metrics(
    model: &crate::Model,
    road: &RoadSpec,
    duration: f64,
    comfort_at: Option<&str>,
) -> Result<Vec<(String, bool)>> {
    let transient = road.profile(duration)?.transient().is_some();
    let comfort = match comfort_at {
        Some(name) => model.dof_index(name).is_some(),
        None => crate::time::metrics::comfort_dof(model).is_some(),
    };
    let defaults = Selection::default_names(model, comfort);
    Ok(Selection::available(model, comfort, transient)
        .into_iter()
        .map(|name| {
            let default = defaults.contains(&name);
            (name, default)
        })
        .collect())
}
