use super::*;

/// A fresh folder under the system's temporary folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let p = std::env::temp_dir().join(format!("qov-output-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&p);
        fs::create_dir_all(&p).unwrap();
        Scratch(p)
    }
    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn magic(head: &[u8]) -> bool {
    head.starts_with(b"# qov test")
}

const KIND: FileKind = FileKind {
    what: "a test file",
    recognise: magic,
    example: "out.txt",
};

fn csv_ok(head: &[u8]) -> bool {
    head.starts_with(b"time,")
}

const FILES: FolderKind = FolderKind {
    what: "a test output",
    ownership: Ownership::Files(&[("a.csv", csv_ok), ("b.csv", csv_ok)]),
};

const MARKED: FolderKind = FolderKind {
    what: "part of a test report",
    ownership: Ownership::Marker(".qov-test"),
};

fn write_file(path: &Path, text: &str, policy: &Policy) -> Result<Vec<Note>, Error> {
    let mut out = FileOutput::open(path, &KIND, policy)?;
    let notes = out.take_notes();
    out.write_all_and_commit(text.as_bytes())?;
    Ok(notes)
}

/// A process id no process can have: above Linux's `PID_MAX_LIMIT` (2^22). Spawning a child to get a
/// finished one's id would fork while another test holds a lock, and the child would hold it too.
fn dead_pid() -> u32 {
    1 << 30
}

#[cfg(unix)]
fn mode(path: &Path) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    fs::metadata(path).unwrap().permissions().mode() & 0o777
}

#[test]
fn a_file_is_written_whole_and_replaces_only_its_own_kind() {
    let s = Scratch::new("file");
    let out = s.join("sub/out.txt");
    write_file(&out, "# qov test 1\n", &Policy::default()).unwrap();
    assert_eq!(fs::read_to_string(&out).unwrap(), "# qov test 1\n");
    write_file(&out, "# qov test 2\n", &Policy::default()).unwrap();
    assert_eq!(fs::read_to_string(&out).unwrap(), "# qov test 2\n");
    // A user's file is refused, named, and left alone; --force replaces it.
    let user = s.join("user.txt");
    fs::write(&user, "mine").unwrap();
    let e = write_file(&user, "# qov test\n", &Policy::default()).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("user.txt") && text.contains("--force"),
        "{text}"
    );
    assert_eq!(fs::read_to_string(&user).unwrap(), "mine");
    let force = Policy {
        force: true,
        ..Policy::default()
    };
    write_file(&user, "# qov test\n", &force).unwrap();
    assert_eq!(fs::read_to_string(&user).unwrap(), "# qov test\n");
    // An empty file holds nothing to lose.
    let empty = s.join("empty.txt");
    fs::write(&empty, "").unwrap();
    write_file(&empty, "# qov test\n", &Policy::default()).unwrap();
    // No temporary file is left.
    assert_eq!(s.names(), ["empty.txt", "sub", "user.txt"]);
}

#[cfg(unix)]
#[test]
fn permissions_come_from_the_umask_and_a_replaced_file_keeps_its_mode() {
    use std::os::unix::fs::PermissionsExt;
    let s = Scratch::new("mode");
    // The umask's permissions, as `File::create` gives them.
    let reference = s.join("reference");
    fs::File::create(&reference).unwrap();
    let out = s.join("out.txt");
    write_file(&out, "# qov test\n", &Policy::default()).unwrap();
    assert_eq!(mode(&out), mode(&reference));
    fs::set_permissions(&out, fs::Permissions::from_mode(0o640)).unwrap();
    write_file(&out, "# qov test again\n", &Policy::default()).unwrap();
    assert_eq!(mode(&out), 0o640);
    // A folder's mode too.
    let dir = s.join("dir");
    let mut f = FolderOutput::open(&dir, &FILES, &Policy::default()).unwrap();
    f.write("a.csv", "time,x\n").unwrap();
    f.commit().unwrap();
    assert_eq!(mode(&dir.join("a.csv")), mode(&reference));
    fs::set_permissions(&dir, fs::Permissions::from_mode(0o750)).unwrap();
    let mut f = FolderOutput::open(&dir, &FILES, &Policy::default()).unwrap();
    f.write("a.csv", "time,y\n").unwrap();
    f.commit().unwrap();
    assert_eq!(mode(&dir), 0o750);
}

#[cfg(unix)]
#[test]
fn a_symbolic_link_is_followed_and_stays_a_link() {
    let s = Scratch::new("link");
    let real = s.join("real.txt");
    fs::write(&real, "# qov test old\n").unwrap();
    let link = s.join("link.txt");
    std::os::unix::fs::symlink("real.txt", &link).unwrap();
    write_file(&link, "# qov test new\n", &Policy::default()).unwrap();
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read_to_string(&real).unwrap(), "# qov test new\n");
    // A folder behind a link: the folder is replaced, the link stays.
    let dir = s.join("real-dir");
    let mut f = FolderOutput::open(&dir, &FILES, &Policy::default()).unwrap();
    f.write("a.csv", "time,1\n").unwrap();
    f.commit().unwrap();
    let dir_link = s.join("dir-link");
    std::os::unix::fs::symlink("real-dir", &dir_link).unwrap();
    let mut f = FolderOutput::open(&dir_link, &FILES, &Policy::default()).unwrap();
    f.write("a.csv", "time,2\n").unwrap();
    f.commit().unwrap();
    assert!(
        fs::symlink_metadata(&dir_link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), "time,2\n");
}

#[test]
fn an_input_is_never_written_over() {
    let s = Scratch::new("input");
    let model = s.join("model.qov");
    fs::write(&model, "# qov test\n").unwrap();
    let policy = Policy {
        force: true,
        inputs: vec![model.clone()],
    };
    let e = write_file(&model, "# qov test\n", &policy).unwrap_err();
    assert!(matches!(e, Error::Input { .. }), "{e}");
    // Nor deleted with a folder.
    let e = FolderOutput::open(&s.0, &FILES, &policy).unwrap_err();
    assert!(
        matches!(e, Error::InputInside { .. } | Error::CurrentFolder { .. }),
        "{e}"
    );
    assert!(model.exists());
}

#[test]
fn stale_temporary_files_are_removed_and_live_ones_kept() {
    let s = Scratch::new("temps");
    let stale = s.join(&format!(".qov-out.txt.{}.tmp", dead_pid()));
    fs::write(&stale, "half").unwrap();
    let legacy = s.join(".qov-sweep-Xy12.tmp");
    fs::write(&legacy, "half").unwrap();
    // One in use by another run: its lock is held.
    let live = s.join(".qov-other.csv.1.tmp");
    let held = create_locked(&live).unwrap();
    let notes = write_file(&s.join("out.txt"), "# qov test\n", &Policy::default()).unwrap();
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(notes.iter().all(|n| n.0.contains("interrupted")));
    assert!(!stale.exists() && !legacy.exists());
    assert!(live.exists());
    drop(held);
}

#[test]
fn a_folder_is_replaced_whole_only_when_it_is_qovs() {
    let s = Scratch::new("folder");
    let dir = s.join("out");
    let policy = Policy::default();
    let mut f = FolderOutput::open(&dir, &MARKED, &policy).unwrap();
    f.write("one.csv", "1").unwrap();
    f.write("two.csv", "2").unwrap();
    f.commit().unwrap();
    // A second report replaces the first whole: a file the first had and the second has not is gone.
    let mut f = FolderOutput::open(&dir, &MARKED, &policy).unwrap();
    f.write("one.csv", "1b").unwrap();
    f.commit().unwrap();
    assert_eq!(fs::read_to_string(dir.join("one.csv")).unwrap(), "1b");
    assert!(!dir.join("two.csv").exists());
    // A file of the user's inside it stops the next report, which names it.
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = FolderOutput::open(&dir, &MARKED, &policy).unwrap_err();
    assert!(e.to_string().contains("notes.txt"), "{e}");
    assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    // A folder without the marker that holds anything is the user's.
    let docs = s.join("docs");
    fs::create_dir(&docs).unwrap();
    fs::write(docs.join("thesis.tex"), "mine").unwrap();
    let e = FolderOutput::open(&docs, &MARKED, &policy).unwrap_err();
    assert!(e.to_string().contains("thesis.tex") && e.to_string().contains("--force"));
    // Dropped without a commit: the partial folder goes, the old folder stays.
    let mut f = FolderOutput::open(
        &dir,
        &MARKED,
        &Policy {
            force: true,
            ..Policy::default()
        },
    )
    .unwrap();
    f.write("one.csv", "never").unwrap();
    drop(f);
    assert_eq!(fs::read_to_string(dir.join("one.csv")).unwrap(), "1b");
    assert_eq!(s.names(), ["docs", "out"]);
    // Content-recognised files: another file, or one of the names holding the user's text, is refused.
    let pair = s.join("pair");
    fs::create_dir(&pair).unwrap();
    fs::write(pair.join("a.csv"), "not ours").unwrap();
    assert!(FolderOutput::open(&pair, &FILES, &policy).is_err());
    fs::write(pair.join("a.csv"), "time,1\n").unwrap();
    let mut f = FolderOutput::open(&pair, &FILES, &policy).unwrap();
    f.write("b.csv", "time,2\n").unwrap();
    f.carry_over(&["a.csv", "b.csv"]).unwrap();
    f.commit().unwrap();
    assert_eq!(fs::read_to_string(pair.join("a.csv")).unwrap(), "time,1\n");
    assert_eq!(fs::read_to_string(pair.join("b.csv")).unwrap(), "time,2\n");
}

#[test]
fn leftovers_of_an_interrupted_swap_are_restored_or_removed() {
    let s = Scratch::new("recover");
    let dir = s.join("report");
    let pid = dead_pid();
    // Killed between the two renames: the target is missing, the old one aside, the new one partial.
    let old = s.join(&format!(".report.old-{pid}"));
    fs::create_dir(&old).unwrap();
    fs::write(old.join("index.html"), "old").unwrap();
    let partial = s.join(&format!(".report.partial-{pid}"));
    fs::create_dir(&partial).unwrap();
    fs::write(partial.join("index.html"), "new").unwrap();
    let notes = recover(&dir).unwrap();
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert_eq!(fs::read_to_string(dir.join("index.html")).unwrap(), "old");
    assert_eq!(s.names(), ["report"]);
    // An earlier version's `.NAME.old` beside a present report: removed if it is a report.
    let legacy = s.join(".report.old");
    fs::create_dir(&legacy).unwrap();
    fs::write(legacy.join("index.html"), "<title>qov report: x</title>").unwrap();
    let notes = recover(&dir).unwrap();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].0.contains(".report.old"));
    assert_eq!(s.names(), ["report"]);
    // ... and left alone if it is not.
    fs::create_dir(&legacy).unwrap();
    fs::write(legacy.join("mine.txt"), "x").unwrap();
    assert!(recover(&dir).unwrap().is_empty());
    assert!(legacy.join("mine.txt").exists());
    // A partial folder in use (its lock held) is left alone.
    let live = s.join(&format!(".report.partial-{}", dead_pid()));
    fs::create_dir(&live).unwrap();
    let held = create_locked(&live.join(leftover::PARTIAL_LOCK)).unwrap();
    assert!(recover(&dir).unwrap().is_empty());
    assert!(live.exists());
    drop(held);
    assert_eq!(recover(&dir).unwrap().len(), 1);
    assert!(!live.exists());
}

#[test]
fn without_an_atomic_exchange_the_old_folder_is_renamed_aside_and_removed() {
    let s = Scratch::new("two-renames");
    let dir = s.join("out");
    folder::TWO_RENAMES.store(true, std::sync::atomic::Ordering::Relaxed);
    for text in ["time,1\n", "time,2\n"] {
        let mut f = FolderOutput::open(&dir, &FILES, &Policy::default()).unwrap();
        f.write("a.csv", text).unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), text);
    }
    folder::TWO_RENAMES.store(false, std::sync::atomic::Ordering::Relaxed);
    assert_eq!(s.names(), ["out"]);
}

#[test]
fn a_file_browsers_index_does_not_make_a_folder_foreign() {
    let s = Scratch::new("desktop");
    let policy = Policy::default();
    for (kind, name) in [(&MARKED, "marked"), (&FILES, "files")] {
        let dir = s.join(name);
        let mut f = FolderOutput::open(&dir, kind, &policy).unwrap();
        f.write("a.csv", "time,1\n").unwrap();
        f.commit().unwrap();
        fs::write(dir.join(".DS_Store"), "index").unwrap();
        let mut f = FolderOutput::open(&dir, kind, &policy).unwrap();
        assert!(
            f.take_notes().iter().any(|n| n.0.contains(".DS_Store")),
            "{name}"
        );
        f.write("a.csv", "time,2\n").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), "time,2\n");
        assert!(!dir.join(".DS_Store").exists());
    }
}
