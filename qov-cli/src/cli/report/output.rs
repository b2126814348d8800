//! The report folder is built in a sibling temporary folder and moved into place at the end, so a failed
//! run leaves the previous report (or nothing), never a half-written one.

use std::fs;
use std::path::{Path, PathBuf};

/// A report being written: files go into `staging`, which replaces `target` on [`Staged::commit`].
pub struct Staged {
    target: PathBuf,
    staging: PathBuf,
}

impl Staged {
    /// Creates the staging folder beside `target`; fails early if the parent cannot be written.
    pub fn new(target: &Path) -> Result<Self, String> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if target.exists() && !target.is_dir() {
            return Err(format!(
                "`{}` exists and is not a folder; choose another --out",
                target.display()
            ));
        }
        fs::create_dir_all(&parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "report".into());
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = fs::remove_dir_all(&staging);
        fs::create_dir(&staging)
            .map_err(|e| format!("cannot write in `{}`: {e}", parent.display()))?;
        Ok(Staged {
            target: target.to_path_buf(),
            staging,
        })
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Writes one file into the staging folder.
    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) -> Result<(), String> {
        let path = self.staging.join(name);
        fs::write(&path, contents).map_err(|e| format!("cannot write `{}`: {e}", path.display()))
    }

    /// Replaces the target folder with the finished report.
    pub fn commit(self) -> Result<PathBuf, String> {
        let old = self.staging.with_extension("old");
        if self.target.exists() {
            fs::rename(&self.target, &old)
                .map_err(|e| format!("cannot replace `{}`: {e}", self.target.display()))?;
        }
        fs::rename(&self.staging, &self.target)
            .map_err(|e| format!("cannot move the report to `{}`: {e}", self.target.display()))?;
        let _ = fs::remove_dir_all(&old);
        Ok(self.target.clone())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // Reached with the staging folder still present only when the report failed part-way.
        let _ = fs::remove_dir_all(&self.staging);
    }
}
