//! `qov modes MODEL`: natural frequencies, damping ratios and mode shapes from the eigenvalues of A;
//! `--plot FILE.svg|FILE.png` draws the shapes (`cli::plot`).

use super::error::CliError;
use super::load;
use super::plot::{PlotFile, figures};
use qov::core::freq::modal::{self, Modes};
use qov::{NumericSystem, ParameterSet};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// How `modes` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table of modes, then the real (overdamped) ones.
    Text,
    /// One JSON object: `modes` (sorted by frequency) and `overdamped`.
    Json,
}

/// Arguments of `qov modes`.
#[derive(Debug, clap::Args)]
pub struct ModesArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    pub model: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// Draw the mode shapes into FILE.svg or FILE.png (twice the size in pixels): a bar chart per mode,
    /// a bar per DOF, its frequency and damping ratio in the title. Written whole or not at all; an
    /// existing file is replaced only if qov drew it (or with --force).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
}

/// Runs `qov modes`.
pub fn run(args: ModesArgs) -> Result<String, CliError> {
    let loaded = load::load(&args.model)?;
    let params = load::parameters(
        loaded.model(),
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    let refused = |e: &dyn std::fmt::Display| {
        CliError::Invalid(format!(
            "cannot compute the modes of `{}`: {e}",
            loaded.model().name
        ))
    };
    let plot = match &args.plot {
        Some(path) => {
            let inputs = [
                Some(std::path::Path::new(&args.model)),
                args.parameters.params.as_deref(),
            ];
            let policy = args.force.policy(inputs.into_iter().flatten());
            Some(PlotFile::open(path, &policy, "--plot")?)
        }
        None => None,
    };
    let numeric = NumericSystem::checked(loaded.symbolic(), &params).map_err(|e| refused(&e))?;
    let modes = modal::analyse(&numeric).map_err(|e| refused(&e))?;
    if let Some(file) = plot {
        file.write(&figures::modes(&loaded.model().name, &modes))?;
    }
    Ok(match args.format {
        Format::Json => super::json::to_string(&json_value(&loaded.model().name, &params, &modes))?,
        Format::Text => text(&loaded.model().name, &modes),
    })
}

fn json_value(model: &str, params: &ParameterSet, modes: &Modes) -> Value {
    let parameters: serde_json::Map<String, Value> = params
        .iter()
        .map(|(name, value)| (name.to_string(), json!(value)))
        .collect();
    let oscillatory: Vec<Value> = modes
        .modes
        .iter()
        .map(|m| {
            json!({
                "frequency_hz": m.frequency_hz,
                "damped_frequency_hz": m.damped_frequency_hz,
                "damping_ratio": m.damping_ratio,
                "eigenvalue": [m.eigenvalue.re, m.eigenvalue.im],
                "dominant": m.dominant,
                "shape": m.shape.iter().map(|z| z.re).collect::<Vec<f64>>(),
                "shape_imag": m.shape.iter().map(|z| z.im).collect::<Vec<f64>>(),
            })
        })
        .collect();
    let overdamped: Vec<Value> = modes
        .overdamped
        .iter()
        .map(|m| {
            json!({
                "eigenvalue": m.eigenvalue,
                "time_constant_s": m.time_constant_s,
                "dominant": m.dominant,
                "shape": m.shape,
            })
        })
        .collect();
    json!({
        "model": model,
        "dofs": modes.dofs,
        "modes": oscillatory,
        "overdamped": overdamped,
        "parameters": parameters,
    })
}

fn text(model: &str, modes: &Modes) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{model}: {} oscillatory modes, {} overdamped (real eigenvalues)",
        modes.modes.len(),
        modes.overdamped.len()
    );
    let _ = writeln!(
        out,
        "shapes: each DOF's displacement amplitude against the dominant DOF's (= 1), negative when in \
         opposition; phases more than 5 deg off in phase or opposition are listed below the mode"
    );
    let name_width = modes.dofs.iter().map(|d| d.len()).max().unwrap_or(0);
    let cell_width = name_width.max(6);
    let mut header = format!(
        "\n{:>4}  {:>10}  {:>10}  {:>7}  {:<name_width$}",
        "mode", "f_n (Hz)", "f_d (Hz)", "zeta", "dominant"
    );
    for d in &modes.dofs {
        let _ = write!(header, "  {d:>cell_width$}");
    }
    let _ = writeln!(out, "{}", header.trim_end());
    for (i, m) in modes.modes.iter().enumerate() {
        let mut line = format!(
            "{:>4}  {:>10.4}  {:>10.4}  {:>7.4}  {:<name_width$}",
            i + 1,
            m.frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            m.dominant
        );
        for z in &m.shape {
            // Signed magnitude: the sign says in phase or in opposition with the dominant DOF.
            let phase = z.arg().to_degrees();
            let sign = if phase.abs() > 90.0 { -1.0 } else { 1.0 };
            let _ = write!(line, "  {:>cell_width$.3}", sign * z.norm());
        }
        let _ = writeln!(out, "{line}");
        let off: Vec<String> = modes
            .dofs
            .iter()
            .zip(&m.shape)
            .filter_map(|(d, z)| {
                let phase = z.arg().to_degrees();
                let from_axis = if phase.abs() > 90.0 {
                    phase - 180.0_f64.copysign(phase)
                } else {
                    phase
                };
                (z.norm() > 0.05 && from_axis.abs() > 5.0).then(|| format!("{d} {from_axis:+.0}"))
            })
            .collect();
        if !off.is_empty() {
            let _ = writeln!(out, "{:>6}phase (deg): {}", "", off.join(", "));
        }
    }
    if !modes.overdamped.is_empty() {
        let _ = writeln!(
            out,
            "\n{:>4}  {:>12}  {:>14}  dominant",
            "real", "lambda (1/s)", "tau (s)"
        );
        for (i, m) in modes.overdamped.iter().enumerate() {
            let tau = m
                .time_constant_s
                .map_or_else(|| "inf".to_string(), |t| format!("{t:.6}"));
            let _ = writeln!(
                out,
                "{:>4}  {:>12.4}  {:>14}  {}",
                i + 1,
                m.eigenvalue,
                tau,
                m.dominant
            );
        }
    }
    out
}
