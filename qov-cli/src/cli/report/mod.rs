//! `qov report [MODEL] [--out DIR]`: the paper's whole study in one run, on built-in defaults.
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
use html::Page;
use output::Staged;
use crate::cli::plot::{self, Format};
use qov::core::study::report::{Block, Figure, Study, StudyOptions, Table};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Arguments of `qov report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// A built-in model name (see `qov list`) or a path to a .qov file.
    #[arg(default_value = "quarter-7dof")]
    pub model: String,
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

/// A progress bar on a terminal, else a hidden one.
fn progress_bar() -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(STEPS);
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
            Block::Data(d) => self
                .staged
                .write(&format!("{}.csv", d.stem), output::columns_csv(&d.data))
                .map_err(invalid)?,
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
        self.page.figure(&f.stem, &f.caption, &csv_name);
        Ok(())
    }

    /// The table's CSV, and the table on the page with the name of its CSV.
    fn table(&mut self, t: &Table) -> Result<(), CliError> {
        let name = format!("{}.csv", t.stem);
        self.staged
            .write(&name, output::table_csv(&t.header, &t.rows))
            .map_err(invalid)?;
        self.page.table(&t.header, &t.rows);
        self.page.paragraph(&format!("(table data: {name})"));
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

/// Runs `qov report`.
pub fn run(args: ReportArgs) -> Result<String, CliError> {
    let start = std::time::Instant::now();
    crate::cli::args::refuse_stdout(
        &args.out,
        "`qov report` writes a folder (figures, tables, index.html)",
        None,
    )?;
    let loaded = load::load(&args.model)?;
    // An unwritable output folder fails here, before any work.
    let policy = args.force.policy([Path::new(&args.model)]);
    let staged = Staged::new(&args.out, &policy).map_err(invalid)?;
    let bar = progress_bar();
    let options = StudyOptions {
        comparison: &qov::models::PAPER_REDUCTIONS,
    };
    let study = loaded.report_study(&options, &mut |step| {
        bar.set_message(step.to_string());
        bar.inc(1);
    })?;
    let mut r = Report {
        staged: &staged,
        page: Page::default(),
    };
    r.page.paragraph(&format!(
        "{} Generated by `qov report {}`.",
        study.intro, args.model
    ));
    for block in &study.blocks {
        r.block(block)?;
    }
    bar.set_message("index.html");
    bar.inc(1);
    let title = format!("qov report: {}", study.model);
    staged
        .write("index.html", r.page.finish(&title))
        .map_err(invalid)?;
    bar.finish_and_clear();
    let target = staged.commit().map_err(invalid)?;
    Ok(summary(
        &title,
        &study,
        &target,
        start.elapsed().as_secs_f64(),
    ))
}
