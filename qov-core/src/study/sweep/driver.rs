//! The driver: a checked study on a plant, its kernel choice, its CSV header, and its runs in order.

use super::resolve::*;
use super::rows::*;
use super::*;

/// A study set up and checked on a plant: the run list, the metrics, the kernel, and the driver.
#[derive(Debug)]
pub struct Sweep<'p, R: Registry> {
    pub(crate) plant: &'p Plant<R>,
    /// The built-in model whose generated type runs the scalar path, if any.
    pub(crate) generated: Option<&'static str>,
    pub(crate) controller: ControllerSpec,
    pub(crate) varied: Vec<Varied>,
    pub(crate) runs: RunList,
    pub(crate) profile: Profile,
    pub(crate) options: Options,
    pub(crate) selection: Selection,
    pub(crate) kernel: Kernel,
    pub(crate) precision: Precision,
    pub(crate) plan: Option<Plan<'p>>,
}

impl<'p, R: Registry> Sweep<'p, R> {
    /// Checks `study` on `plant` (comfort at `comfort_at`, else the model's default) and sets it up: every
    /// check but the kernel's ([`Sweep::choose_kernel`]) and the corners' ([`Sweep::check_corners`]).
    pub fn new(plant: &'p Plant<R>, study: &SweepStudy, comfort_at: Option<&str>) -> Result<Self> {
        let model = plant.model();
        let o = &study.options;
        for (what, value) in [("dt", o.dt), ("duration", o.duration)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SweepStudyError::NotPositive { what, value }.into());
            }
        }
        if let Some(name) = comfort_at
            && model.dof_index(name).is_none()
        {
            return Err(SweepStudyError::UnknownComfortDof {
                dof: name.to_string(),
                model: model.name.clone(),
                dofs: model.dofs.iter().map(|d| d.name.clone()).collect(),
            }
            .into());
        }
        let profile = study.road.profile(o.duration)?;
        crate::time::run::check_timing(model, &profile, o)?;
        let transient = profile.transient().is_some();
        let selection = Selection::new(model, &study.metrics, comfort_at, transient, o.dt)
            .map_err(SweepStudyError::Metric)?;
        let design = match study.samples {
            Some(samples) => Design::Random {
                samples,
                seed: study.seed.unwrap_or(1),
            },
            None if study.seed.is_some() => return Err(SweepStudyError::SeedWithoutSamples.into()),
            None => Design::Grid,
        };
        let ranges: Vec<Range> = study
            .vary
            .iter()
            .map(|t| Range::parse(t))
            .collect::<Result<_, _>>()
            .map_err(SweepStudyError::Range)?;
        let varied = resolve_all(plant, &study.controller, &ranges, &study.fixed)?;
        let runs = RunList::new(ranges, design).map_err(SweepStudyError::Range)?;
        let generated = match plant.source() {
            Source::Builtin(b) if plant.engine() == Engine::Generated => Some(b.name),
            _ => None,
        };
        let sweep = Sweep {
            plant,
            generated,
            controller: study.controller,
            varied,
            runs,
            profile,
            options: study.options,
            selection,
            kernel: study.kernel,
            precision: study.precision,
            plan: None,
        };
        sweep.check_roles()?;
        Ok(sweep)
    }

    /// Both ends of every range suit the parameter's role (every value of a range lies between them).
    fn check_roles(&self) -> Result<()> {
        let model = self.plant.model();
        for (r, v) in self.runs.ranges().iter().zip(&self.varied) {
            if let Some(i) = v.parameter {
                for (end, value) in [("START", r.start), ("STOP", r.stop)] {
                    model.parameters[i]
                        .role
                        .check(&r.name, value)
                        .map_err(|reason| SweepStudyError::OutOfRole {
                            range: r.text(),
                            end,
                            value,
                            reason,
                        })?;
                }
            }
        }
        Ok(())
    }

    /// Picks the kernel as the study asks ([`Kernel::Auto`]: the batched one when every metric has a
    /// batched form); refuses a precision or a kernel the metrics do not allow.
    pub fn choose_kernel(&mut self) -> Result<()> {
        let plan = match self.kernel {
            Kernel::Scalar => None,
            _ => Some(Plan::new(self.plant.model(), &self.selection, self.options)),
        };
        self.plan = match (self.kernel, plan, self.precision) {
            (Kernel::Scalar, _, Precision::F32) => return Err(SweepStudyError::ScalarF32.into()),
            (_, Some(Err(e)), Precision::F32) => return Err(SweepStudyError::BatchedF32(e).into()),
            (Kernel::Batched, Some(Err(e)), _) => return Err(SweepStudyError::Batched(e).into()),
            (_, plan, _) => plan.and_then(std::result::Result::ok),
        };
        Ok(())
    }

    /// Sets up every corner of the parameter box as a run would be, before any work; gives the engine
    /// the scalar path runs on.
    pub fn check_corners(&self) -> Result<Engine> {
        let mut engine = Engine::Runtime;
        for corner in self.runs.corners() {
            let (_, e) = self
                .run_values(&corner, true)
                .map_err(|e| SweepStudyError::Corner {
                    values: self.describe_values(&corner),
                    source: Box::new(e),
                })?;
            engine = e;
        }
        Ok(engine)
    }

    /// The run list.
    pub fn runs(&self) -> &RunList {
        &self.runs
    }

    /// The metrics, one column each.
    pub fn selection(&self) -> &Selection {
        &self.selection
    }

    /// Step, duration and integrator of every run.
    pub fn options(&self) -> Options {
        self.options
    }

    /// The batched kernel's arithmetic.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// `batched` or `scalar`: the kernel [`Sweep::choose_kernel`] picked.
    pub fn kernel_name(&self) -> &'static str {
        if self.plan.is_some() {
            "batched"
        } else {
            "scalar"
        }
    }

    /// The column names after `run`: the varied names, then the metrics.
    pub fn columns(&self) -> impl Iterator<Item = &str> {
        self.runs.names().chain(self.selection.names())
    }

    /// The study's CSV header ([`csv_header`]): its definition in `# ` lines (nothing about a shard, so
    /// every shard has the same header), then the columns; `engine` as [`Sweep::check_corners`] gave it.
    pub fn header(&self, engine: Engine) -> String {
        csv_header(self.runs.len(), &self.comments(engine), self.columns())
    }

    /// The `# ` lines that define the study.
    fn comments(&self, engine: Engine) -> Vec<String> {
        let model = self.plant.model();
        let ranges: Vec<String> = self.runs.ranges().iter().map(Range::text).collect();
        let slowest = matches!(self.runs.design(), Design::Grid) && ranges.len() > 1;
        let mut out = vec![
            format!("model: {} ({} code)", model.name, engine.name()),
            format!(
                "design: {}{}",
                self.runs.describe(),
                if slowest {
                    ", the first range varying slowest"
                } else {
                    ""
                }
            ),
            format!("vary: {}", ranges.join(" ")),
            format!("road: {}", self.profile.describe()),
        ];
        let first = self.runs.run_values(0);
        let mut gains = [None; 3];
        let mut varied_gains = Vec::new();
        for ((v, name), value) in self.varied.iter().zip(self.runs.names()).zip(&first) {
            if let Some(g) = v.controller {
                gains[g] = Some(*value);
                varied_gains.push(name);
            }
        }
        if let Ok((law, limits)) = self.spec(gains).law(self.plant.parameters()) {
            let mut line = format!("controller: {}", describe_law(&law, &limits));
            if !varied_gains.is_empty() {
                line.push_str(&format!(
                    " at the first run; varied: {}",
                    varied_gains.join(", ")
                ));
            }
            out.push(line);
        }
        let o = &self.options;
        out.push(format!(
            "integrator: {}, dt {} s, duration {} s ({} steps per run)",
            o.integrator.name(),
            o.dt,
            o.steps() as f64 * o.dt,
            o.steps()
        ));
        let kernel = self.kernel_name();
        out.push(format!(
            "kernel: {kernel}{}",
            match (kernel, self.precision) {
                ("batched", Precision::F64) => format!(" ({LANES} runs per step)"),
                ("batched", p) => format!(", {} ({} runs per step)", p.name(), p.lanes()),
                _ => String::new(),
            }
        ));
        if let Some(j) = self.selection.comfort_dof()
            && self.selection.names().any(|n| n.starts_with("iso2631."))
        {
            out.push(format!("comfort: ISO 2631-1 Wk at {}", model.dofs[j].name));
        }
        let fixed: Vec<String> = self
            .plant
            .parameters()
            .iter()
            .filter(|(n, _)| !self.runs.names().any(|v| v == *n))
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        out.push(format!("fixed parameters: {}", fixed.join(" ")));
        out
    }

    /// Runs every run of `runs` on all cores, maps each row with `map` (on the core that made it) and
    /// hands the results to `sink` in run order; stops at the first error of a run or of the sink.
    pub fn for_each<T, E, M, S>(
        &self,
        runs: std::ops::Range<usize>,
        map: M,
        mut sink: S,
    ) -> std::result::Result<(), E>
    where
        T: Send,
        E: From<Error> + Send,
        M: Fn(SweepRow) -> T + Sync + Send,
        S: FnMut(T) -> std::result::Result<(), E>,
    {
        let Some(plan) = &self.plan else {
            return run_ordered(
                runs,
                SCALAR_CHUNK,
                |run| self.row(run).map(&map).map_err(E::from),
                |_, t| sink(t),
            );
        };
        let cache = crate::study::setup_cache::SetupCache::default();
        let mut start = runs.start;
        while start < runs.end {
            let end = (start + WINDOW).min(runs.end);
            let rows = self
                .rows_batched(plan, &cache, start..end, &map)
                .map_err(E::from)?;
            rows.into_iter().try_for_each(&mut sink)?;
            start = end;
        }
        Ok(())
    }

    /// `csky=1000, ksp=20000`.
    pub(crate) fn describe_values(&self, values: &[f64]) -> String {
        self.runs
            .names()
            .zip(values)
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The study's controller with the varied gains `gains` in place of its own.
    fn spec(&self, gains: [Option<f64>; 3]) -> ControllerSpec {
        spec(&self.controller, self.plant.controller_defaults(), gains)
    }

    /// The parameters and the control law of the run with varied values `values`.
    pub(crate) fn law(&self, values: &[f64]) -> std::result::Result<RunLaw, RunError> {
        let model = self.plant.model();
        let mut params = self.plant.parameters().clone();
        let mut gains = [None; 3];
        for ((v, name), &value) in self.varied.iter().zip(self.runs.names()).zip(values) {
            if v.parameter.is_some() {
                params
                    .set(model, name, value)
                    .map_err(|source| RunError::Set {
                        name: name.to_string(),
                        value,
                        source,
                    })?;
            }
            if let Some(g) = v.controller {
                gains[g] = Some(value);
            }
        }
        let (law, limits) = self.spec(gains).law(&params)?;
        Ok((params, law, limits))
    }

    /// The road of a run with parameters `params`.
    pub(crate) fn road(&self, params: &ParameterSet) -> std::result::Result<RoadInput, RoadError> {
        RoadInput::for_model(self.plant.model(), params.values(), self.profile.clone())
    }

    /// The numeric matrices of a run (from the generated type for a built-in model).
    pub(crate) fn numeric(&self, params: &ParameterSet) -> Option<NumericSystem> {
        struct Numeric;
        impl Visitor for Numeric {
            type Output = NumericSystem;
            fn visit<M: StateSpace + Sync>(self, system: &M) -> NumericSystem {
                system.numeric()
            }
        }
        match self.generated {
            Some(name) => R::with_generated(name, params.iter(), Numeric)?.ok(),
            None => Some(NumericSystem::new(self.plant.symbolic(), params)),
        }
    }

    /// Sets up (and unless `dry`, runs) the run with varied values `values` on the scalar path; gives
    /// its metrics (`None` for a dry run) and the engine that ran it.
    fn run_values(
        &self,
        values: &[f64],
        dry: bool,
    ) -> std::result::Result<(RunMetrics, Engine), RunError> {
        let model = self.plant.model();
        let (params, law, limits) = self.law(values)?;
        let controller = Suspension::new(model, params.values(), law, limits)?;
        let road = self.road(&params)?;
        let job = Job {
            model,
            values: params.values(),
            road: &road,
            controller,
            options: self.options,
            selection: &self.selection,
            dry,
        };
        if let Some(name) = self.generated {
            let out = R::with_generated(name, params.iter(), job).ok_or_else(|| {
                RunError::NoGeneratedCode {
                    model: name.to_string(),
                }
            })??;
            return Ok((out?, Engine::Generated));
        }
        let system = RuntimeModel::new(self.plant.symbolic(), &params);
        Ok((job.visit(&system)?, Engine::Runtime))
    }

    /// Run `run`'s row on the scalar path.
    pub(crate) fn row(&self, run: usize) -> Result<SweepRow> {
        let values = self.runs.run_values(run);
        let (metrics, _) = self
            .run_values(&values, false)
            .map_err(|e| SweepStudyError::Run {
                run,
                values: self.describe_values(&values),
                source: Box::new(e),
            })?;
        Ok(SweepRow {
            run,
            values,
            metrics: metrics.unwrap_or_default(),
        })
    }
}
