//! An output folder, written whole beside its target and swapped in as one unit.

use super::leftover::{self, FolderLeftover, PARTIAL_LOCK, stale};
use super::{Error, Note, Policy};
use std::fs;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};

/// Files that file browsers write into any folder they show (Finder, Windows Explorer): replaced with
/// the previous output, never a reason to refuse it.
const DESKTOP_FILES: [&str; 3] = [".DS_Store", "Thumbs.db", "desktop.ini"];

/// A file of an output folder: its name, and whether an existing file's first bytes are qov's.
pub type OwnFile = (&'static str, fn(&[u8]) -> bool);

/// How qov knows a folder is its own previous output.
#[derive(Debug, Clone, Copy)]
pub enum Ownership {
    /// qov writes this marker file into the folder, listing the files it wrote (the report); a folder
    /// holding a file the marker does not list is not replaced.
    Marker(&'static str),
    /// The folder holds only these files, each recognised by its first bytes (`sim`, `freq`).
    Files(&'static [OwnFile]),
}

/// A kind of output folder: its name in messages and how qov recognises its previous output.
#[derive(Debug, Clone, Copy)]
pub struct FolderKind {
    /// What a file in it is, with its article ("part of a report").
    pub what: &'static str,
    /// How a previous output of this kind is recognised.
    pub ownership: Ownership,
}

/// An output folder being written: files go into `.NAME.partial-PID` beside the target, which
/// [`FolderOutput::commit`] swaps in whole; dropped uncommitted, the partial folder is removed.
#[derive(Debug)]
pub struct FolderOutput {
    /// The path as given.
    shown: PathBuf,
    /// The absolute folder replaced (symbolic links followed).
    target: PathBuf,
    partial: PathBuf,
    /// Held while writing: tells another run the partial folder is in use.
    lock: Option<fs::File>,
    kind: FolderKind,
    written: Vec<String>,
    permissions: Option<fs::Permissions>,
    notes: Vec<Note>,
    done: bool,
}

impl FolderOutput {
    /// Recovers or removes leftovers of interrupted runs beside `path`, checks the folder against
    /// `policy` and `kind`, and creates the partial folder, all before any work is done.
    pub fn open(path: &Path, kind: &FolderKind, policy: &Policy) -> Result<FolderOutput, Error> {
        let resolved = super::follow_links(path)?;
        let target = match fs::metadata(&resolved) {
            Ok(m) if m.is_dir() => fs::canonicalize(&resolved).map_err(Error::io(path))?,
            Ok(_) => {
                return Err(Error::NotFolder {
                    path: path.to_path_buf(),
                });
            }
            Err(_) => {
                let Some(name) = resolved.file_name() else {
                    return Err(Error::NoName {
                        path: path.to_path_buf(),
                    });
                };
                let parent = super::make_parent(path, &resolved)?;
                fs::canonicalize(&parent)
                    .map_err(Error::io(path))?
                    .join(name)
            }
        };
        let (Some(parent), Some(name)) = (target.parent(), target.file_name()) else {
            return Err(Error::NoName {
                path: path.to_path_buf(),
            });
        };
        let (parent, name) = (parent.to_path_buf(), name.to_string_lossy().into_owned());
        if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize)
            && cwd.starts_with(&target)
        {
            return Err(Error::CurrentFolder {
                path: path.to_path_buf(),
                example: path.join("out"),
            });
        }
        for input in &policy.inputs {
            if let Ok(i) = fs::canonicalize(input)
                && i.starts_with(&target)
            {
                return Err(Error::InputInside {
                    path: path.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        let mut notes = recover(&target)?;
        let permissions = match fs::metadata(&target) {
            Ok(m) if m.is_dir() => {
                notes.extend(check_owned(path, &target, kind, policy)?);
                Some(m.permissions())
            }
            Ok(_) => {
                return Err(Error::NotFolder {
                    path: path.to_path_buf(),
                });
            }
            Err(_) => None,
        };
        let partial = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if partial.exists() {
            // Left by an earlier process with our id (recover removes only other ids' leftovers).
            fs::remove_dir_all(&partial).map_err(Error::io(&partial))?;
        }
        fs::create_dir(&partial).map_err(Error::io(path))?;
        let lock = super::create_locked(&partial.join(PARTIAL_LOCK)).ok();
        Ok(FolderOutput {
            shown: path.to_path_buf(),
            target,
            partial,
            lock,
            kind: *kind,
            written: Vec::new(),
            permissions,
            notes,
            done: false,
        })
    }

    /// The folder to write into (the partial folder).
    pub fn dir(&self) -> &Path {
        &self.partial
    }

    /// The path as given.
    pub fn path(&self) -> &Path {
        &self.shown
    }

    /// What opening did by itself (leftovers removed or restored).
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Writes one file of the output.
    pub fn write(&mut self, name: &str, contents: impl AsRef<[u8]>) -> Result<(), Error> {
        let mut file = self.create(name)?;
        let path = self.shown.join(name);
        file.write_all(contents.as_ref())
            .map_err(Error::io(&path))?;
        Ok(())
    }

    /// Creates one file of the output, to be written by the caller.
    pub fn create(&mut self, name: &str) -> Result<fs::File, Error> {
        let file =
            fs::File::create(self.partial.join(name)).map_err(Error::io(&self.shown.join(name)))?;
        self.record(name);
        Ok(file)
    }

    /// Records a file the caller wrote into [`FolderOutput::dir`] itself.
    pub fn record(&mut self, name: &str) {
        if !self.written.iter().any(|w| w == name) {
            self.written.push(name.to_string());
        }
    }

    /// Keeps those of `names` that the previous output has and this one does not write (the two
    /// halves of `freq --out`, written by different runs).
    pub fn carry_over(&mut self, names: &[&str]) -> Result<(), Error> {
        for name in names {
            if self.written.iter().any(|w| w == name) {
                continue;
            }
            let old = self.target.join(name);
            if !fs::symlink_metadata(&old).is_ok_and(|m| m.is_file()) {
                continue;
            }
            let new = self.partial.join(name);
            if fs::hard_link(&old, &new).is_err() {
                fs::copy(&old, &new).map_err(Error::io(&self.shown.join(name)))?;
            }
            self.record(name);
        }
        Ok(())
    }

    /// Swaps the finished folder in for the target, whole.
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let shown = self.shown.clone();
        if let Ownership::Marker(marker) = self.kind.ownership {
            let mut listing = format!("qov output: {}\n", self.kind.what);
            for name in &self.written {
                listing.push_str(name);
                listing.push('\n');
            }
            let path = self.partial.join(marker);
            fs::write(&path, listing).map_err(Error::io(&shown.join(marker)))?;
        }
        for name in &self.written {
            if let Ok(f) = fs::File::open(self.partial.join(name)) {
                let _ = f.sync_all();
            }
        }
        drop(self.lock.take());
        let _ = fs::remove_file(self.partial.join(PARTIAL_LOCK));
        if let Some(p) = self.permissions.take() {
            fs::set_permissions(&self.partial, p).map_err(Error::io(&shown))?;
        }
        super::sync_folder(&self.partial);
        let parent = super::parent_of(&self.target);
        if fs::symlink_metadata(&self.target).is_ok() {
            if !two_renames() && exchange(&self.partial, &self.target).is_ok() {
                // The partial folder now holds the previous output.
                self.done = true;
                super::sync_folder(&parent);
                let _ = fs::remove_dir_all(&self.partial);
                return Ok(self.target.clone());
            }
            // No atomic exchange here: the old folder aside first; a run dying between the two renames
            // leaves it in `.NAME.old-PID`, which the next run restores.
            let name = self
                .target
                .file_name()
                .unwrap_or_default()
                .to_string_lossy();
            let old = parent.join(format!(".{name}.old-{}", std::process::id()));
            fs::rename(&self.target, &old).map_err(Error::io(&shown))?;
            if let Err(e) = fs::rename(&self.partial, &self.target) {
                let _ = fs::rename(&old, &self.target);
                return Err(Error::io(&shown)(e));
            }
            self.done = true;
            super::sync_folder(&parent);
            let _ = fs::remove_dir_all(&old);
        } else {
            fs::rename(&self.partial, &self.target).map_err(Error::io(&shown))?;
            self.done = true;
            super::sync_folder(&parent);
        }
        Ok(self.target.clone())
    }
}

impl Drop for FolderOutput {
    fn drop(&mut self) {
        if !self.done {
            drop(self.lock.take());
            let _ = fs::remove_dir_all(&self.partial);
        }
    }
}

/// Set to take the two-rename path of platforms without an atomic exchange even where one exists
/// (for the tests of that path).
pub(super) static TWO_RENAMES: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Whether to replace a folder by two renames even where an atomic exchange exists.
fn two_renames() -> bool {
    TWO_RENAMES.load(std::sync::atomic::Ordering::Relaxed)
}

/// Swaps two folders atomically (Linux's `renameat2` with `RENAME_EXCHANGE`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    rustix::fs::renameat_with(
        rustix::fs::CWD,
        a,
        rustix::fs::CWD,
        b,
        rustix::fs::RenameFlags::EXCHANGE,
    )
    .map_err(io::Error::from)
}

/// No atomic exchange on this platform: the caller renames in two steps.
#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

/// Finishes what interrupted runs left beside the output folder `target`: restores the previous
/// output renamed aside (if the target is missing), removes abandoned partial folders and old copies
/// whose process is gone; returns a note for each step.
pub fn recover(target: &Path) -> Result<Vec<Note>, Error> {
    let mut notes = Vec::new();
    let Some(name) = target.file_name() else {
        return Ok(notes);
    };
    let parent = super::parent_of(target);
    let name = name.to_string_lossy();
    let Ok(entries) = fs::read_dir(&parent) else {
        return Ok(notes);
    };
    let mut found: Vec<(PathBuf, FolderLeftover, Option<u32>)> = entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter_map(|e| {
            let entry = e.file_name().to_string_lossy().into_owned();
            leftover::folder_leftover(&entry, &name).map(|(k, pid)| (e.path(), k, pid))
        })
        .collect();
    // Old copies first, so that a missing target is restored before anything is removed.
    found.sort_by_key(|(p, k, _)| (*k == FolderLeftover::Partial, p.clone()));
    for (path, kind, pid) in found {
        let shown = path.display();
        match kind {
            FolderLeftover::Partial => {
                if stale(pid, Some(&path.join(PARTIAL_LOCK))) {
                    notes.push(Note(match fs::remove_dir_all(&path) {
                        Ok(()) => {
                            format!(
                                "removed `{shown}`, the unfinished output of an interrupted run"
                            )
                        }
                        Err(e) => format!(
                            "could not remove `{shown}`, the unfinished output of an interrupted \
                             run ({e}); remove it by hand"
                        ),
                    }));
                }
            }
            FolderLeftover::Old | FolderLeftover::LegacyOld => {
                if !stale(pid, None) || (kind == FolderLeftover::LegacyOld && !legacy_report(&path))
                {
                    continue;
                }
                if fs::symlink_metadata(target).is_err() {
                    fs::rename(&path, target).map_err(Error::io(target))?;
                    notes.push(Note(format!(
                        "restored `{}` from `{shown}`, where a run interrupted while replacing it had left it",
                        target.display()
                    )));
                } else {
                    notes.push(Note(match fs::remove_dir_all(&path) {
                        Ok(()) => {
                            format!(
                                "removed `{shown}`, a replaced output an interrupted run had left"
                            )
                        }
                        Err(e) => format!(
                            "could not remove `{shown}`, a replaced output an interrupted run had \
                             left ({e}); remove it by hand"
                        ),
                    }));
                }
            }
        }
    }
    Ok(notes)
}

/// Whether `dir` is a report an earlier version renamed aside (its `index.html` is qov's).
fn legacy_report(dir: &Path) -> bool {
    super::head(&dir.join("index.html"))
        .is_ok_and(|h| String::from_utf8_lossy(&h).contains("<title>qov report"))
}

/// Checks that the existing folder `target` is a previous output of `kind` (or `policy.force`);
/// temporary files of earlier runs in it are noted (they go with the old folder).
fn check_owned(
    shown: &Path,
    target: &Path,
    kind: &FolderKind,
    policy: &Policy,
) -> Result<Vec<Note>, Error> {
    let mut notes = Vec::new();
    let mut entries: Vec<(String, fs::FileType)> = fs::read_dir(target)
        .map_err(Error::io(shown))?
        .flatten()
        .filter_map(|e| {
            Some((
                e.file_name().to_string_lossy().into_owned(),
                e.file_type().ok()?,
            ))
        })
        .collect();
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    let listed: Option<Vec<String>> = match kind.ownership {
        Ownership::Marker(marker) => fs::read_to_string(target.join(marker))
            .ok()
            .filter(|t| t.starts_with("qov output: "))
            .map(|t| t.lines().skip(1).map(String::from).collect()),
        Ownership::Files(_) => None,
    };
    for (entry, file_type) in &entries {
        if file_type.is_file() && leftover::temp_file(entry).is_some() {
            notes.push(Note(format!(
                "removing `{}`, a temporary file left by an interrupted run, with the previous output",
                shown.join(entry).display()
            )));
            continue;
        }
        if file_type.is_file() && DESKTOP_FILES.contains(&entry.as_str()) {
            notes.push(Note(format!(
                "removing `{}`, a file browser's index, with the previous output",
                shown.join(entry).display()
            )));
            continue;
        }
        let foreign = || Error::ForeignEntry {
            path: shown.to_path_buf(),
            entry: shown.join(entry),
            what: kind.what,
        };
        match kind.ownership {
            Ownership::Marker(marker) => {
                let ours = entry == marker
                    || listed
                        .as_ref()
                        .is_some_and(|l| l.iter().any(|n| n == entry));
                if !ours && !policy.force {
                    return Err(foreign());
                }
            }
            Ownership::Files(files) => {
                let Some((_, recognise)) = files.iter().find(|(n, _)| n == entry) else {
                    if policy.force {
                        continue;
                    }
                    return Err(foreign());
                };
                if file_type.is_dir() {
                    return Err(foreign());
                }
                if !file_type.is_file() && !file_type.is_symlink() {
                    return Err(Error::NotRegular {
                        path: shown.join(entry),
                    });
                }
                let path = target.join(entry);
                let head = super::head(&path).map_err(Error::io(&shown.join(entry)))?;
                if !policy.force && !head.is_empty() && !recognise(&head) {
                    return Err(foreign());
                }
            }
        }
    }
    Ok(notes)
}
