//! `qov freq`'s renderings of a frequency study: text (every output's peak and the criteria table), one
//! JSON object, and CSV (one row per frequency).

use super::files::csv_field;
use super::{FreqArgs, SpacingArg};
use crate::cli::sim;
use crate::cli::table::{Align, TextTable};
use qov::core::freq::criteria::{self, Method};
use qov::core::freq::frequency::Transmissibility;
use qov::core::freq::sine_sweep::SweepOptions;
use qov::core::freq::study::{ControllerResponse, ResponseMethod, StudyResult};
use serde_json::{Map, Value, json};
use std::fmt::Write as _;

/// A study with what its rendering needs of the command line.
pub(super) struct View<'a> {
    /// The results.
    pub study: &'a StudyResult,
    /// The arguments (the grid's description, `--timing`).
    pub args: &'a FreqArgs,
    /// Per controller, its settings as `qov sim` describes them.
    pub settings: Vec<Value>,
}

impl View<'_> {
    /// One JSON object: the first controller's response at the top, every controller's under `controllers`.
    pub(super) fn json(&self) -> Value {
        let map = |t: &Transmissibility, series: &[Vec<f64>]| -> Value {
            let mut m = Map::new();
            for (name, values) in t.outputs.iter().zip(series) {
                m.insert(name.clone(), json!(values));
            }
            Value::Object(m)
        };
        let phases = |t: &Transmissibility| map(t, t.phase_deg.as_deref().unwrap_or(&[]));
        let first = self.study.first();
        let t = &first.table;
        let mut units = Map::new();
        for (name, unit) in t.outputs.iter().zip(&self.study.units) {
            units.insert(name.clone(), json!(unit));
        }
        let sampled = self.study.sampled();
        let criteria = if self.study.criteria.rows.is_empty() {
            Value::Null
        } else {
            json!({
                "method": if sampled { "sampled" } else { "linear" },
                "amplitude_m": self.study.amplitude,
                "baseline": self.study.criteria.baseline,
                "corners": first.criteria,
                "rows": self.study.criteria.rows,
                "changes": self.study.criteria.all_changes(),
            })
        };
        let mut value = json!({
            "model": self.study.model,
            "controller": first.name,
            "method": first.method.name(),
            "input": self.study.input,
            "amplitude_m": self.study.amplitude,
            "outputs": t.outputs,
            "units": units,
            "frequency_hz": t.frequency_hz,
            "transmissibility": map(t, &t.magnitude),
            "phase_deg": phases(t),
            "criteria": criteria,
            "notes": self.study.notes,
        });
        if first.method == ResponseMethod::SineSweep {
            value["sine_sweep"] = sweep_json(first);
        }
        if self.study.responses.len() > 1 {
            let mut controllers = Map::new();
            for (r, settings) in self.study.responses.iter().zip(&self.settings) {
                let mut entry = json!({
                    "method": r.method.name(),
                    "settings": settings,
                    "transmissibility": map(&r.table, &r.table.magnitude),
                    "phase_deg": phases(&r.table),
                    "criteria": r.criteria,
                });
                if r.method == ResponseMethod::SineSweep {
                    entry["sine_sweep"] = sweep_json(r);
                }
                controllers.insert(r.name.to_string(), entry);
            }
            value["controllers"] = Value::Object(controllers);
        }
        if self.args.measure.timing {
            let mut timing = Map::new();
            for r in &self.study.responses {
                let n = r.table.frequency_hz.len();
                timing.insert(
                    r.name.to_string(),
                    json!({
                        "frequencies": n,
                        "seconds": r.seconds,
                        "ns_per_frequency": r.seconds * 1e9 / n as f64,
                        "runs": r.runs,
                        "first_ns_per_frequency": r.first_seconds * 1e9 / n as f64,
                        "steps": r.steps(),
                        "threads": rayon::current_num_threads(),
                    }),
                );
            }
            value["timing"] = Value::Object(timing);
        }
        value
    }

    /// One row per frequency: every controller's magnitude and phase of every output.
    pub(super) fn csv(&self) -> String {
        let mut out = String::from("frequency_hz");
        for (k, r) in self.study.responses.iter().enumerate() {
            let prefix = if k == 0 {
                String::new()
            } else {
                format!("{}:", r.name)
            };
            for name in &r.table.outputs {
                let _ = write!(
                    out,
                    ",{},{}",
                    csv_field(&format!("{prefix}{name}")),
                    csv_field(&format!("{prefix}{name}_phase_deg"))
                );
            }
        }
        out.push('\n');
        for (i, f) in self.study.first().table.frequency_hz.iter().enumerate() {
            let _ = write!(out, "{f}");
            for r in &self.study.responses {
                let t = &r.table;
                let phase = t.phase_deg.as_deref().unwrap_or(&[]);
                for (o, magnitude) in t.magnitude.iter().enumerate() {
                    let p = phase.get(o).map_or(f64::NAN, |p| p[i]);
                    let _ = write!(out, ",{},{p}", magnitude[i]);
                }
            }
            out.push('\n');
        }
        out
    }

    /// The peak of every output over the grid, and the criteria table.
    pub(super) fn text(&self) -> String {
        let first = self.study.first();
        let t = &first.table;
        let f = &t.frequency_hz;
        let mut out = String::new();
        let grid = match &self.args.at {
            Some(_) => format!("{} frequencies given with --at", f.len()),
            None => format!(
                "{} frequencies, {}-{} Hz, {} spacing",
                f.len(),
                self.args.from,
                self.args.to,
                match self.args.spacing {
                    SpacingArg::Log => "log",
                    SpacingArg::Linear => "linear",
                }
            ),
        };
        let per = if self.study.input_is_road {
            "road displacement (m)"
        } else {
            "force (N)"
        };
        if self.study.responses.len() == 1 && first.method == ResponseMethod::Linear {
            let _ = writeln!(
                out,
                "{}: linear frequency response to {} ({} suspension: the model as written, actuator force zero)",
                self.study.model, self.study.input, first.name
            );
        } else {
            let _ = writeln!(
                out,
                "{}: frequency response to {}",
                self.study.model, self.study.input
            );
            for r in &self.study.responses {
                let _ = writeln!(
                    out,
                    "  {}: {}",
                    sim::describe(&r.law, &r.limits),
                    describe_method(r, self.study.amplitude)
                );
            }
        }
        let _ = writeln!(out, "{grid}; magnitudes per unit {per}");
        self.peaks(&mut out);
        if !self.study.criteria.rows.is_empty() {
            let how = if self
                .study
                .responses
                .iter()
                .all(|r| r.method == ResponseMethod::Linear)
                && !self
                    .study
                    .criteria
                    .rows
                    .iter()
                    .any(|r| r.criteria.method == Method::Sampled)
            {
                "peaks found on the exact linear response, not on the grid above"
            } else {
                "peaks the largest of the grid's samples, for every controller alike"
            };
            let _ = writeln!(out, "\ncriteria (paper section 3.3), {how}");
            for line in self.study.criteria.render().lines() {
                let _ = writeln!(out, "  {line}");
            }
        }
        for note in &self.study.notes {
            let _ = writeln!(out, "\nnote: {note}");
        }
        out
    }

    /// The peak of every output over the grid: per controller, with the change against passive.
    fn peaks(&self, out: &mut String) {
        let t = &self.study.first().table;
        let f = &t.frequency_hz;
        let band = criteria::Band::new(f64::NEG_INFINITY, f64::INFINITY);
        let width = t.outputs.iter().map(|o| o.len()).max().unwrap_or(6).max(6);
        let _ = writeln!(out, "\npeak of each output over these frequencies");
        if self.study.responses.len() == 1 {
            let mut table = TextTable::new("  ")
                .fixed(Align::Left, width, "")
                .fixed(Align::Right, 12, "  ")
                .fixed(Align::Right, 9, "  ")
                .fixed(Align::Right, 8, "  ")
                .column(Align::Left, 0, "  ");
            table.row(["output", "peak", "at Hz", "phase", "unit"]);
            for ((p, unit), o) in criteria::output_peaks(t, band)
                .iter()
                .zip(&self.study.units)
                .zip(0..)
            {
                let i = f
                    .iter()
                    .position(|x| *x == p.peak.frequency_hz)
                    .unwrap_or(0);
                let phase = t.phase_deg.as_ref().map_or(f64::NAN, |ph| ph[o][i]);
                let edge = if p.peak.at_band_edge {
                    "  (at an end of the range)"
                } else {
                    ""
                };
                table.row([
                    p.output.clone(),
                    format!("{:.6}", p.peak.value),
                    format!("{:.4}", p.peak.frequency_hz),
                    format!("{phase:.1}"),
                    format!("{unit}{edge}"),
                ]);
            }
            out.push_str(&table.render());
        } else {
            let passive = self.study.responses.iter().any(|q| q.name == "passive");
            let mut table = TextTable::new("  ").fixed(Align::Left, width, "");
            let mut header = vec!["output".to_string()];
            for r in &self.study.responses {
                table = table
                    .fixed(Align::Right, 12, "  ")
                    .fixed(Align::Right, 8, "  ");
                header.push(format!("{} peak", r.name));
                header.push("at Hz".into());
                if r.name != "passive" && passive {
                    table = table.fixed(Align::Right, 9, "  ");
                    header.push("change".into());
                }
            }
            table = table.column(Align::Left, 0, "  ");
            header.push("unit".into());
            table.row(header);
            let baseline = self.study.responses.iter().find(|r| r.name == "passive");
            let base_peaks = baseline.map(|b| criteria::output_peaks(&b.table, band));
            let peaks: Vec<_> = self
                .study
                .responses
                .iter()
                .map(|r| criteria::output_peaks(&r.table, band))
                .collect();
            for (o, (name, unit)) in t.outputs.iter().zip(&self.study.units).enumerate() {
                let mut row = vec![name.clone()];
                for (r, p) in self.study.responses.iter().zip(&peaks) {
                    let peak = &p[o].peak;
                    let edge = if peak.at_band_edge { "*" } else { " " };
                    row.push(format!("{:.6}", peak.value));
                    row.push(format!("{:.4}{edge}", peak.frequency_hz));
                    if let Some(base) = &base_peaks
                        && r.name != "passive"
                    {
                        let change = criteria::percent_change(base[o].peak.value, peak.value);
                        row.push(format!("{change:+.1}%"));
                    }
                }
                row.push(unit.clone());
                table.row(row);
            }
            out.push_str(&table.render());
            let _ = writeln!(
                out,
                "  (* at an end of the range: no resonance peak inside it)"
            );
        }
    }
}

/// `controller-in-the-loop sine sweep, zr = 0.015 sin(w t): 400 of 400 periodic ...`.
fn describe_method(r: &ControllerResponse, amplitude: f64) -> String {
    match r.method {
        ResponseMethod::Linear => "exact linear response (actuator force zero)".into(),
        ResponseMethod::SineSweep => {
            let c = &r.convergence;
            let periodic = c.iter().filter(|c| c.converged).count();
            let sub: Vec<usize> = c
                .iter()
                .filter(|c| c.converged && c.period_multiple > 1)
                .map(|c| c.period_multiple)
                .collect();
            let subharmonic = match (sub.iter().min(), sub.iter().max()) {
                (Some(lo), Some(hi)) => format!(
                    " ({} of them repeating only every {}{} periods: the sampled switching)",
                    sub.len(),
                    lo,
                    if lo == hi {
                        String::new()
                    } else {
                        format!("-{hi}")
                    }
                ),
                _ => String::new(),
            };
            format!(
                "controller-in-the-loop sine sweep, zr = {amplitude} sin(w t), RK4 at dt <= {} s; periodic at \
                 {periodic} of {} frequencies{subharmonic}; {:.1} M steps in {:.2} s",
                SweepOptions::default().max_dt,
                c.len(),
                r.steps() as f64 / 1e6,
                r.seconds
            )
        }
    }
}

/// The sine sweep's settings and how every frequency became periodic.
fn sweep_json(r: &ControllerResponse) -> Value {
    let c = &r.convergence;
    json!({
        "integrator": "rk4",
        "max_dt": SweepOptions::default().max_dt,
        "tolerance": SweepOptions::default().tolerance,
        "all_periodic": c.iter().all(|c| c.converged),
        "not_periodic_hz": r.table.frequency_hz.iter().zip(c).filter(|(_, c)| !c.converged)
            .map(|(f, _)| *f).collect::<Vec<f64>>(),
        "period_multiple": c.iter().map(|c| c.period_multiple).collect::<Vec<usize>>(),
        "periods": c.iter().map(|c| c.periods).collect::<Vec<usize>>(),
        "steps_per_period": c.iter().map(|c| c.steps_per_period).collect::<Vec<usize>>(),
        "residual": c.iter().map(|c| c.residual).collect::<Vec<f64>>(),
        "steps": r.steps(),
    })
}
