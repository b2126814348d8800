//! How `qov sim` shows a run: the text summary, the JSON description of the controller, the CSV.

use crate::cli::table::{Align, TextTable};
use qov::Model;
use qov::core::time::control::{Law, Limits};
use qov::core::time::metrics::Metrics;
use qov::core::time::simulate::Trajectory;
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

/// The CSV: time, roads, states, DOF accelerations, actuator forces, then the declared outputs.
pub(super) fn write_csv(
    w: &mut dyn std::io::Write,
    model: &Model,
    t: &Trajectory,
    every: usize,
) -> std::io::Result<()> {
    let nd = model.dof_count();
    let declared = nd..t.output_names.len();
    let mut header: Vec<String> = vec!["time".into()];
    header.extend(t.road_names.iter().cloned());
    header.extend(t.state_names.iter().cloned());
    header.extend(model.dofs.iter().map(|d| format!("{}_ddot", d.name)));
    header.extend(t.control_names.iter().cloned());
    header.extend(t.output_names[declared.clone()].iter().cloned());
    writeln!(w, "{}", header.join(","))?;
    let (nr, ns, nc, no) = (
        t.road_names.len(),
        t.state_names.len(),
        t.control_names.len(),
        t.output_names.len(),
    );
    let mut line = String::new();
    let last = t.len().saturating_sub(1);
    for i in (0..t.len()).filter(|i| i % every.max(1) == 0 || *i == last) {
        line.clear();
        let _ = write!(line, "{}", t.times[i]);
        let rows = [
            &t.roads[i * nr..(i + 1) * nr],
            &t.states[i * ns..(i + 1) * ns],
            &t.accelerations[i * nd..(i + 1) * nd],
            &t.controls[i * nc..(i + 1) * nc],
            &t.outputs[i * no + nd..(i + 1) * no],
        ];
        for v in rows.iter().flat_map(|r| r.iter()) {
            let _ = write!(line, ",{v}");
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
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
            "suspension deflection ({}): min {:.2} mm, max {:.2} mm; limit +-{} mm: {}",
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
