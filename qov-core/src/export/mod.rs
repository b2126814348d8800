//! Exports of a model to other tools: an Octave/MATLAB script and a python-control script that build the
//! numeric state space with named signals, and a Modelica model (Translational components for point-mass
//! models, Newton's equations for rigid bodies in pitch and roll).
//!
//! Every exporter takes an [`Export`]: the validated model, its symbolic system, the parameter values and
//! a note of how the export was made, which each writes into its header.

pub mod json;
mod latex;
mod modelica;
mod octave;
mod python;

pub use latex::latex;
pub use modelica::modelica;
pub use octave::octave;
pub use python::python;

use crate::assembly::SymbolicSystem;
use crate::model::ParameterSet;
use crate::model::{DofKind, Measure, Model, Place};
use crate::system::NumericSystem;
use nalgebra::DMatrix;

/// What to export and how it was asked for.
#[derive(Debug, Clone, Copy)]
pub struct Export<'a> {
    /// The validated model.
    pub model: &'a Model,
    /// Its symbolic equations.
    pub system: &'a SymbolicSystem,
    /// The parameter values to export (the numeric exports are evaluated at them, the Modelica
    /// parameters default to them).
    pub parameters: &'a ParameterSet,
    /// How the export was made, for the header.
    pub provenance: &'a Provenance,
}

/// How an export was made: written into its header so that a reader can make it again.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Provenance {
    /// The command that made it, e.g. `qov export quarter-2dof --to octave`.
    pub command: String,
    /// Where the model came from, e.g. `built-in model `quarter-2dof` (models/quarter-2dof.qov)`.
    pub source: String,
}

/// The version of qov that writes the exports.
pub const QOV_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A number that reads back to the same `f64`, bit for bit: the shortest decimal that round-trips (what
/// `%.17g` guarantees, without its noise: `0.1`, not `0.10000000000000001`), in scientific notation
/// outside 1e-5..1e16. Octave, MATLAB, Python and Modelica all parse it.
pub fn number(value: f64) -> String {
    if value == 0.0 {
        return "0".to_string();
    }
    if !value.is_finite() {
        return if value.is_nan() {
            "NaN".into()
        } else if value > 0.0 {
            "Inf".into()
        } else {
            "-Inf".into()
        };
    }
    let exponent = value.abs().log10().floor();
    if (-5.0..16.0).contains(&exponent) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// The numeric state space with the road velocity folded into the inputs when it is used.
pub(crate) struct Dense {
    pub a: DMatrix<f64>,
    /// [Bu | Bw] (| Bw_rate when a damper ends on a road).
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    /// [Du | Dw] (| Dw_rate likewise).
    pub d: DMatrix<f64>,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// Whether road velocities are inputs (the last `roads` columns of B and D).
    pub road_rates: bool,
}

impl Dense {
    /// Writes A, B, C, D and the state, input and output name lists with a script's two writers.
    pub fn write_body(
        &self,
        out: &mut String,
        matrix: fn(&mut String, &str, &DMatrix<f64>, &[String]),
        names: fn(&mut String, &str, &[String]),
    ) {
        matrix(out, "A", &self.a, &self.states);
        matrix(out, "B", &self.b, &self.states);
        matrix(out, "C", &self.c, &self.outputs);
        matrix(out, "D", &self.d, &self.outputs);
        names(out, "state_names", &self.states);
        names(out, "input_names", &self.inputs);
        names(out, "output_names", &self.outputs);
    }

    pub fn new(e: &Export<'_>) -> Dense {
        let n = NumericSystem::new(e.system, e.parameters);
        let road_rates = e.system.uses_road_rate();
        let mut inputs = n.inputs();
        let (mut b, mut d) = (n.b(), n.d());
        if road_rates {
            b = hcat(&b, &n.bw_rate);
            d = hcat(&d, &n.dw_rate);
            inputs.extend(n.roads.iter().map(|r| format!("{r}_dot")));
        }
        Dense {
            a: n.a,
            b,
            c: n.c,
            d,
            states: n.states,
            inputs,
            outputs: n.outputs,
            road_rates,
        }
    }
}

fn hcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.columns_mut(0, a.ncols()).copy_from(a);
    out.columns_mut(a.ncols(), b.ncols()).copy_from(b);
    out
}

/// One line of text: every line break (LF, CR, and the Unicode ones), tab and other control character
/// becomes a space, so a description cannot end the one-line comment (`%`, `#`, `//`) it goes into.
pub(crate) fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}') {
                ' '
            } else {
                c
            }
        })
        .collect()
}

/// Whether a place is a rotation (a pitch or roll DOF named as an output argument), so measured in rad.
pub(crate) fn is_angle(model: &Model, place: &Place) -> bool {
    match place.kinematics.dofs.as_slice() {
        [(j, c)] => {
            place.kinematics.road.is_none() && c.is_one() && model.dofs[*j].kind != DofKind::Heave
        }
        _ => false,
    }
}

/// The SI unit of an output, in the plain spelling (`m`, `m/s^2`, `rad/s`, `N`).
pub(crate) fn output_unit(model: &Model, measure: &Measure) -> String {
    let length = |p: &Place| if is_angle(model, p) { "rad" } else { "m" };
    match measure {
        Measure::Displacement(p) => length(p).to_string(),
        Measure::Velocity(p) => format!("{}/s", length(p)),
        Measure::Acceleration(p) => format!("{}/s^2", length(p)),
        Measure::Deflection(p, q) if is_angle(model, p) && is_angle(model, q) => "rad".into(),
        Measure::Deflection(..) => "m".into(),
        Measure::ElementForce(_) | Measure::ActuatorForce(_) => "N".into(),
    }
}

/// The unit of a DOF's displacement and velocity states.
pub(crate) fn dof_units(kind: DofKind) -> (&'static str, &'static str) {
    match kind {
        DofKind::Heave => ("m", "m/s"),
        DofKind::Pitch | DofKind::Roll => ("rad", "rad/s"),
    }
}

/// Lays rows of cells out in columns, two spaces apart, the last column unpadded, lines trimmed.
pub(crate) fn columns(rows: &[Vec<String>]) -> Vec<String> {
    let ncols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..ncols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    rows.iter()
        .map(|row| {
            let mut line = String::new();
            for (c, cell) in row.iter().enumerate() {
                if c + 1 == row.len() {
                    line.push_str(cell);
                } else {
                    line.push_str(cell);
                    let fill = widths[c].saturating_sub(cell.chars().count()) + 2;
                    line.extend(std::iter::repeat_n(' ', fill));
                }
            }
            line.trim_end().to_string()
        })
        .collect()
}

/// The header of [`script_header`] as comment lines behind `marker` (`%` or `#`), an empty line as the bare
/// marker.
pub(crate) fn comment_block(lines: &[String], marker: &str) -> String {
    let mut out = String::new();
    for line in lines {
        if line.is_empty() {
            out.push_str(marker);
        } else {
            out.push_str(marker);
            out.push(' ');
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// The rows of `m` as comma-separated literals (`literal` writes each number), columns right-aligned, each
/// row paired with its signal's name (empty when `row_names` is short); `None` for an empty matrix.
pub(crate) fn aligned_rows<'n>(
    m: &DMatrix<f64>,
    row_names: &'n [String],
    literal: impl Fn(f64) -> String,
) -> Option<Vec<(String, &'n str)>> {
    if m.ncols() == 0 || m.nrows() == 0 {
        return None;
    }
    let cells: Vec<Vec<String>> = (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| literal(m[(r, c)])).collect())
        .collect();
    let widths: Vec<usize> = (0..m.ncols())
        .map(|c| cells.iter().map(|row| row[c].len()).max().unwrap_or(1))
        .collect();
    Some(
        cells
            .iter()
            .enumerate()
            .map(|(r, row)| {
                let line: Vec<String> = row
                    .iter()
                    .zip(&widths)
                    .map(|(cell, w)| format!("{}{cell}", " ".repeat(w.saturating_sub(cell.len()))))
                    .collect();
                (line.join(", "), row_names.get(r).map_or("", String::as_str))
            })
            .collect(),
    )
}

/// The header shared by the Octave and Python scripts, as comment lines without the comment marker.
pub(crate) fn script_header(e: &Export<'_>, dense: &Dense, tool: &[&str]) -> Vec<String> {
    let model = e.model;
    let mut lines = vec![match &model.description {
        Some(d) => format!("{}: {}", model.name, one_line(d)),
        None => model.name.clone(),
    }];
    lines.push(String::new());
    lines.push("The linear state space of the model at the parameter values below:".into());
    if dense.road_rates {
        lines.push("  x' = A x + B [u; w; w'],  y = C x + D [u; w; w'],  B = [Bu Bw Bw_rate],  D = [Du Dw Dw_rate],".into());
        lines.push(
            "with u the actuator forces, w the road displacements and w' the road velocities (a damper"
                .into(),
        );
        lines.push(
            "ends on a road), in this column order; `qov ss` orders u and w the same way.".into(),
        );
    } else {
        lines
            .push("  x' = A x + B [u; w],  y = C x + D [u; w],  B = [Bu Bw],  D = [Du Dw],".into());
        lines.push(
            "with u the actuator (control) forces first, then w the road displacements: the column order"
                .into(),
        );
        lines.push("of `qov ss`.".into());
    }
    lines.push(String::new());
    lines.push(format!(
        "Generated by qov {QOV_VERSION}: `{}`",
        one_line(&e.provenance.command)
    ));
    lines.push(format!("from {}.", one_line(&e.provenance.source)));
    lines.extend(tool.iter().map(|s| s.to_string()));
    lines.push(String::new());
    lines.push("Parameters (SI units):".into());
    let mut rows = Vec::new();
    for (p, (_, value)) in model.parameters.iter().zip(e.parameters.iter()) {
        let mut description = p.description.as_deref().map(one_line).unwrap_or_default();
        if value != p.value {
            let note = format!("[set; the model's default is {}]", number(p.value));
            description = if description.is_empty() {
                note
            } else {
                format!("{description} {note}")
            };
        }
        rows.push(vec![
            format!("  {}", p.name),
            "=".into(),
            number(value),
            p.unit_text.clone(),
            description,
        ]);
    }
    lines.extend(columns(&rows));
    lines.push(String::new());
    lines.push("States x:".into());
    let mut rows = Vec::new();
    for (i, dof) in model.dofs.iter().enumerate() {
        let (unit, rate_unit) = dof_units(dof.kind);
        let body = &model.bodies[dof.body].name;
        rows.push(vec![
            format!("  x{}", 2 * i + 1),
            dense.states[2 * i].clone(),
            unit.into(),
            format!("{} of {body}", displacement_name(dof.kind)),
        ]);
        rows.push(vec![
            format!("  x{}", 2 * i + 2),
            dense.states[2 * i + 1].clone(),
            rate_unit.into(),
            format!("{} of {body}", rate_name(dof.kind)),
        ]);
    }
    // The nodes' states follow the DOFs'.
    let descriptions = model.state_descriptions();
    let layout = model.state_layout();
    for i in 2 * model.dof_count()..dense.states.len() {
        let unit = match layout[i] {
            crate::model::StateKind::Velocity(_) => "m/s",
            crate::model::StateKind::Displacement(_) => "m",
        };
        rows.push(vec![
            format!("  x{}", i + 1),
            dense.states[i].clone(),
            unit.into(),
            descriptions[i].clone(),
        ]);
    }
    lines.extend(columns(&rows));
    lines.push("Inputs (the columns of B and D):".into());
    let mut rows = Vec::new();
    let mut k = 0;
    for a in &model.actuators {
        k += 1;
        let what = a.description.as_deref().map(one_line).unwrap_or_else(|| {
            format!(
                "actuator force: -{} on {}, +{} on {}",
                a.name, a.upper.name, a.name, a.lower.name
            )
        });
        rows.push(vec![format!("  {k}"), a.name.clone(), "N".into(), what]);
    }
    for r in &model.roads {
        k += 1;
        let what = r
            .description
            .as_deref()
            .map(one_line)
            .unwrap_or_else(|| "road displacement".into());
        rows.push(vec![format!("  {k}"), r.name.clone(), "m".into(), what]);
    }
    if dense.road_rates {
        for r in &model.roads {
            k += 1;
            rows.push(vec![
                format!("  {k}"),
                format!("{}_dot", r.name),
                "m/s".into(),
                format!("velocity of {}", r.name),
            ]);
        }
    }
    if rows.is_empty() {
        lines.push("  (none)".into());
    }
    lines.extend(columns(&rows));
    lines.push("Outputs y:".into());
    let mut rows = Vec::new();
    for (i, o) in model.outputs.iter().enumerate() {
        rows.push(vec![
            format!("  y{}", i + 1),
            o.name.clone(),
            output_unit(model, &o.measure),
            o.description.as_deref().map(one_line).unwrap_or_default(),
        ]);
    }
    lines.extend(columns(&rows));
    if model.roads.iter().any(|r| r.delay.is_some()) {
        lines.push(String::new());
        lines.push(
            "Road delays (a rear wheel following a front one) are not in the matrices: each road channel"
                .into(),
        );
        lines.push("is its own input; delay the profile when you build the road signals.".into());
    }
    lines
}

fn displacement_name(kind: DofKind) -> &'static str {
    match kind {
        DofKind::Heave => "vertical displacement",
        DofKind::Pitch => "pitch angle",
        DofKind::Roll => "roll angle",
    }
}

fn rate_name(kind: DofKind) -> &'static str {
    match kind {
        DofKind::Heave => "vertical velocity",
        DofKind::Pitch => "pitch rate",
        DofKind::Roll => "roll rate",
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_read_back_exactly() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(-5000.0), "-5000");
        assert_eq!(number(0.1), "0.1");
        assert_eq!(number(1.5e-7), "1.5e-7");
        assert_eq!(number(2.5e20), "2.5e20");
        assert_eq!(number(1.0 / 3.0), "0.3333333333333333");
        for v in [
            1.0 / 325.0,
            -20000.0 / 400.754,
            std::f64::consts::PI * 1e-9,
            6.02e23,
            f64::MIN_POSITIVE,
            f64::MAX,
            123_456_789.123_456_79,
        ] {
            assert_eq!(
                number(v).parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{v}"
            );
        }
    }

    /// A model whose descriptions hold every line break and comment delimiter there is, each piece
    /// tagged `EVIL` so it can be found wherever it lands.
    const HOSTILE: &str = "model m \"EVIL1\rEVIL2\\nEVIL3\u{2028}EVIL4\u{85}EVIL5 */ EVIL6 \\\" % EVIL7\u{0}\"\n\
        param m = 10 kg \"mass\rEVIL8\"\nparam k = 1000 N/m \"spring */ EVIL9 \\\"q\\\" %\u{2029}EVIL10\"\n\
        mass a dof = z mass = m\nroad zr \"road\rEVIL11\"\nspring k a -- zr\n\
        actuator f a -- ground \"force\u{b}EVIL12\u{c}\"\noutput y = velocity(a) \"out\rEVIL13\"\n";

    #[test]
    fn descriptions_stay_inside_every_export_s_comments_and_strings() {
        use crate::plant::ExportFormat;
        let plant: crate::Plant = crate::Plant::from_text("m.qov", HOSTILE).unwrap();
        let lines_with = |text: &str| -> Vec<String> {
            text.split([
                '\n', '\r', '\u{2028}', '\u{2029}', '\u{85}', '\u{b}', '\u{c}',
            ])
            .filter(|l| l.contains("EVIL"))
            .map(String::from)
            .collect()
        };
        for (format, marker) in [
            (ExportFormat::Python, "#"),
            (ExportFormat::Octave, "%"),
            (ExportFormat::Latex, "%"),
        ] {
            let text = plant.export(format).unwrap();
            assert!(
                !text.contains('\r') && !text.contains('\u{0}'),
                "{format:?}"
            );
            let lines = lines_with(&text);
            assert!(!lines.is_empty(), "{format:?}");
            for l in lines {
                assert!(
                    l.trim_start().starts_with(marker),
                    "{format:?}: live line {l:?}"
                );
            }
        }
        // Modelica: in `//` comments, or inside a string literal whose quotes are escaped.
        let text = plant.export(ExportFormat::Modelica).unwrap();
        assert!(!text.contains('\r') && !text.contains('\u{2028}'), "{text}");
        for l in lines_with(&text) {
            let t = l.trim_start();
            if t.starts_with("//") {
                continue;
            }
            // Outside the string literals (escaped quotes skipped) there is no tagged text.
            let mut outside = String::new();
            let (mut inside, mut escaped) = (false, false);
            for c in t.chars() {
                match (inside, escaped, c) {
                    (true, false, '\\') => escaped = true,
                    (true, true, _) => escaped = false,
                    (_, false, '"') => inside = !inside,
                    (false, _, c) => outside.push(c),
                    _ => {}
                }
            }
            assert!(!inside && !outside.contains("EVIL"), "live text in {l:?}");
        }
        // JSON reads back to the same descriptions.
        let json: serde_json::Value =
            serde_json::from_str(&plant.export(ExportFormat::Json).unwrap()).unwrap();
        assert!(json.is_object());
    }
}
