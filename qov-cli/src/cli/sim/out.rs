//! The `--out DIR` files of `qov sim`, written whole or not at all.

use crate::cli::error::CliError;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The time series `--out DIR` writes.
const TIMESERIES_FILE: &str = "timeseries.csv";
/// The metrics `--out DIR` writes.
const METRICS_FILE: &str = "metrics.json";

/// The output folder's two files, opened as temporary files in it before the run (so that an unwritable
/// folder fails first) and renamed into place when complete.
pub(super) struct OutFiles {
    dir: PathBuf,
    csv: tempfile::NamedTempFile,
    json: tempfile::NamedTempFile,
}

impl OutFiles {
    pub(super) fn open(dir: &Path) -> Result<Self, CliError> {
        let fail = |source| CliError::Write {
            path: dir.display().to_string(),
            source,
        };
        // The files are renamed into place: one that is a device, FIFO or socket would be replaced.
        for name in [TIMESERIES_FILE, METRICS_FILE] {
            crate::cli::check_replaceable(&dir.join(name), "--out")?;
        }
        std::fs::create_dir_all(dir).map_err(fail)?;
        let temp = || {
            tempfile::Builder::new()
                .prefix(".qov-sim-")
                .suffix(".tmp")
                .tempfile_in(dir)
                .map_err(fail)
        };
        Ok(OutFiles {
            dir: dir.to_path_buf(),
            csv: temp()?,
            json: temp()?,
        })
    }

    pub(super) fn finish(
        mut self,
        csv: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
        json: &str,
    ) -> Result<(), CliError> {
        let (csv_path, json_path) = (self.dir.join(TIMESERIES_FILE), self.dir.join(METRICS_FILE));
        let fail = |path: &Path| {
            let path = path.display().to_string();
            move |source| CliError::Write { path, source }
        };
        {
            let mut w = std::io::BufWriter::new(self.csv.as_file_mut());
            csv(&mut w).map_err(fail(&csv_path))?;
            w.flush().map_err(fail(&csv_path))?;
        }
        self.json
            .as_file_mut()
            .write_all(json.as_bytes())
            .map_err(fail(&json_path))?;
        self.csv
            .persist(&csv_path)
            .map_err(|e| fail(&csv_path)(e.error))?;
        self.json
            .persist(&json_path)
            .map_err(|e| fail(&json_path)(e.error))?;
        Ok(())
    }
}
