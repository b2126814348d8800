//! Writing output files and folders without losing anything the user had: the one way every command
//! that writes files commits them.
//!
//! - A single file ([`FileOutput`]) is written to a temporary `.qov-NAME.PID.tmp` beside it and renamed
//!   over it when complete.
//! - A folder of files ([`FolderOutput`]: the report, `sim --out`, `freq --out`) is written into
//!   `.NAME.partial-PID` beside it and swapped in whole: on Linux by an atomic exchange of the two folders,
//!   elsewhere by renaming the old one to `.NAME.old-PID` first (restored by the next run if the process
//!   died between the two renames).
//! - A target that exists is replaced only if it is a previous output of the same kind (a file that
//!   starts as qov writes it, a folder holding only qov's files, or the report's marker file) or if
//!   [`Policy::force`] is set; an empty file or folder counts as replaceable (it holds nothing).
//! - Symbolic links at the target are followed (the file or folder they point to is replaced, the link
//!   stays); devices, FIFOs and sockets are refused; an input of the run is never written over.
//! - New files get the permissions the umask gives; a replaced file or folder keeps its mode.
//! - Leftovers of an interrupted run (temporary files, partial and old folders) whose process is gone are
//!   removed, or restored, by the next run that writes there; each such step is reported as a [`Note`].
//!
//! Messages name the command line's flags (`--out`, `--force`), as the library's other errors do.

mod file;
mod folder;
mod leftover;

pub use file::{FileKind, FileOutput};
pub use folder::{FolderKind, FolderOutput, OwnFile, Ownership, recover};

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Where an output goes: stdout (`-`) or a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Destination<'a> {
    /// Standard output.
    Stdout,
    /// A file or folder.
    Path(&'a Path),
}

impl<'a> Destination<'a> {
    /// `-` is stdout, anything else a path.
    pub fn of(path: &'a Path) -> Self {
        if path == Path::new("-") {
            Destination::Stdout
        } else {
            Destination::Path(path)
        }
    }
}

/// What the user allowed, and what must never be written over.
#[derive(Debug, Clone, Default)]
pub struct Policy {
    /// Replace the target even if it is not a previous output of the same kind (`--force`).
    pub force: bool,
    /// The run's input files (model, parameter file, shards): never written over or deleted.
    pub inputs: Vec<PathBuf>,
}

/// Something the output step did by itself that the user should hear of (a leftover removed or
/// restored).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note(pub String);

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Why an output could not be written; each message names the place and the fix.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file system refused.
    #[error("cannot write `{}`: {source}", path.display())]
    Io {
        /// The path written.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The target is a device, FIFO or socket.
    #[error(
        "--out `{}` is not a regular file (a device, FIFO or socket): qov writes a file beside it and \
         renames it into place, which would replace it; leave --out off to print to stdout, or give a file \
         path",
        path.display()
    )]
    NotRegular {
        /// The path.
        path: PathBuf,
    },
    /// A file was wanted and the target is a folder.
    #[error(
        "cannot write --out `{}`: it is a folder; give a file name, e.g. `{}`",
        path.display(),
        example.display()
    )]
    IsFolder {
        /// The path.
        path: PathBuf,
        /// A file name inside it that would do.
        example: PathBuf,
    },
    /// A folder was wanted and the target is something else.
    #[error(
        "cannot write `{}`: it exists and is not a folder; choose another --out",
        path.display()
    )]
    NotFolder {
        /// The path.
        path: PathBuf,
    },
    /// The folder the target goes into is a file.
    #[error(
        "cannot write `{}`: `{}` is a file, not a folder",
        path.display(),
        parent.display()
    )]
    ParentNotFolder {
        /// The target.
        path: PathBuf,
        /// Its parent, a file.
        parent: PathBuf,
    },
    /// The target names no file (`/`, `..`).
    #[error("--out `{}` names no file or folder qov can replace; give a path ending in a name", path.display())]
    NoName {
        /// The path.
        path: PathBuf,
    },
    /// The target is one of the run's inputs.
    #[error(
        "--out `{}` is the input file `{}`: writing it would destroy the input; choose another --out",
        path.display(),
        input.display()
    )]
    Input {
        /// The target.
        path: PathBuf,
        /// The input.
        input: PathBuf,
    },
    /// The target folder holds one of the run's inputs.
    #[error(
        "--out `{}` holds the input file `{}`: the output folder is replaced whole, which would delete \
         it; choose another --out",
        path.display(),
        input.display()
    )]
    InputInside {
        /// The target.
        path: PathBuf,
        /// The input.
        input: PathBuf,
    },
    /// The target folder holds the current folder.
    #[error(
        "--out `{}` is (or holds) the current folder: the output folder is replaced whole; give a folder \
         of its own, e.g. `{}`",
        path.display(),
        example.display()
    )]
    CurrentFolder {
        /// The target.
        path: PathBuf,
        /// A subfolder that would do.
        example: PathBuf,
    },
    /// The target file exists and qov did not write it.
    #[error(
        "`{}` exists and is not {what} qov wrote; qov does not overwrite it: choose another --out, or \
         pass --force to replace it",
        path.display()
    )]
    NotOurs {
        /// The file.
        path: PathBuf,
        /// What qov would have written (e.g. "a sweep CSV").
        what: &'static str,
    },
    /// The target folder holds a file qov did not write.
    #[error(
        "`{}` holds `{}`, which is not {what} qov wrote; qov replaces its output folder whole, so give \
         a folder of its own (a new or empty one), move `{}` out, or pass --force to replace the folder \
         and everything in it",
        path.display(),
        entry.display(),
        entry.display()
    )]
    ForeignEntry {
        /// The folder.
        path: PathBuf,
        /// The entry qov did not write.
        entry: PathBuf,
        /// What the folder is (e.g. "part of a report").
        what: &'static str,
    },
}

impl Error {
    /// An I/O error at `path`.
    fn io(path: &Path) -> impl FnOnce(io::Error) -> Error + '_ {
        move |source| Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The path a chain of symbolic links at `path` ends at (`path` itself if it is no link); the last
/// element need not exist.
fn follow_links(path: &Path) -> Result<PathBuf, Error> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&p).map_err(Error::io(path))?;
                p = if link.is_absolute() {
                    link
                } else {
                    p.parent().unwrap_or(Path::new("")).join(link)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::Io {
        path: path.to_path_buf(),
        source: io::Error::other("too many levels of symbolic links"),
    })
}

/// The folder `path` goes into (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Creates the folder `path` goes into, refusing a parent that is a file.
fn make_parent(shown: &Path, path: &Path) -> Result<PathBuf, Error> {
    let parent = parent_of(path);
    // The nearest existing ancestor must be a folder.
    let mut ancestor = parent.as_path();
    loop {
        match fs::metadata(ancestor) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => {
                return Err(Error::ParentNotFolder {
                    path: shown.to_path_buf(),
                    parent: ancestor.to_path_buf(),
                });
            }
            Err(_) => match ancestor.parent() {
                Some(a) if !a.as_os_str().is_empty() => ancestor = a,
                _ => break,
            },
        }
    }
    fs::create_dir_all(&parent).map_err(Error::io(shown))?;
    Ok(parent)
}

/// Whether `a` and `b` are the same file (both must exist).
fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::metadata(a), fs::metadata(b)) {
        #[cfg(unix)]
        (Ok(x), Ok(y)) => {
            use std::os::unix::fs::MetadataExt;
            x.dev() == y.dev() && x.ino() == y.ino()
        }
        #[cfg(not(unix))]
        (Ok(_), Ok(_)) => match (fs::canonicalize(a), fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        },
        _ => false,
    }
}

/// The first bytes of a file (up to 64 KiB), for recognising qov's own outputs.
fn head(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read as _;
    let mut buf = Vec::new();
    fs::File::open(path)?
        .take(64 * 1024)
        .read_to_end(&mut buf)?;
    Ok(buf)
}

/// Creates `path` as a new file (the umask's permissions) and locks it, so that another run sees it
/// is in use.
fn create_locked(path: &Path) -> io::Result<fs::File> {
    let file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    // A file system without locks still works: liveness then rests on the process id alone.
    let _ = file.try_lock();
    Ok(file)
}

/// Flushes a folder's entries to disk (best effort: not every platform can open a folder).
fn sync_folder(path: &Path) {
    if let Ok(f) = fs::File::open(path) {
        let _ = f.sync_all();
    }
}

#[cfg(test)]
mod tests;
