//! `qov report [MODEL] [--out DIR]`: without a model, the paper's whole study in one run, on built-in
//! defaults; with one, the study of that model in its own names ([`qov::core::study::report::model_study`]:
//! its time response to `--road`, the criteria of its declared roles, transmissibility, modes, ISO 2631
//! at its comfort points, and with `--controller` a comparison and a `--gain-study`). `--paper` runs
//! the paper's study on the given model instead.
//!
//! Road bump in the time domain (Figure 3), transmissibility (Figure 4), the skyhook gain study, the
//! 2/3/7-DOF comparison, the modes, the section 3.3 criteria and the ISO 2631 comfort on an ISO 8608
//! road. The library computes the study ([`qov::core::study::report`]); this module draws its figures as
//! SVG and PNG (through `cli::plot`, as every picture qov draws) with the numbers of each in a CSV beside
//! it, writes one `index.html` and prints a summary on stdout. The folder is written whole or not at all.

mod html;
mod output;

use super::error::CliError;
use super::load;
use crate::cli::plot::{self, Format};
use html::{Header, Page, ParameterLine, SummaryLine};
use output::Staged;
use qov::core::study::report::{Block, Figure, ModelStudyOptions, Study, StudyOptions, Table};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The model of the paper's study when none is given.
const PAPER_MODEL: &str = "quarter-7dof";

/// Arguments of `qov report`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct ReportArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file: the report of that model. Without
    /// one, the paper's study of quarter-7dof with its 2/3/7-DOF comparison.
    pub model: Option<String>,
    /// Run the paper's study (bump, skyhook gain study, 2/3/7-DOF comparison, Figure 4, criteria) on
    /// the given model instead of the model's own report.
    #[arg(long)]
    pub paper: bool,
    /// The road event of the model's report: bump, step, sine, chirp, iso8608[:...], csv:FILE, flat.
    #[arg(long, value_name = "SPEC", default_value = "bump")]
    pub road: String,
    /// A controller compared with passive in the model's report (default: the parameter file's
    /// [controller] kind, else none).
    #[arg(long, value_enum)]
    pub controller: Option<crate::cli::sim::ControllerKind>,
    #[command(flatten)]
    pub gains: crate::cli::sim::GainArgs,
    /// The controller's gains to study, Ns/m, comma-separated (its skyhook gain; a groundhook's cgnd).
    #[arg(long = "gain-study", value_name = "NS/M,...", value_delimiter = ',')]
    pub gain_study: Vec<f64>,
    #[command(flatten)]
    pub run: crate::cli::args::RunArgs,
    #[command(flatten)]
    pub parameters: crate::cli::args::ParameterArgs,
    /// The folder to write the report into. It is built beside the folder and swapped in whole when
    /// complete (a killed run leaves the old report or the new one, and the next run tidies up); an
    /// existing folder is replaced only if it is a report qov wrote (its `.qov-report` marker lists
    /// every file in it) or with --force. Not `-`: a report is many files.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    #[command(flatten)]
    pub force: crate::cli::args::ForceArg,
}

/// How many steps the progress bar counts.
const STEPS: u64 = 8;

fn invalid(e: impl std::fmt::Display) -> CliError {
    CliError::Invalid(e.to_string())
}

/// A progress bar of `steps` steps on a terminal, else a hidden one.
pub(crate) fn progress_bar(steps: u64) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(steps);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}") {
        b.set_style(style);
    }
    b
}

/// The report being written: the staged folder and the page.
struct Report<'a> {
    staged: &'a Staged,
    page: Page,
}

impl Report<'_> {
    /// Renders one block of the study: on the page, and as files in the folder.
    fn block(&mut self, block: &Block) -> Result<(), CliError> {
        match block {
            Block::Heading(text) => self.page.heading(text),
            Block::Paragraph(text) => self.page.paragraph(text),
            Block::Figure(f) => self.figure(f)?,
            Block::Table(t) => self.table(t)?,
            Block::Data(d) => {
                let name = format!("{}.csv", d.stem);
                self.staged
                    .write(&name, output::columns_csv(&d.data))
                    .map_err(invalid)?;
                self.page.file(&name);
            }
        }
        Ok(())
    }

    /// The figure's SVG, PNG and CSV, and the figure on the page.
    fn figure(&mut self, f: &Figure) -> Result<(), CliError> {
        let figure = plot::figures::report(f);
        for (format, ext) in [(Format::Svg, "svg"), (Format::Png, "png")] {
            let name = format!("{}.{ext}", f.stem);
            let picture = plot::render(&figure, format).map_err(|e| {
                invalid(format!(
                    "cannot draw `{}`: {e}",
                    self.staged.dir().join(&name).display()
                ))
            })?;
            self.staged.write(&name, picture.bytes).map_err(invalid)?;
        }
        let csv_name = format!("{}.csv", f.stem);
        self.staged
            .write(&csv_name, output::columns_csv(&f.data))
            .map_err(invalid)?;
        let svg = std::fs::read_to_string(self.staged.dir().join(format!("{}.svg", f.stem)));
        let size = svg.ok().and_then(|svg| html::svg_size(&svg));
        self.page.figure(&f.stem, &f.caption, &csv_name, size);
        Ok(())
    }

    /// The table's CSV, and the table on the page with the name of its CSV.
    fn table(&mut self, t: &Table) -> Result<(), CliError> {
        let name = format!("{}.csv", t.stem);
        self.staged
            .write(&name, output::table_csv(&t.header, &t.rows))
            .map_err(invalid)?;
        self.page.table(&t.stem, &t.header, &t.rows, &name);
        Ok(())
    }
}

/// The stdout summary: the title, the key numbers aligned, and where the report went.
fn summary(title: &str, study: &Study, target: &std::path::Path, seconds: f64) -> String {
    let mut out = format!("{title}\n");
    let width = study
        .summary
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    for (k, v) in &study.summary {
        let _ = writeln!(out, "  {k:<width$}  {v}");
    }
    let _ = write!(
        out,
        "wrote {} ({seconds:.2} s): open {}/index.html",
        target.display(),
        target.display()
    );
    out
}

/// The environment variable that fixes the page's date (seconds since 1970-01-01 00:00 UTC), for
/// reproducible output; see <https://reproducible-builds.org/specs/source-date-epoch/>.
const SOURCE_DATE_EPOCH: &str = "SOURCE_DATE_EPOCH";

/// When the report is made, as its page shows it: `SOURCE_DATE_EPOCH` when set, else the system clock.
fn made_at() -> Result<String, CliError> {
    let seconds = match std::env::var(SOURCE_DATE_EPOCH) {
        Ok(text) if !text.trim().is_empty() => text.trim().parse::<u64>().map_err(|_| {
            CliError::Invalid(format!(
                "{SOURCE_DATE_EPOCH} must be a whole number of seconds since 1970-01-01 00:00 UTC \
                 (as `date +%s` prints), not `{text}`"
            ))
        })?,
        Err(std::env::VarError::NotUnicode(text)) => {
            return Err(CliError::Invalid(format!(
                "{SOURCE_DATE_EPOCH} must be a whole number of seconds since 1970-01-01 00:00 UTC, not `{}`",
                text.to_string_lossy()
            )));
        }
        _ => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_err(|_| {
                CliError::Invalid(format!(
                    "the system clock is before 1970: set {SOURCE_DATE_EPOCH} to date the report"
                ))
            })?
            .as_secs(),
    };
    Ok(html::utc_date(seconds))
}

/// The page's header from the study.
fn header(study: &Study, title: &str, command: String, date: String) -> Header {
    Header {
        title: title.to_string(),
        model: study.model.clone(),
        intro: study.intro.clone(),
        controller: study.controller.clone(),
        parameters: study
            .parameters
            .iter()
            .map(|p| ParameterLine {
                name: p.name.clone(),
                value: p.value.to_string(),
                unit: p.unit.clone(),
                description: p.description.clone(),
            })
            .collect(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        date,
        command,
    }
}

/// The summary lines with the titles of their sections, as the page shows them.
fn summary_lines(study: &Study) -> Vec<SummaryLine> {
    study
        .summary_by_section()
        .map(|(section, (label, value))| SummaryLine {
            section: section.map(str::to_string),
            label: label.clone(),
            value: value.clone(),
        })
        .collect()
}

/// A report folder being made: staged beside its target, and the time and date it was started.
pub(crate) struct ReportFolder {
    staged: Staged,
    made: String,
    start: std::time::Instant,
}

impl ReportFolder {
    /// Stages the folder `out` (`what` says what goes in it, for the refusal of `-`); an unwritable
    /// folder or one qov did not write (without `force`) fails here, before any work. `inputs` are
    /// the files the command reads, which the folder may not replace.
    pub(crate) fn open<'a>(
        out: &Path,
        what: &str,
        force: &crate::cli::args::ForceArg,
        inputs: impl IntoIterator<Item = &'a Path>,
    ) -> Result<Self, CliError> {
        let start = std::time::Instant::now();
        crate::cli::args::refuse_stdout(out, what, None)?;
        let made = made_at()?;
        let staged = Staged::new(out, &force.policy(inputs)).map_err(invalid)?;
        Ok(ReportFolder {
            staged,
            made,
            start,
        })
    }

    /// Writes `study` (figures as SVG, PNG and CSV, tables as CSV, one `index.html`) and swaps the
    /// folder in; returns the summary to print. `command` is the command line the page shows.
    pub(crate) fn write(
        self,
        study: &Study,
        command: String,
        bar: &indicatif::ProgressBar,
    ) -> Result<String, CliError> {
        let mut r = Report {
            staged: &self.staged,
            page: Page::default(),
        };
        for block in &study.blocks {
            r.block(block)?;
        }
        bar.set_message("index.html");
        bar.inc(1);
        let title = format!("qov report: {}", study.model);
        self.staged
            .write(
                "index.html",
                r.page.finish(
                    &header(study, &title, command, self.made),
                    &summary_lines(study),
                ),
            )
            .map_err(invalid)?;
        bar.finish_and_clear();
        let target = self.staged.commit().map_err(invalid)?;
        Ok(summary(
            &title,
            study,
            &target,
            self.start.elapsed().as_secs_f64(),
        ))
    }
}

/// Runs `qov report`.
pub fn run(args: ReportArgs) -> Result<String, CliError> {
    let model = args
        .model
        .clone()
        .unwrap_or_else(|| PAPER_MODEL.to_string());
    let loaded = load::load(&model)?;
    let paper = args.paper || args.model.is_none();
    let mut inputs = vec![PathBuf::from(&model)];
    inputs.extend(args.parameters.params.clone());
    if let Some(file) = crate::cli::args::road_file(&args.road) {
        inputs.push(file.to_path_buf());
    }
    if paper {
        refuse_model_flags(&args)?;
    }
    // An unwritable output folder fails here, before any work.
    let folder = ReportFolder::open(
        &args.out,
        "`qov report` writes a folder (figures, tables, index.html)",
        &args.force,
        inputs.iter().map(PathBuf::as_path),
    )?;
    if paper {
        let bar = progress_bar(STEPS);
        let options = StudyOptions {
            comparison: &qov::models::PAPER_REDUCTIONS,
        };
        let study = loaded.report_study(&options, &mut |step| {
            bar.set_message(step.to_string());
            bar.inc(1);
        })?;
        let command = match &args.model {
            Some(m) => format!("qov report {m} --paper"),
            None => format!("qov report {PAPER_MODEL}"),
        };
        return folder.write(&study, command, &bar);
    }
    let (params, file) = crate::cli::sim::parameters(
        loaded.model(),
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    let plant = loaded.with_parameters(params)?;
    let controller = match args.controller {
        Some(kind) => Some(crate::cli::sim::controller_spec(Some(kind), &args.gains).or(&file)),
        None => file
            .kind
            .filter(|k| *k != qov::core::time::controller_spec::ControllerKind::Passive)
            .map(|_| crate::cli::sim::controller_spec(None, &args.gains).or(&file)),
    };
    if controller.is_none() && !args.gain_study.is_empty() {
        return Err(CliError::Invalid(
            "--gain-study varies a controller's gain: give one with --controller".into(),
        ));
    }
    let options = ModelStudyOptions {
        road: args.road.parse()?,
        controller,
        gains: args.gain_study.clone(),
        options: args.run.options(),
        ..ModelStudyOptions::default()
    };
    let bar = progress_bar(MODEL_STEPS);
    let study = plant.model_study(&options, &mut |step| {
        bar.set_message(step.to_string());
        bar.inc(1);
    })?;
    // The command line as given, from the subcommand on.
    let words: Vec<String> = std::env::args().collect();
    let from = words
        .iter()
        .position(|w| w == "report")
        .map_or(words.len(), |i| i + 1);
    let command = std::iter::once("qov report".to_string())
        .chain(words[from..].iter().cloned())
        .collect::<Vec<_>>()
        .join(" ");
    folder.write(&study, command, &bar)
}

/// How many steps the progress bar of a model's report counts.
const MODEL_STEPS: u64 = 7;

/// The paper's study runs on its own settings: the model report's flags are refused with it.
fn refuse_model_flags(args: &ReportArgs) -> Result<(), CliError> {
    let given = [
        ("--road", args.road != "bump"),
        ("--controller", args.controller.is_some()),
        ("--gain-study", !args.gain_study.is_empty()),
        ("--set", !args.parameters.set.is_empty()),
        ("--params", args.parameters.params.is_some()),
    ];
    if let Some((flag, _)) = given.iter().find(|(_, g)| *g) {
        return Err(CliError::Invalid(format!(
            "{flag} is a setting of a model's report; the paper's study (`qov report` without a model, or \
             --paper) runs on the paper's settings. Name a model: `qov report MODEL {flag} ...`"
        )));
    }
    Ok(())
}
