//! `qov compare MODEL MODEL ...`: variants of models side by side — modes, the bump metrics, the
//! transmissibility peaks and the random-road RMS of the outputs they share — as a text table, JSON or
//! CSV, and with `--out DIR` as a report folder of overlaid figures. The library computes the
//! comparison ([`qov::core::study::compare`]); this module renders it.

use super::error::CliError;
use super::report::{ReportFolder, progress_bar};
use super::table::{Align, TextTable};
use qov::core::freq::frequency::{Spacing, grid};
use qov::core::study::compare::{self, CompareOptions, Comparison, Row, Variant, cell};
use qov::core::time::controller_spec::ControllerSpec;
use qov::core::time::road_spec::RoadSpec;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How `compare` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Tables, section by section, a column per variant.
    Text,
    /// One JSON object: `variants` (with their modes) and `rows`.
    Json,
    /// One CSV row per quantity: section, quantity, unit, then a column per variant.
    Csv,
}

/// Arguments of `qov compare`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// The variants: each a built-in model name or a .qov file, optionally with parameter changes,
    /// `MODEL:--set NAME=VALUE,NAME=VALUE`, or a parameter file, `MODEL:PARAMETERS.toml`.
    #[arg(required = true, value_name = "MODEL")]
    pub variants: Vec<String>,
    /// The road of the time-domain run (see `qov sim --help`).
    #[arg(long, value_name = "SPEC", default_value = "bump")]
    pub road: String,
    /// The controller of every run, as `qov sweep --controller` spells it (`skyhook:csky=5000`); any
    /// but passive makes the frequency response the controller-in-the-loop sine sweep.
    #[arg(long, value_name = "SPEC", default_value = "passive")]
    pub controller: String,
    #[command(flatten)]
    pub run: crate::cli::args::RunArgs,
    /// Lowest frequency of the transmissibility, Hz.
    #[arg(long, value_name = "HZ", default_value_t = compare::FROM_HZ)]
    pub from: f64,
    /// Highest frequency of the transmissibility, Hz.
    #[arg(long, value_name = "HZ", default_value_t = compare::TO_HZ)]
    pub to: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, value_name = "N", default_value_t = compare::POINTS)]
    pub points: usize,
    /// The random road of the RMS, as `qov freq --rms` takes it: iso8608[:class=C,speed=20,...].
    #[arg(long, value_name = "SPEC", default_value = "iso8608")]
    pub random_road: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Also write the comparison as a report folder: the overlaid figures (SVG, PNG and their CSV),
    /// the tables as CSV and one `index.html`, written whole or not at all, as `qov report` does.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
}

fn invalid(e: impl std::fmt::Display) -> CliError {
    CliError::Invalid(e.to_string())
}

/// The comparison's options from the flags.
fn options(args: &CompareArgs) -> Result<CompareOptions, CliError> {
    let road: RoadSpec = args.road.parse()?;
    let controller: ControllerSpec = args
        .controller
        .parse()
        .map_err(|e| invalid(format!("--controller {}: {e}", args.controller)))?;
    let frequencies_hz = grid(args.from, args.to, args.points, Spacing::Log)
        .map_err(|e| invalid(format!("--from/--to/--points: {e}")))?;
    let spectrum = args
        .random_road
        .parse::<RoadSpec>()
        .and_then(|r| r.spectrum())
        .map_err(|e| invalid(format!("--random-road {}: {e}", args.random_road)))?;
    Ok(CompareOptions {
        road,
        controller,
        options: args.run.options(),
        frequencies_hz,
        spectrum,
    })
}

/// The variants as written, with `MODEL:--set` and the assignments after it (a shell word of their
/// own when written with a space) joined into one.
fn specs(words: &[String]) -> Result<Vec<String>, CliError> {
    let mut out = Vec::new();
    let mut words = words.iter();
    while let Some(w) = words.next() {
        if w.ends_with(":--set") {
            let Some(assignments) = words.next() else {
                return Err(invalid(format!(
                    "`{w}` names no assignment; write `{w} NAME=VALUE,NAME=VALUE`"
                )));
            };
            out.push(format!("{w} {assignments}"));
        } else {
            out.push(w.clone());
        }
    }
    Ok(out)
}

/// Runs `qov compare`.
pub fn run(args: CompareArgs) -> Result<String, CliError> {
    let options = options(&args)?;
    let specs = specs(&args.variants)?;
    // An unwritable folder, or one qov did not write, fails before the runs.
    let folder = match &args.out {
        Some(out) => Some(ReportFolder::open(
            out,
            "`qov compare --out` writes a folder (figures, tables, index.html)",
            &args.force,
            inputs(&specs, &args.road).iter().map(PathBuf::as_path),
        )?),
        None => None,
    };
    let variants = specs
        .iter()
        .map(|spec| Variant::<qov::models::Builtins>::parse(spec))
        .collect::<Result<Vec<_>, _>>()?;
    let comparison = compare::compare(&variants, &options)?;
    let printed = match args.format {
        Format::Text => text(&comparison),
        Format::Json => serde_json::to_string_pretty(&to_json(&comparison))?,
        Format::Csv => csv(&comparison),
    };
    let Some(folder) = folder else {
        return Ok(printed);
    };
    let command = format!("qov compare {}", args.variants.join(" "));
    let wrote = folder.write(&comparison.study(), command, &progress_bar(1))?;
    let wrote = wrote.lines().last().unwrap_or_default().to_string();
    Ok(match args.format {
        Format::Text => format!("{printed}\n{wrote}"),
        // JSON and CSV stay parseable on stdout; where the folder went goes to stderr.
        Format::Json | Format::Csv => {
            eprintln!("{wrote}");
            printed
        }
    })
}

/// The files a comparison reads (each variant's model and parameter file, a road profile), which its
/// `--out` folder may not replace: every reading of each spec, since a name that is not a file is no
/// harm here.
fn inputs(specs: &[String], road: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for spec in specs {
        out.push(PathBuf::from(spec));
        if let Some((model, _)) = spec.split_once(":--set") {
            out.push(PathBuf::from(model.trim()));
        }
        if let Some((model, file)) = spec.rsplit_once(':') {
            out.push(PathBuf::from(model));
            out.push(PathBuf::from(file));
        }
    }
    out.extend(crate::cli::args::road_file(road).map(Path::to_path_buf));
    out
}

/// The readable tables.
fn text(c: &Comparison) -> String {
    let labels = c.labels();
    let mut out = String::from("variants:\n");
    let mut t = TextTable::new("  ")
        .column(Align::Left, 0, "")
        .column(Align::Left, 0, "  ")
        .column(Align::Right, 0, "  ")
        .column(Align::Right, 0, "  ")
        .column(Align::Left, 0, "  ");
    t.row(["variant", "model", "DOFs", "states", "source"]);
    for r in &c.variants {
        t.row([
            r.label.clone(),
            r.model.clone(),
            r.dofs.len().to_string(),
            r.states.to_string(),
            r.source.clone(),
        ]);
    }
    out.push_str(&t.render());
    let sections = [
        ("modes", "modes".to_string()),
        (
            "bump",
            format!("time domain: {} ({})", c.road, c.controller),
        ),
        (
            "transmissibility",
            format!(
                "transmissibility from {} over {} to {} Hz",
                c.variants[0].frequency.input, c.band.from_hz, c.band.to_hz
            ),
        ),
        ("random road", format!("random road: {}", c.spectrum)),
    ];
    for (section, title) in sections {
        let rows: Vec<&Row> = c.section(section).collect();
        if rows.is_empty() {
            continue;
        }
        let _ = write!(out, "\n{title}:\n");
        let mut t = TextTable::new("  ")
            .column(Align::Left, 0, "")
            .column(Align::Left, 0, "  ");
        for _ in &labels {
            t = t.column(Align::Right, 0, "  ");
        }
        let mut header = vec!["quantity".to_string(), "unit".to_string()];
        header.extend(labels.iter().map(|l| l.to_string()));
        t.row(header);
        for r in rows {
            let mut cells = vec![r.quantity.clone(), r.unit.clone()];
            cells.extend(
                r.values
                    .iter()
                    .zip(&r.at_band_edge)
                    .map(|(v, e)| cell(*v, *e)),
            );
            t.row(cells);
        }
        out.push_str(&t.render());
    }
    if c.shared_outputs.is_empty() {
        out.push_str(
            "\nnote: the variants share no output by name, so no transmissibility is compared\n",
        );
    }
    out.trim_end().to_string()
}

/// A number for JSON: `null` when absent or not finite.
fn number(v: Option<f64>) -> Value {
    v.filter(|v| v.is_finite())
        .map_or(Value::Null, |v| json!(v))
}

/// The comparison as one JSON object.
fn to_json(c: &Comparison) -> Value {
    let variants: Vec<Value> = c
        .variants
        .iter()
        .map(|r| {
            let modes: Vec<Value> = r
                .modes
                .modes
                .iter()
                .map(|m| {
                    json!({
                        "frequency_hz": number(Some(m.frequency_hz)),
                        "damped_frequency_hz": number(Some(m.damped_frequency_hz)),
                        "damping_ratio": number(Some(m.damping_ratio)),
                        "dominant": m.dominant,
                    })
                })
                .collect();
            json!({
                "label": r.label,
                "model": r.model,
                "source": r.source,
                "dofs": r.dofs,
                "states": r.states,
                "modes": modes,
                "metrics": r.run.metrics(),
            })
        })
        .collect();
    let rows: Vec<Value> = c
        .rows
        .iter()
        .map(|r| {
            json!({
                "section": r.section,
                "quantity": r.quantity,
                "unit": r.unit,
                "values": r.values.iter().map(|v| number(*v)).collect::<Vec<_>>(),
                "at_band_edge": r.at_band_edge,
            })
        })
        .collect();
    json!({
        "road": c.road,
        "controller": c.controller,
        "band_hz": [c.band.from_hz, c.band.to_hz],
        "random_road": c.spectrum,
        "labels": c.labels(),
        "shared_dofs": c.shared_dofs,
        "shared_outputs": c.shared_outputs,
        "variants": variants,
        "rows": rows,
    })
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// One CSV row per quantity, a column per variant; empty where a variant has no value.
fn csv(c: &Comparison) -> String {
    let mut out = String::from("section,quantity,unit");
    for l in c.labels() {
        out.push(',');
        out.push_str(&field(l));
    }
    out.push('\n');
    for r in &c.rows {
        let _ = write!(
            out,
            "{},{},{}",
            field(r.section),
            field(&r.quantity),
            field(&r.unit)
        );
        for v in &r.values {
            out.push(',');
            if v.is_some_and(f64::is_finite) {
                out.push_str(&qov::core::study::format_number(*v));
            }
        }
        out.push('\n');
    }
    out.trim_end().to_string()
}
