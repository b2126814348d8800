//! Kill -9 at seeded random instants during `report`, `sim --out`, `freq --out`, `sweep --out` and
//! `export --out`: the target is then the old output whole or the new one whole (compared with reference
//! outputs byte for byte), a file of the user's beside it is untouched, and the next run succeeds and
//! leaves nothing but its output.
//!
//! `QOV_FAULT_INSTANTS=N` sets the instants per command (default 8, and 2 for the report, whose every
//! run takes seconds in a debug build); `QOV_FAULT_SEED` the seed. A quarter of the instants are
//! uniform over a whole run, half fall in its writing phase (after the first output bytes appear beside
//! the target), a quarter at the swap itself.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The state of a target: `None` if absent, else its files (a single file is the one entry "").
type Snapshot = Option<BTreeMap<String, Vec<u8>>>;

fn snapshot(path: &Path) -> Snapshot {
    let meta = fs::metadata(path).ok()?;
    let mut files = BTreeMap::new();
    if meta.is_file() {
        files.insert(String::new(), fs::read(path).ok()?);
        return Some(files);
    }
    for entry in fs::read_dir(path).ok()? {
        let entry = entry.ok()?;
        let name = entry.file_name().to_string_lossy().into_owned();
        files.insert(name, fs::read(entry.path()).ok()?);
    }
    Some(files)
}

/// Writes a snapshot at `path` (replacing whatever is there).
fn restore(path: &Path, state: &Snapshot) {
    if path.is_dir() {
        fs::remove_dir_all(path).unwrap();
    } else if path.exists() {
        fs::remove_file(path).unwrap();
    }
    let Some(files) = state else { return };
    if let Some(bytes) = files.get("") {
        fs::write(path, bytes).unwrap();
        return;
    }
    fs::create_dir_all(path).unwrap();
    for (name, bytes) in files {
        fs::write(path.join(name), bytes).unwrap();
    }
}

/// SplitMix64: the seeded instants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn command(args: &[String], dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_qov"));
    // A fixed date on the report's page, so that two runs write the same bytes.
    c.args(args)
        .env("SOURCE_DATE_EPOCH", "1767225600")
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Runs to the end; panics on failure. Returns stderr.
fn run(args: &[String], dir: &Path) -> String {
    let o = command(args, dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "qov {args:?} failed:\n{err}");
    err
}

/// Whether output bytes of a run have appeared beside the target `name` in `dir` (a partial folder
/// with a file in it, or a non-empty temporary file).
fn writing(dir: &Path, name: &str) -> bool {
    let Ok(entries) = fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let entry = e.file_name().to_string_lossy().into_owned();
        if entry.starts_with(&format!(".{name}.partial-")) {
            fs::read_dir(e.path()).is_ok_and(|mut d| {
                d.any(|f| f.is_ok_and(|f| !f.file_name().to_string_lossy().starts_with('.')))
            })
        } else if entry.starts_with(&format!(".qov-{name}.")) && entry.ends_with(".tmp") {
            e.metadata().is_ok_and(|m| m.len() > 0)
        } else {
            false
        }
    })
}

/// Whether a run is at its swap: beside the target `name` in `dir`, a partial folder whose lock file
/// is gone (removed just before the swap), or a temporary file being written (renamed whole).
fn swapping(dir: &Path, name: &str) -> bool {
    let Ok(entries) = fs::read_dir(dir) else {
        return false;
    };
    entries.flatten().any(|e| {
        let entry = e.file_name().to_string_lossy().into_owned();
        if entry.starts_with(&format!(".{name}.partial-")) {
            !e.path().join(".qov-partial").exists()
        } else {
            entry.starts_with(&format!(".qov-{name}."))
                && entry.ends_with(".tmp")
                && e.metadata().is_ok_and(|m| m.len() > 0)
        }
    })
}

/// Where in a run an instant falls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Anywhere.
    Any,
    /// After the first output bytes appear.
    Writing,
    /// At the swap.
    Swap,
}

/// Runs `args` to the end, timing the whole run and its writing phase (seconds).
fn timed(args: &[String], dir: &Path, name: &str) -> (f64, f64) {
    let start = Instant::now();
    let mut child = command(args, dir).spawn().unwrap();
    let mut write_start = None;
    loop {
        if write_start.is_none() && writing(dir, name) {
            write_start = Some(Instant::now());
        }
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "qov {args:?} failed");
            break;
        }
        std::thread::sleep(Duration::from_micros(300));
    }
    let total = start.elapsed().as_secs_f64();
    let write = write_start.map_or(total * 0.1, |w| w.elapsed().as_secs_f64());
    (total, write.max(1e-3))
}

/// One command under test.
struct Case {
    label: &'static str,
    /// The target's name in the work folder.
    target: &'static str,
    /// Arguments writing the new output to the target.
    new: Vec<String>,
    /// Arguments writing an old output to the target (`None`: the old output is made from the new one
    /// by [`Case::age`]).
    old: Option<Vec<String>>,
    /// How many instants.
    instants: u64,
    /// Whether the next run after each instant runs to the end (else the next instant's run, which
    /// recovers first, follows, and one whole run ends the series: for the report, whose runs are long).
    next_run_each: bool,
}

fn words(s: &str) -> Vec<String> {
    s.split_whitespace().map(String::from).collect()
}

/// Counts of the outcomes.
#[derive(Default, Debug)]
struct Counts {
    tried: u64,
    old_whole: u64,
    new_whole: u64,
    other: u64,
    in_writing_phase: u64,
    at_swap: u64,
}

/// A previous report made from the new one: another index and a file the new one does not have, both
/// listed in the marker, so that the old and new states differ and the old is qov's.
fn aged_report(new: &Snapshot) -> Snapshot {
    let mut files = new.clone().unwrap();
    files.insert(
        "index.html".into(),
        b"<title>qov report: an older one</title>".to_vec(),
    );
    files.insert("only_in_the_old.csv".into(), b"x\n1\n".to_vec());
    let marker = files.get_mut(".qov-report").expect("the report's marker");
    marker.extend_from_slice(b"only_in_the_old.csv\n");
    Some(files)
}

/// The entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn inject(case: &Case, seed: u64) -> Counts {
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    let target = dir.join(case.target);
    // A file of the user's beside the target, which must survive everything.
    let keep = dir.join("keep.txt");
    fs::write(&keep, "the user's\n").unwrap();
    let (total, write) = timed(&case.new, dir, case.target);
    let new = snapshot(&target);
    assert!(
        new.is_some(),
        "{}: the reference run wrote nothing",
        case.label
    );
    let old = match &case.old {
        Some(args) => {
            restore(&target, &None);
            run(args, dir);
            snapshot(&target)
        }
        None => aged_report(&new),
    };
    assert_ne!(
        old, new,
        "{}: the old and new outputs must differ",
        case.label
    );
    let mut rng = Rng(seed);
    let mut counts = Counts::default();
    let mut killed_pids = Vec::new();
    for i in 0..case.instants {
        // Every third instant starts with no previous output.
        let before = if i % 3 == 2 { None } else { old.clone() };
        restore(&target, &before);
        // Instants 4k: uniform over a run; 4k+1 and 4k+2: in the writing phase; 4k+3: at the swap
        // (a partial folder whose lock is gone: only the swap is left), within a few milliseconds.
        let phase = match i % 4 {
            0 => Phase::Any,
            3 => Phase::Swap,
            _ => Phase::Writing,
        };
        let delay = Duration::from_secs_f64(match phase {
            Phase::Any => rng.unit() * total * 1.1,
            Phase::Writing => rng.unit() * write * 1.2,
            Phase::Swap => rng.unit() * 2e-3,
        });
        let mut child = command(&case.new, dir).spawn().unwrap();
        let pid = child.id();
        let targeted = phase != Phase::Any;
        if targeted {
            let limit = Instant::now() + Duration::from_secs_f64(total * 3.0 + 5.0);
            let reached = |dir: &Path| match phase {
                Phase::Swap => swapping(dir, case.target),
                _ => writing(dir, case.target),
            };
            while !reached(dir) && child.try_wait().unwrap().is_none() && Instant::now() < limit {
                std::thread::sleep(Duration::from_micros(100));
            }
        }
        std::thread::sleep(delay);
        let killed = child.try_wait().unwrap().is_none();
        let _ = child.kill();
        let _ = child.wait();
        if killed && targeted {
            counts.in_writing_phase += 1;
        }
        if killed && phase == Phase::Swap {
            counts.at_swap += 1;
        }
        let state = snapshot(&target);
        counts.tried += 1;
        if state == before {
            counts.old_whole += 1;
        } else if state == new {
            counts.new_whole += 1;
        } else {
            counts.other += 1;
            eprintln!(
                "{}: instant {i}: the target is neither the old nor the new output: {:?}",
                case.label,
                state
                    .as_ref()
                    .map(|s| s.keys().cloned().collect::<Vec<_>>())
            );
        }
        assert_eq!(fs::read_to_string(&keep).unwrap(), "the user's\n");
        killed_pids.push(pid);
        // Anything else beside the target is a leftover of one of the killed runs.
        for name in names(dir) {
            let known = name == case.target
                || name == "keep.txt"
                || killed_pids.iter().any(|p| name.contains(&p.to_string()));
            assert!(
                known,
                "{}: instant {i}: `{name}` beside the target",
                case.label
            );
        }
        if case.next_run_each || i + 1 == case.instants {
            // The next run succeeds and leaves only its output (and the user's file).
            run(&case.new, dir);
            assert_eq!(
                snapshot(&target),
                new,
                "{}: instant {i}: the next run",
                case.label
            );
            let mut expected = vec![case.target.to_string(), "keep.txt".to_string()];
            expected.sort();
            assert_eq!(
                names(dir),
                expected,
                "{}: instant {i}: leftovers",
                case.label
            );
        }
    }
    println!(
        "{}: {} instants tried ({} killed in the writing phase, {} of them at the swap): {} old whole, \
         {} new whole, {} other",
        case.label,
        counts.tried,
        counts.in_writing_phase,
        counts.at_swap,
        counts.old_whole,
        counts.new_whole,
        counts.other
    );
    counts
}

fn check(case: Case) {
    let seed = env_number("QOV_FAULT_SEED", 20);
    let counts = inject(&case, seed ^ case.label.len() as u64);
    assert_eq!(counts.other, 0, "{}: {counts:?}", case.label);
    assert_eq!(counts.tried, counts.old_whole + counts.new_whole);
}

fn instants() -> u64 {
    env_number("QOV_FAULT_INSTANTS", 8).max(1)
}

#[test]
fn a_killed_sim_leaves_the_old_or_the_new_folder_whole() {
    check(Case {
        label: "sim --out",
        target: "run",
        new: words("sim quarter-2dof --duration 0.8 --out run"),
        old: Some(words("sim quarter-2dof --duration 0.6 --out run")),
        instants: instants(),
        next_run_each: true,
    });
}

#[test]
fn a_killed_freq_leaves_the_old_or_the_new_folder_whole() {
    check(Case {
        label: "freq --out",
        target: "response",
        new: words("freq quarter-2dof --points 400 --out response"),
        old: Some(words("freq quarter-2dof --points 20 --out response")),
        instants: instants(),
        next_run_each: true,
    });
}

#[test]
fn a_killed_sweep_leaves_the_old_or_the_new_file_whole() {
    check(Case {
        label: "sweep --out",
        target: "study.csv",
        new: words("sweep quarter-2dof --vary ksp=15000:30000:24 --duration 0.8 --out study.csv"),
        old: Some(words(
            "sweep quarter-2dof --vary ksp=15000:30000:3 --duration 0.8 --out study.csv",
        )),
        instants: instants(),
        next_run_each: true,
    });
}

#[test]
fn a_killed_export_leaves_the_old_or_the_new_file_whole() {
    check(Case {
        label: "export --out",
        target: "model.m",
        new: words("export quarter-2dof --to octave --set ksp=25000 --out model.m"),
        old: Some(words("export quarter-2dof --to octave --out model.m")),
        instants: instants(),
        next_run_each: true,
    });
}

#[test]
fn a_killed_report_leaves_the_old_or_the_new_folder_whole() {
    check(Case {
        label: "report",
        target: "report",
        new: words("report quarter-2dof --out report"),
        old: None,
        instants: env_number("QOV_FAULT_INSTANTS", 2).max(1),
        next_run_each: false,
    });
}
