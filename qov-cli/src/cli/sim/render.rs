//! How `qov sim` shows a run: the text summary, the JSON description of the controller, the CSV.

use crate::cli::table::{Align, TextTable};
use qov::Model;
use qov::core::time::control::{Law, Limits};
use qov::core::time::metrics::Metrics;
use qov::core::time::simulate::{Columns, Row, RowSink, Trajectory};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The JSON description of a control law with its limits.
pub(super) fn describe_json(law: Law, limits: Limits) -> Value {
    let mut description = json!({ "law": law.name() });
    match law {
        Law::Passive => {}
        Law::Skyhook { gain, variant } => {
            description["csky"] = json!(gain);
            description["variant"] = json!(variant.name());
        }
        Law::Groundhook { gain } => description["cgnd"] = json!(gain),
        Law::Hybrid {
            sky_gain,
            ground_gain,
            alpha,
            variant,
        } => {
            description["csky"] = json!(sky_gain);
            description["cgnd"] = json!(ground_gain);
            description["alpha"] = json!(alpha);
            description["variant"] = json!(variant.name());
        }
    }
    description["semi_active"] = json!(limits.semi_active);
    description["max_force"] = json!(limits.max_force);
    description
}

/// The CSV of a recorded run: time, roads, states, DOF accelerations, actuator forces, then the
/// declared outputs; every `every`-th row and the last.
pub(super) fn write_csv(
    w: &mut dyn std::io::Write,
    model: &Model,
    t: &Trajectory,
    every: usize,
) -> std::io::Result<()> {
    let mut rows = CsvRows::new(w, model, every, t.len().saturating_sub(1));
    rows.begin(&t.columns());
    for i in 0..t.len() {
        rows.row(&t.row(i));
    }
    rows.finish().map(|_| ())
}

/// The CSV written row by row as a run produces them (the same bytes as [`write_csv`] of its
/// recorded trajectory): every `every`-th row and the last. A failed write stops the writing; the
/// error is given by [`CsvRows::finish`].
pub(super) struct CsvRows<W: std::io::Write> {
    w: W,
    dofs: Vec<String>,
    every: usize,
    last: usize,
    line: String,
    error: Option<std::io::Error>,
}

impl<W: std::io::Write> CsvRows<W> {
    /// Rows of `model`'s run into `w`, the last one being sample `last`.
    pub(super) fn new(w: W, model: &Model, every: usize, last: usize) -> Self {
        CsvRows {
            w,
            dofs: model.dofs.iter().map(|d| d.name.clone()).collect(),
            every: every.max(1),
            last,
            line: String::new(),
            error: None,
        }
    }

    fn write_line(&mut self) {
        if self.error.is_none()
            && let Err(e) = self.w.write_all(self.line.as_bytes())
        {
            self.error = Some(e);
        }
    }

    /// The writer, or the first error writing to it.
    pub(super) fn finish(self) -> std::io::Result<W> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.w),
        }
    }
}

impl<W: std::io::Write> RowSink for CsvRows<W> {
    fn begin(&mut self, c: &Columns) {
        let nd = self.dofs.len();
        let mut header: Vec<String> = vec!["time".into()];
        header.extend(c.road_names.iter().cloned());
        header.extend(c.state_names.iter().cloned());
        header.extend(self.dofs.iter().map(|d| format!("{d}_ddot")));
        header.extend(c.control_names.iter().cloned());
        header.extend(c.output_names[nd..].iter().cloned());
        self.line = header.join(",");
        self.line.push('\n');
        self.write_line();
    }

    fn row(&mut self, row: &Row<'_>) {
        if !(row.index.is_multiple_of(self.every) || row.index == self.last) || self.error.is_some()
        {
            return;
        }
        let nd = self.dofs.len();
        self.line.clear();
        let _ = write!(self.line, "{}", row.time);
        let parts = [
            row.roads,
            row.states,
            &row.accelerations[..nd],
            row.controls,
            &row.outputs[nd..],
        ];
        for v in parts.iter().flat_map(|r| r.iter()) {
            let _ = write!(self.line, ",{v}");
        }
        self.line.push('\n');
        self.write_line();
    }
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}{unit}"))
}

pub(super) fn text_report(header: &str, m: &Metrics) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{header}\n");
    let mut table = TextTable::new("")
        .column(Align::Left, 0, "")
        .fixed(Align::Right, 11, "  ")
        .fixed(Align::Right, 10, " ")
        .fixed(Align::Right, 10, " ")
        .fixed(Align::Right, 11, " ")
        .fixed(Align::Right, 12, " ")
        .fixed(Align::Right, 12, " ");
    table.row([
        "output",
        "peak",
        "overshoot",
        "settling",
        "rms",
        "peak accel",
        "rms accel",
    ]);
    for (name, o) in &m.metrics.0 {
        table.row([
            name.clone(),
            format!("{:.5e}", o.peak),
            opt(o.overshoot, ""),
            opt(o.settling_time, "s"),
            format!("{:.5e}", o.rms),
            opt(o.peak_acceleration, ""),
            opt(o.rms_acceleration, ""),
        ]);
    }
    out.push_str(&table.render());
    let _ = writeln!(out);
    if let Some(d) = &m.suspension_deflection {
        let _ = writeln!(
            out,
            "deflection against the travel limit ({}): min {:.2} mm, max {:.2} mm; limit +-{} mm: {}",
            d.measured.join(", "),
            1e3 * d.min,
            1e3 * d.max,
            1e3 * d.limit,
            if d.within_limit { "within" } else { "EXCEEDED" }
        );
    }
    for (name, t) in &m.tyre_load.0 {
        let _ = writeln!(
            out,
            "tyre `{name}`: static load {:.1} N, dynamic load up to {:.1} N ({:.1} % of static, rms {:.1} %); {}",
            t.static_load,
            t.max_dynamic_load,
            100.0 * t.max_load_ratio,
            100.0 * t.rms_load_ratio,
            match t.lift_off_time {
                Some(at) => format!("it would leave the road at t = {at:.4} s"),
                None => "it stays on the road".into(),
            }
        );
    }
    if let Some(c) = &m.iso2631 {
        let e = &c.evaluation;
        let _ = writeln!(
            out,
            "ISO 2631-1 {} at {}: a_w = {:.4} m/s^2 ({}), crest factor {:.1}{}, MTVV {:.4} m/s^2, VDV {:.4} m/s^1.75",
            e.weighting,
            c.location,
            e.a_w,
            e.category,
            e.crest_factor,
            if e.basic_method_applies {
                ""
            } else {
                " (> 9: see MTVV and VDV)"
            },
            e.mtvv,
            e.vdv
        );
    }
    let _ = writeln!(out, "largest actuator force: {:.1} N", m.max_force);
    out
}
