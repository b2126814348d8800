//! `qov._native`: the Rust side of the `qov` Python package. Each function is one call of the `qov`
//! library (`qov::Plant`); the Python modules beside it turn the plain results into numpy arrays and
//! pandas DataFrames. Every call that simulates or solves runs with the GIL released.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use qov::core::freq::sine_sweep::SweepOptions;
use qov::core::freq::spectral::RoadSpectrum;
use qov::core::freq::study::unit_of;
use qov::core::model::DofKind;
use qov::core::study::Shard;
use qov::core::study::sweep::{Kernel, Precision, SweepStudy};
use qov::core::time::road::RoadClass;
use qov::{Controller, ExportFormat, Integrator, Options, Plant, Road};

create_exception!(
    _native,
    Error,
    PyException,
    "A qov call was refused: an unknown name, a value out of range, a road or controller spec that does not parse."
);
create_exception!(
    _native,
    ModelError,
    Error,
    "Model text with errors: the message is the file:line:col diagnostics the command line prints; `diagnostics` lists them."
);

/// A `qov::Error` as a Python exception: model-text errors as `ModelError` with their diagnostics,
/// everything else as `Error`.
fn py_error(py: Python<'_>, error: qov::Error) -> PyErr {
    let message = error.to_string();
    let qov::Error::Model(diagnostics) = &error else {
        return Error::new_err(message);
    };
    let err = ModelError::new_err(message);
    let build = || -> PyResult<()> {
        let class = py.import("qov._types")?.getattr("Diagnostic")?;
        let list = PyList::empty(py);
        for d in &diagnostics.errors {
            let at = diagnostics.source.line_column(d.span.start);
            list.append(class.call1((
                diagnostics.source.name.clone(),
                at.line,
                at.column,
                d.message.clone(),
                d.label.clone(),
                d.hint.clone(),
                d.render(&diagnostics.source),
            ))?)?;
        }
        err.value(py).setattr("diagnostics", list)?;
        Ok(())
    };
    match build() {
        Ok(()) => err,
        Err(e) => e,
    }
}

trait OrPy<T> {
    fn or_py(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrPy<T> for qov::Result<T> {
    fn or_py(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| py_error(py, e))
    }
}

fn spec_error(e: impl std::fmt::Display) -> PyErr {
    Error::new_err(e.to_string())
}

/// `values` as the bytes of native-endian f64s (for `numpy.frombuffer`), written straight into a
/// Python `bytes` object.
fn f64_bytes<'py>(
    py: Python<'py>,
    values: impl Iterator<Item = f64>,
) -> PyResult<Bound<'py, PyBytes>> {
    let values: Vec<f64> = values.collect();
    PyBytes::new_with(py, 8 * values.len(), |buffer| {
        for (cell, v) in buffer.chunks_exact_mut(8).zip(&values) {
            cell.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })
}

fn options(duration: f64, dt: f64, integrator: &str) -> PyResult<Options> {
    let integrator = match integrator {
        "rk4" => Integrator::Rk4,
        "zoh" => Integrator::Zoh,
        other => {
            return Err(Error::new_err(format!(
                "unknown integrator `{other}`: expected `rk4` or `zoh`"
            )));
        }
    };
    Ok(Options {
        dt,
        duration,
        integrator,
    })
}

/// A model with a value for every parameter (a `qov::Plant`).
#[pyclass(frozen, module = "qov._native", name = "Plant")]
struct NativePlant {
    plant: Plant,
}

impl NativePlant {
    /// The unit of a state, DOF acceleration or output named `name` (empty when unknown).
    fn unit(&self, name: &str) -> String {
        let model = self.plant.model();
        let dof_unit = |dof: &str| {
            model
                .dofs
                .iter()
                .find(|d| d.name == dof)
                .map(|d| match d.kind {
                    DofKind::Heave => "m",
                    DofKind::Pitch | DofKind::Roll => "rad",
                })
        };
        if let Some(u) = dof_unit(name) {
            return u.to_string();
        }
        if let Some(u) = name.strip_suffix("_dot").and_then(dof_unit) {
            return format!("{u}/s");
        }
        if let Some(u) = name.strip_suffix("_ddot").and_then(dof_unit) {
            return format!("{u}/s^2");
        }
        if model.roads.iter().any(|r| r.name == name) {
            return "m".into();
        }
        if model.actuators.iter().any(|a| a.name == name) {
            return "N".into();
        }
        model
            .outputs
            .iter()
            .find(|o| o.name == name)
            .map(|o| unit_of(model, &o.measure))
            .unwrap_or_default()
    }
}

#[pymethods]
impl NativePlant {
    /// A built-in model by name (see `qov list`).
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        let plant = py.detach(|| Plant::builtin(name)).or_py(py)?;
        Ok(NativePlant { plant })
    }

    /// A model read from a `.qov` file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: &str) -> PyResult<Self> {
        let plant = py.detach(|| Plant::from_file(path)).or_py(py)?;
        Ok(NativePlant { plant })
    }

    /// A model from `.qov` text; `name` is the file name its diagnostics show.
    #[staticmethod]
    fn from_text(py: Python<'_>, name: &str, text: &str) -> PyResult<Self> {
        let plant = py.detach(|| Plant::from_text(name, text)).or_py(py)?;
        Ok(NativePlant { plant })
    }

    /// The built-in models' names.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        qov::BUILTIN.iter().map(|b| b.name).collect()
    }

    /// The model's name.
    fn name(&self) -> String {
        self.plant.model().name.clone()
    }

    /// Where the model came from, for humans.
    fn source(&self) -> String {
        self.plant.source().describe()
    }

    /// `(name, value, unit, description, role)` of every parameter, in declaration order.
    fn parameters(&self) -> Vec<(String, f64, String, String, String)> {
        let model = self.plant.model();
        self.plant
            .parameters()
            .iter()
            .zip(&model.parameters)
            .map(|((name, value), info)| {
                (
                    name.to_string(),
                    value,
                    info.unit_text.clone(),
                    info.description.clone().unwrap_or_default(),
                    format!("{:?}", info.role).to_lowercase(),
                )
            })
            .collect()
    }

    /// The plant with each `(name, value)` set in turn.
    fn set(&self, py: Python<'_>, values: Vec<(String, f64)>) -> PyResult<Self> {
        let mut plant = self.plant.clone();
        for (name, value) in values {
            plant = plant.set(&name, value).or_py(py)?;
        }
        Ok(NativePlant { plant })
    }

    /// The names of the DOFs, states, roads, actuators and outputs.
    fn signals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let numeric = self.plant.numeric();
        let model = self.plant.model();
        let d = PyDict::new(py);
        d.set_item(
            "dofs",
            model
                .dofs
                .iter()
                .map(|x| x.name.clone())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("states", numeric.states)?;
        d.set_item("roads", numeric.roads)?;
        d.set_item("actuators", numeric.controls)?;
        d.set_item("outputs", numeric.outputs)?;
        Ok(d)
    }

    /// The unit of each signal in `names`.
    fn units(&self, names: Vec<String>) -> Vec<String> {
        names.iter().map(|n| self.unit(n)).collect()
    }

    /// Whether a damper ends on a road, so that the road's rate is an input too (`Bw_rate`, `Dw_rate`).
    fn uses_road_rate(&self) -> bool {
        self.plant.symbolic().uses_road_rate()
    }

    /// The numeric state space as JSON, exactly what `qov ss --format json` prints.
    fn ss_json(&self, py: Python<'_>) -> PyResult<String> {
        py.detach(|| self.plant.export(ExportFormat::Json))
            .or_py(py)
    }

    /// The model for another tool: `octave`, `python`, `modelica`, `json` or `latex`.
    fn export(&self, py: Python<'_>, format: &str) -> PyResult<String> {
        let format = match format {
            "octave" | "matlab" => ExportFormat::Octave,
            "python" => ExportFormat::Python,
            "modelica" => ExportFormat::Modelica,
            "json" => ExportFormat::Json,
            "latex" => ExportFormat::Latex,
            other => {
                return Err(Error::new_err(format!(
                    "unknown export format `{other}`: expected octave, python, modelica, json or latex"
                )));
            }
        };
        py.detach(|| self.plant.export(format)).or_py(py)
    }

    /// Newton's equations, one `(dof, text, latex)` per DOF.
    fn equations(&self) -> Vec<(String, String, String)> {
        self.plant
            .symbolic()
            .equations
            .iter()
            .map(|e| (e.dof.clone(), e.text.clone(), e.latex.clone()))
            .collect()
    }

    /// The modes: one dict per oscillating mode, then one per overdamped mode.
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let modes = py.detach(|| self.plant.modes()).or_py(py)?;
        let mut out = Vec::new();
        for m in &modes.modes {
            let d = PyDict::new(py);
            d.set_item("kind", "oscillating")?;
            d.set_item("frequency_hz", m.frequency_hz)?;
            d.set_item("damped_frequency_hz", m.damped_frequency_hz)?;
            d.set_item("damping_ratio", m.damping_ratio)?;
            d.set_item("time_constant_s", py.None())?;
            d.set_item("dominant", m.dominant.clone())?;
            d.set_item("eigenvalue_re", m.eigenvalue.re)?;
            d.set_item("eigenvalue_im", m.eigenvalue.im)?;
            let shape: Vec<(f64, f64)> = m.shape.iter().map(|z| (z.re, z.im)).collect();
            d.set_item("shape", shape)?;
            out.push(d);
        }
        for m in &modes.overdamped {
            let d = PyDict::new(py);
            d.set_item("kind", "overdamped")?;
            d.set_item("frequency_hz", py.None())?;
            d.set_item("damped_frequency_hz", py.None())?;
            d.set_item("damping_ratio", py.None())?;
            d.set_item("time_constant_s", m.time_constant_s)?;
            d.set_item("dominant", m.dominant.clone())?;
            d.set_item("eigenvalue_re", m.eigenvalue)?;
            d.set_item("eigenvalue_im", 0.0)?;
            let shape: Vec<(f64, f64)> = m.shape.iter().map(|x| (*x, 0.0)).collect();
            d.set_item("shape", shape)?;
            out.push(d);
        }
        Ok(out)
    }

    /// The DOF names of the mode shapes.
    fn mode_dofs(&self) -> Vec<String> {
        self.plant
            .model()
            .dofs
            .iter()
            .map(|d| d.name.clone())
            .collect()
    }

    /// The linear response of every output to `input` at `frequency_hz`: `(outputs, re, im)`, each of
    /// `re` and `im` output-major bytes of f64.
    fn freq<'py>(
        &self,
        py: Python<'py>,
        input: &str,
        frequency_hz: Vec<f64>,
    ) -> PyResult<(Vec<String>, Bound<'py, PyBytes>, Bound<'py, PyBytes>)> {
        let r = py
            .detach(|| self.plant.frequency_response(input, &frequency_hz))
            .or_py(py)?;
        let re = f64_bytes(py, r.values.iter().flatten().map(|z| z.re))?;
        let im = f64_bytes(py, r.values.iter().flatten().map(|z| z.im))?;
        Ok((r.outputs, re, im))
    }

    /// The controller-in-the-loop sine sweep (`qov freq --controller ...`): every road channel driven by
    /// `amplitude` sin(w t), simulated until periodic at each frequency; `(outputs, amplitude ratio,
    /// first-harmonic re, first-harmonic im)`, each output-major bytes of f64.
    #[allow(clippy::type_complexity)]
    fn sine_sweep<'py>(
        &self,
        py: Python<'py>,
        controller: &str,
        frequency_hz: Vec<f64>,
        amplitude: f64,
    ) -> PyResult<(
        Vec<String>,
        Bound<'py, PyBytes>,
        Bound<'py, PyBytes>,
        Bound<'py, PyBytes>,
    )> {
        let controller: Controller = controller.parse().map_err(spec_error)?;
        let options = SweepOptions {
            amplitude,
            ..SweepOptions::default()
        };
        let r = py
            .detach(|| self.plant.sine_sweep(&controller, &frequency_hz, &options))
            .or_py(py)?;
        let ratio = f64_bytes(py, r.amplitude_ratio.iter().flatten().copied())?;
        let re = f64_bytes(py, r.first_harmonic.iter().flatten().map(|z| z.re))?;
        let im = f64_bytes(py, r.first_harmonic.iter().flatten().map(|z| z.im))?;
        Ok((r.outputs, ratio, re, im))
    }

    /// Simulates the plant: `(columns, data, metrics_json, info)`; `data` holds the rows of `qov sim
    /// --out`'s CSV (time, roads, states, DOF accelerations, actuator forces, declared outputs) as
    /// row-major bytes of f64, every `every`-th step and the last.
    #[pyo3(signature = (road, controller, duration, dt, integrator, every))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        road: &str,
        controller: &str,
        duration: f64,
        dt: f64,
        integrator: &str,
        every: usize,
    ) -> PyResult<(Vec<String>, Bound<'py, PyBytes>, String, Bound<'py, PyDict>)> {
        let road: Road = road.parse().map_err(spec_error)?;
        let controller: Controller = controller.parse().map_err(spec_error)?;
        let options = options(duration, dt, integrator)?;
        let run = py
            .detach(|| self.plant.simulate(road, controller, options))
            .or_py(py)?;
        let model = self.plant.model();
        let t = run.trajectory();
        let nd = model.dof_count();
        let mut columns: Vec<String> = vec!["time".into()];
        columns.extend(t.road_names.iter().cloned());
        columns.extend(t.state_names.iter().cloned());
        columns.extend(model.dofs.iter().map(|d| format!("{}_ddot", d.name)));
        columns.extend(t.control_names.iter().cloned());
        columns.extend(t.output_names[nd..].iter().cloned());
        let (nr, ns, nc, no) = (
            t.road_names.len(),
            t.state_names.len(),
            t.control_names.len(),
            t.output_names.len(),
        );
        let last = t.len().saturating_sub(1);
        let every = every.max(1);
        let mut values = Vec::with_capacity(columns.len() * (t.len() / every + 2));
        for i in (0..t.len()).filter(|i| i % every == 0 || *i == last) {
            values.push(t.times[i]);
            values.extend_from_slice(&t.roads[i * nr..(i + 1) * nr]);
            values.extend_from_slice(&t.states[i * ns..(i + 1) * ns]);
            values.extend_from_slice(&t.accelerations[i * nd..(i + 1) * nd]);
            values.extend_from_slice(&t.controls[i * nc..(i + 1) * nc]);
            values.extend_from_slice(&t.outputs[i * no + nd..(i + 1) * no]);
        }
        let data = f64_bytes(py, values.into_iter())?;
        let metrics = serde_json::to_string(run.metrics()).map_err(spec_error)?;
        let info = PyDict::new(py);
        info.set_item("engine", format!("{:?}", run.engine()).to_lowercase())?;
        info.set_item("road", run.road())?;
        let (law, limits) = run.law();
        info.set_item("law", qov::core::study::sweep::describe_law(&law, &limits))?;
        info.set_item("seconds", run.seconds())?;
        Ok((columns, data, metrics, info))
    }

    /// The RMS of the standard outputs over an ISO 8608 road of class `class` (A to H) at `speed` m/s.
    #[pyo3(signature = (class, speed, coherence=None))]
    fn random_road_rms(
        &self,
        py: Python<'_>,
        class: &str,
        speed: f64,
        coherence: Option<f64>,
    ) -> PyResult<Vec<(String, f64)>> {
        let class = RoadClass::ALL
            .into_iter()
            .find(|c| format!("{c:?}").eq_ignore_ascii_case(class))
            .ok_or_else(|| {
                Error::new_err(format!(
                    "unknown road class `{class}`: expected one of A to H"
                ))
            })?;
        let mut road = RoadSpectrum::new(class, speed);
        if let Some(c) = coherence {
            road.coherence = c;
        }
        let r = py.detach(|| self.plant.random_road_rms(&road)).or_py(py)?;
        Ok(r.outputs.into_iter().zip(r.rms).collect())
    }

    /// Runs the runs `start..end` (default: all) of shard `shard` = (K, N) of a parameter study:
    /// `(total, header, varied names, metric names, run indices, values bytes, metrics bytes)` with
    /// undefined metrics as NaN.
    #[pyo3(signature = (vary, metrics, road, controller, duration, dt, integrator, samples, seed, kernel, precision, shard, chunk))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn sweep<'py>(
        &self,
        py: Python<'py>,
        vary: Vec<String>,
        metrics: Vec<String>,
        road: &str,
        controller: &str,
        duration: f64,
        dt: f64,
        integrator: &str,
        samples: Option<usize>,
        seed: Option<u64>,
        kernel: &str,
        precision: &str,
        shard: (usize, usize),
        chunk: Option<(usize, usize)>,
    ) -> PyResult<(
        usize,
        String,
        Vec<String>,
        Vec<String>,
        Vec<usize>,
        Bound<'py, PyBytes>,
        Bound<'py, PyBytes>,
    )> {
        let study = SweepStudy {
            vary,
            samples,
            seed,
            road: road.parse().map_err(spec_error)?,
            controller: controller.parse().map_err(spec_error)?,
            options: options(duration, dt, integrator)?,
            metrics,
            kernel: match kernel {
                "auto" => Kernel::Auto,
                "batched" => Kernel::Batched,
                "scalar" => Kernel::Scalar,
                other => {
                    return Err(Error::new_err(format!(
                        "unknown kernel `{other}`: expected auto, batched or scalar"
                    )));
                }
            },
            precision: match precision {
                "f64" => Precision::F64,
                "f32" => Precision::F32,
                other => {
                    return Err(Error::new_err(format!(
                        "unknown precision `{other}`: expected f64 or f32"
                    )));
                }
            },
            ..SweepStudy::default()
        };
        let shard = Shard::parse(&format!("{}/{}", shard.0, shard.1)).map_err(spec_error)?;
        let run = || -> qov::Result<_> {
            let mut sweep = self.plant.prepare_sweep(&study)?;
            sweep.choose_kernel()?;
            let engine = sweep.check_corners()?;
            let total = sweep.runs().len();
            let slice = shard.runs(total);
            let range = match chunk {
                Some((a, b)) => {
                    slice.start.saturating_add(a).min(slice.end)
                        ..slice.start.saturating_add(b).min(slice.end)
                }
                None => slice,
            };
            let mut rows = Vec::with_capacity(range.len());
            sweep.for_each(
                range,
                |row| row,
                |row| {
                    rows.push(row);
                    Ok::<(), qov::Error>(())
                },
            )?;
            let names: Vec<String> = sweep.runs().names().map(str::to_string).collect();
            let metrics: Vec<String> = sweep.selection().names().map(str::to_string).collect();
            Ok((total, sweep.header(engine), names, metrics, rows))
        };
        let (total, header, names, metrics, rows) = py.detach(run).or_py(py)?;
        let runs = rows.iter().map(|r| r.run).collect();
        let values = f64_bytes(py, rows.iter().flat_map(|r| r.values.iter().copied()))?;
        let metric_values = f64_bytes(
            py,
            rows.iter()
                .flat_map(|r| r.metrics.iter().map(|m| m.unwrap_or(f64::NAN))),
        );
        Ok((total, header, names, metrics, runs, values, metric_values?))
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativePlant>()?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
