//! A single output file, written beside its target and renamed over it when complete.

use super::leftover::{self, stale};
use super::{Error, Note, Policy};
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A kind of single-file output: its name in messages, and how qov recognises a file it wrote before
/// (from its first bytes, at most 64 KiB).
#[derive(Debug, Clone, Copy)]
pub struct FileKind {
    /// What the file is, with its article ("a sweep CSV").
    pub what: &'static str,
    /// Whether an existing file's first bytes are this kind's, as qov writes it.
    pub recognise: fn(&[u8]) -> bool,
    /// A file name to suggest when the target is a folder ("sweep.csv").
    pub example: &'static str,
}

/// An output file being written: bytes go to a temporary file beside the target, which
/// [`FileOutput::commit`] renames over it; dropped uncommitted, the temporary file is removed.
#[derive(Debug)]
pub struct FileOutput {
    /// The path as given.
    shown: PathBuf,
    /// The path written (symbolic links followed).
    target: PathBuf,
    temp: PathBuf,
    file: Option<io::BufWriter<fs::File>>,
    /// The existing file's permissions, kept.
    permissions: Option<fs::Permissions>,
    notes: Vec<Note>,
}

impl FileOutput {
    /// Checks `path` against `policy` and `kind`, removes stale temporary files beside it and opens the
    /// temporary file, all before any work is done.
    pub fn open(path: &Path, kind: &FileKind, policy: &Policy) -> Result<FileOutput, Error> {
        let target = super::follow_links(path)?;
        let Some(name) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
            return Err(Error::NoName {
                path: path.to_path_buf(),
            });
        };
        let existing = fs::metadata(&target).ok();
        if let Some(m) = &existing {
            if m.is_dir() {
                return Err(Error::IsFolder {
                    path: path.to_path_buf(),
                    example: path.join(kind.example),
                });
            }
            if !m.is_file() {
                return Err(Error::NotRegular {
                    path: path.to_path_buf(),
                });
            }
            if let Some(input) = policy.inputs.iter().find(|i| super::same_file(&target, i)) {
                return Err(Error::Input {
                    path: path.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        let parent = super::make_parent(path, &target)?;
        let notes = clean_temporaries(&parent);
        let permissions = match existing {
            Some(m) => {
                let head = super::head(&target).map_err(Error::io(path))?;
                if !policy.force && !head.is_empty() && !(kind.recognise)(&head) {
                    return Err(Error::NotOurs {
                        path: path.to_path_buf(),
                        what: kind.what,
                    });
                }
                Some(m.permissions())
            }
            None => None,
        };
        let pid = std::process::id();
        let mut attempt = 0;
        let (temp, file) = loop {
            let temp = parent.join(leftover::temp_name(&name, pid, attempt));
            match super::create_locked(&temp) {
                Ok(file) => break (temp, file),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => return Err(Error::io(path)(e)),
            }
        };
        Ok(FileOutput {
            shown: path.to_path_buf(),
            target,
            temp,
            file: Some(io::BufWriter::new(file)),
            permissions,
            notes,
        })
    }

    /// The path as given.
    pub fn path(&self) -> &Path {
        &self.shown
    }

    /// What opening did by itself (stale temporary files removed).
    pub fn take_notes(&mut self) -> Vec<Note> {
        std::mem::take(&mut self.notes)
    }

    /// Writes `bytes` and commits the file.
    pub fn write_all_and_commit(mut self, bytes: &[u8]) -> Result<(), Error> {
        self.write_all(bytes).map_err(Error::io(&self.shown))?;
        self.commit()
    }

    /// Flushes the file to disk and renames it over the target.
    pub fn commit(mut self) -> Result<(), Error> {
        let shown = self.shown.clone();
        let writer = self.file.take().expect("an output file is committed once");
        let file = writer
            .into_inner()
            .map_err(|e| Error::io(&shown)(e.into_error()))?;
        if let Some(p) = self.permissions.take() {
            file.set_permissions(p).map_err(Error::io(&shown))?;
        }
        file.sync_all().map_err(Error::io(&shown))?;
        fs::rename(&self.temp, &self.target).map_err(Error::io(&shown))?;
        // Renamed: nothing left to remove; the lock goes with the file's closing.
        self.temp = PathBuf::new();
        drop(file);
        super::sync_folder(&super::parent_of(&self.target));
        Ok(())
    }
}

impl Write for FileOutput {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file
            .as_mut()
            .expect("an output file is written before its commit")
            .write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file
            .as_mut()
            .expect("an output file is written before its commit")
            .write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for FileOutput {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Removes the temporary files in `folder` left by runs that are gone.
pub(super) fn clean_temporaries(folder: &Path) -> Vec<Note> {
    let mut notes = Vec::new();
    let Ok(entries) = fs::read_dir(folder) else {
        return notes;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = leftover::temp_file(&name) else {
            continue;
        };
        let path = entry.path();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && stale(pid, Some(&path)) && fs::remove_file(&path).is_ok() {
            notes.push(Note(format!(
                "removed `{}`, a temporary file left by an interrupted run",
                path.display()
            )));
        }
    }
    notes
}
