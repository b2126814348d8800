//! The `--out DIR` files of `qov sim`: the folder is written beside DIR and swapped in whole, so the
//! time series and the metrics are always of the same run.

use super::SimArgs;
use crate::cli::args::{json_begins_with, output_error, print_notes, refuse_stdout, road_file};
use crate::cli::error::CliError;
use qov::core::output::{FolderKind, FolderOutput, Ownership};
use std::io::Write as _;
use std::path::Path;

/// The time series `--out DIR` writes.
const TIMESERIES_FILE: &str = "timeseries.csv";
/// The metrics `--out DIR` writes.
const METRICS_FILE: &str = "metrics.json";

/// Whether a file starts as `timeseries.csv` does.
fn is_timeseries(head: &[u8]) -> bool {
    head.starts_with(b"time,")
}

/// Whether a file is a `metrics.json` of `qov sim`.
fn is_metrics(head: &[u8]) -> bool {
    json_begins_with(head, &["controller", "dt", "duration", "engine"])
}

/// The folder of `qov sim --out`: it holds only the two files, which a later run replaces.
const SIM_FOLDER: FolderKind = FolderKind {
    what: "an output of `qov sim`",
    ownership: Ownership::Files(&[(TIMESERIES_FILE, is_timeseries), (METRICS_FILE, is_metrics)]),
};

/// The output folder being written, opened before the run (so that an unwritable or refused folder
/// fails first) and swapped into place when complete.
pub(super) struct OutFiles {
    folder: FolderOutput,
}

/// Opens `--out`'s folder, if given.
pub(super) fn open(args: &SimArgs) -> Result<Option<OutFiles>, CliError> {
    let Some(dir) = args.out.as_deref() else {
        return Ok(None);
    };
    refuse_stdout(
        dir,
        "`qov sim --out` writes a folder (timeseries.csv, metrics.json)",
        Some("`--format json` prints the metrics on stdout"),
    )?;
    let inputs = [
        Some(Path::new(&args.model)),
        args.parameters.params.as_deref(),
        road_file(&args.road),
    ];
    let policy = args.force.policy(inputs.into_iter().flatten());
    let mut folder = FolderOutput::open(dir, &SIM_FOLDER, &policy).map_err(output_error)?;
    print_notes(folder.take_notes());
    Ok(Some(OutFiles { folder }))
}

/// `timeseries.csv` being written into the folder.
pub(super) type CsvFile = std::io::BufWriter<std::fs::File>;

impl OutFiles {
    /// Creates `timeseries.csv` in the folder being written, for the rows to go into as they come.
    pub(super) fn timeseries(&mut self) -> Result<CsvFile, CliError> {
        let file = self.folder.create(TIMESERIES_FILE).map_err(output_error)?;
        Ok(std::io::BufWriter::new(file))
    }

    /// Ends `timeseries.csv` (`csv`: its writer, or the error writing it), writes `metrics.json` and
    /// swaps the folder in.
    pub(super) fn finish(
        mut self,
        csv: std::io::Result<CsvFile>,
        json: &str,
    ) -> Result<(), CliError> {
        let shown = self.folder.path().join(TIMESERIES_FILE);
        let fail = |source| CliError::Write {
            path: shown.display().to_string(),
            source,
        };
        let mut w = csv.map_err(fail)?;
        w.flush().map_err(fail)?;
        drop(w);
        self.folder
            .write(METRICS_FILE, json)
            .map_err(output_error)?;
        self.folder.commit().map_err(output_error)?;
        Ok(())
    }
}
