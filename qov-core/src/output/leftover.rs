//! Leftovers of interrupted runs: their names, and whether the run that made one is gone.

use std::fs;
use std::path::Path;

/// The lock file inside a partial folder, held while the folder is being written.
pub(super) const PARTIAL_LOCK: &str = ".qov-partial";

/// The temporary file of a single-file output `name` written by process `pid`.
pub(super) fn temp_name(name: &str, pid: u32, attempt: u32) -> String {
    if attempt == 0 {
        format!(".qov-{name}.{pid}.tmp")
    } else {
        format!(".qov-{name}.{pid}-{attempt}.tmp")
    }
}

/// Whether `entry` is a temporary file qov writes (`.qov-*.tmp`, and the `.NAME.tmp-PID` files of
/// earlier versions), and the process id in its name if it has one.
pub(super) fn temp_file(entry: &str) -> Option<Option<u32>> {
    if let Some(inner) = entry
        .strip_prefix(".qov-")
        .and_then(|s| s.strip_suffix(".tmp"))
    {
        let pid = inner
            .rsplit_once('.')
            .and_then(|(_, p)| p.split('-').next())
            .and_then(|p| p.parse().ok());
        return Some(pid);
    }
    // Earlier versions: `.frequency_response.csv.tmp-PID`.
    let (head, pid) = entry.rsplit_once(".tmp-")?;
    if head.starts_with('.') && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) {
        return Some(pid.parse().ok());
    }
    None
}

/// Whether process `pid` is running (on Linux, from `/proc`; elsewhere unknown, so `false`, and the
/// lock decides).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        // A leftover with our own id was left by an earlier process that had it.
        return false;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        false
    }
}

/// Whether the run that made a leftover is gone: its process is not running and `lock` (if any) is
/// not held.
pub(super) fn stale(pid: Option<u32>, lock: Option<&Path>) -> bool {
    if pid.is_some_and(alive) {
        return false;
    }
    match lock.map(fs::File::open) {
        Some(Ok(f)) => !matches!(f.try_lock(), Err(fs::TryLockError::WouldBlock)),
        _ => true,
    }
}

/// The process id in a `.NAME.partial-PID` or `.NAME.old-PID` name of target `name`, with the kind.
pub(super) fn folder_leftover(entry: &str, name: &str) -> Option<(FolderLeftover, Option<u32>)> {
    let rest = entry
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?;
    if rest == "old" {
        // Earlier versions renamed the old report to `.NAME.old`.
        return Some((FolderLeftover::LegacyOld, None));
    }
    let (kind, pid) = rest.split_once('-')?;
    let pid: u32 = pid.parse().ok()?;
    match kind {
        "partial" => Some((FolderLeftover::Partial, Some(pid))),
        "old" => Some((FolderLeftover::Old, Some(pid))),
        _ => None,
    }
}

/// The kinds of leftover beside an output folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum FolderLeftover {
    /// A new output being written (or abandoned).
    Partial,
    /// The previous output, renamed aside while the new one is moved in.
    Old,
    /// The previous report renamed aside by an earlier version (no process id).
    LegacyOld,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leftover_names_are_recognised() {
        assert_eq!(temp_file(".qov-out.csv.123.tmp"), Some(Some(123)));
        assert_eq!(temp_file(".qov-out.csv.123-2.tmp"), Some(Some(123)));
        assert_eq!(temp_file(".qov-sweep-Ab3x.tmp"), Some(None));
        assert_eq!(temp_file(".rms.json.tmp-77"), Some(Some(77)));
        assert_eq!(temp_file("notes.tmp"), None);
        assert_eq!(temp_file(".x.tmp-abc"), None);
        assert_eq!(
            folder_leftover(".report.partial-42", "report"),
            Some((FolderLeftover::Partial, Some(42)))
        );
        assert_eq!(
            folder_leftover(".report.old-42", "report"),
            Some((FolderLeftover::Old, Some(42)))
        );
        assert_eq!(
            folder_leftover(".report.old", "report"),
            Some((FolderLeftover::LegacyOld, None))
        );
        assert_eq!(folder_leftover(".report2.old-1", "report"), None);
        assert_eq!(folder_leftover(".report.partial-x", "report"), None);
    }

    #[test]
    fn a_held_lock_means_the_leftover_is_in_use() {
        let dir = std::env::temp_dir().join(format!("qov-leftover-{}", std::process::id()));
        let _ = fs::create_dir(&dir);
        let path = dir.join("lock");
        let _ = fs::remove_file(&path);
        let held = super::super::create_locked(&path).unwrap();
        assert!(!stale(None, Some(&path)));
        drop(held);
        assert!(stale(None, Some(&path)));
        // Our own id is never a live other process.
        assert!(stale(Some(std::process::id()), None));
        let _ = fs::remove_dir_all(&dir);
    }
}
