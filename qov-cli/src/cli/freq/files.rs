//! The files `qov freq --out DIR` writes: the folder checked before any work, built beside DIR and
//! swapped in whole.

use super::FreqArgs;
use crate::cli::args::{json_begins_with, output_error, print_notes, refuse_stdout};
use crate::cli::error::CliError;
use qov::core::output::{FolderKind, FolderOutput, Ownership};
use std::path::Path;

/// The response's CSV.
pub(super) const CSV_FILE: &str = "frequency_response.csv";
/// The response's JSON.
pub(super) const JSON_FILE: &str = "frequency_response.json";
/// The random-road RMS's CSV.
pub(super) const RMS_CSV_FILE: &str = "rms.csv";
/// The random-road RMS's JSON.
pub(super) const RMS_JSON_FILE: &str = "rms.json";

/// A CSV field, quoted when it holds a comma, a quote or a line break.
pub(super) fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Whether a file is one of `qov freq`'s CSVs.
fn is_csv(head: &[u8]) -> bool {
    head.starts_with(b"frequency_hz,") || head.starts_with(b"output,rms,unit\n")
}

/// Whether a file is `frequency_response.json`.
fn is_response_json(head: &[u8]) -> bool {
    json_begins_with(head, &["amplitude_m", "controller"])
}

/// Whether a file is `rms.json`.
fn is_rms_json(head: &[u8]) -> bool {
    json_begins_with(head, &["band_hz", "channels"])
}

/// The folder of `qov freq --out`: it holds only these files, which later runs replace (a run writes
/// two of them and keeps the other two).
const FREQ_FOLDER: FolderKind = FolderKind {
    what: "an output of `qov freq`",
    ownership: Ownership::Files(&[
        (CSV_FILE, is_csv),
        (JSON_FILE, is_response_json),
        (RMS_CSV_FILE, is_csv),
        (RMS_JSON_FILE, is_rms_json),
    ]),
};

/// Checks `--out`'s folder and creates its partial folder beside it, before any work.
pub(super) fn prepare_out(args: &FreqArgs) -> Result<Option<FolderOutput>, CliError> {
    let Some(dir) = args.out.as_deref() else {
        return Ok(None);
    };
    refuse_stdout(
        dir,
        "`qov freq --out` writes a folder (a CSV and a JSON)",
        Some("`--format csv` or `--format json` prints one of them on stdout"),
    )?;
    let inputs = [
        Some(Path::new(&args.model)),
        args.parameters.params.as_deref(),
    ];
    let policy = args.force.policy(inputs.into_iter().flatten());
    let mut folder = FolderOutput::open(dir, &FREQ_FOLDER, &policy).map_err(output_error)?;
    print_notes(folder.take_notes());
    Ok(Some(folder))
}

/// Writes the files, keeps the other files of an earlier run, and swaps the folder in whole.
pub(super) fn write_files(
    mut folder: FolderOutput,
    files: &[(&str, String)],
) -> Result<(), CliError> {
    for (name, contents) in files {
        folder.write(name, contents).map_err(output_error)?;
    }
    folder
        .carry_over(&[CSV_FILE, JSON_FILE, RMS_CSV_FILE, RMS_JSON_FILE])
        .map_err(output_error)?;
    folder.commit().map_err(output_error)?;
    Ok(())
}
