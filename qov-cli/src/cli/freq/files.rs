//! The files `qov freq --out DIR` writes: the folder checked before any work, every file written whole
//! or none.

use crate::cli::error::CliError;
use std::io::Write as _;
use std::path::{Path, PathBuf};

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

/// Creates DIR if needed and checks that a file can be written there, before any work.
pub(super) fn prepare_out(dir: &Path) -> Result<(), CliError> {
    let shown = dir.display().to_string();
    let error = |source| CliError::Write {
        path: shown.clone(),
        source,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(error(std::io::Error::other(
            "it exists and is not a folder",
        )));
    }
    // The files are renamed into place: one that is a device, FIFO or socket would be replaced.
    for name in [CSV_FILE, JSON_FILE, RMS_CSV_FILE, RMS_JSON_FILE] {
        crate::cli::check_replaceable(&dir.join(name), "--out")?;
    }
    std::fs::create_dir_all(dir).map_err(error)?;
    let probe = dir.join(format!(".qov-freq-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(error)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes every file whole or none: each to a temporary file in DIR first, then all renamed into place.
pub(super) fn write_files(dir: &Path, files: &[(&str, String)]) -> Result<(), CliError> {
    let pid = std::process::id();
    let mut temporaries: Vec<(PathBuf, PathBuf)> = Vec::new();
    let clean = |temporaries: &[(PathBuf, PathBuf)]| {
        for (tmp, _) in temporaries {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (name, contents) in files {
        let tmp = dir.join(format!(".{name}.tmp-{pid}"));
        let target = dir.join(name);
        let written = std::fs::File::create(&tmp).and_then(|mut file| {
            file.write_all(contents.as_bytes())?;
            file.sync_all()
        });
        temporaries.push((tmp, target.clone()));
        if let Err(source) = written {
            clean(&temporaries);
            return Err(CliError::Write {
                path: target.display().to_string(),
                source,
            });
        }
    }
    for (i, (tmp, target)) in temporaries.iter().enumerate() {
        if let Err(source) = std::fs::rename(tmp, target) {
            clean(&temporaries[i..]);
            return Err(CliError::Write {
                path: target.display().to_string(),
                source,
            });
        }
    }
    Ok(())
}
