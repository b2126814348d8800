//! `qov report`'s `index.html`, read as text and rendered in a real browser.
//!
//! One report of the 2-DOF quarter model is built (the default's study, in under half its time; into `target/test-artefacts/report-browser/report`, kept
//! with the browser's screenshots and logs as artefacts) and shared by the tests. Without a browser: the
//! contents' anchors resolve, every link and image names a file in the folder, no Markdown is left, the
//! header names qov's version, the date and every parameter with its unit, the key numbers are the ones
//! `qov report` prints, and a peak at a band edge is marked. In headless Chromium at 1400 and 800 px
//! (`--dump-dom` of a copy of the page whose inline script writes what it measured into the DOM): no
//! horizontal scroll, every image loaded, no console errors, every anchor of the contents has its target;
//! a screenshot at each width is kept as `index-1400.png` and `index-800.png`.
//!
//! When Chromium is missing the browser tests say on stderr that they are skipped and why, and pass; with
//! `QOV_REQUIRE_TOOLS=1` in the environment (`.ci/run` sets it, after `.ci/install-tools`) they fail.

mod common;

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const INSTALL_HINT: &str =
    "run `.ci/install-tools` (it installs Debian's chromium package; CI runs it from .ci/run)";

/// The page's date: 2026-12-25 12:15 UTC.
const EPOCH: &str = "1798200900";

/// The built-in model the report is of.
const MODEL: &str = "quarter-2dof";

/// The report every test reads, and what `qov report` printed.
struct Built {
    out: PathBuf,
    stdout: String,
    index: String,
}

/// Where the artefacts go: `target/test-artefacts/report-browser`.
fn artefacts() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("CARGO_TARGET_TMPDIR is inside the target folder")
        .join("test-artefacts")
        .join("report-browser")
}

/// Builds the report once (the first test to ask waits for it; the others share it).
fn report() -> &'static Built {
    static BUILT: OnceLock<Built> = OnceLock::new();
    BUILT.get_or_init(|| {
        let dir = artefacts();
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("report");
        if out.exists() {
            std::fs::remove_dir_all(&out).unwrap();
        }
        let run = Command::new(env!("CARGO_BIN_EXE_qov"))
            .args(["report", MODEL, "--paper", "--out"])
            .arg(&out)
            .env("SOURCE_DATE_EPOCH", EPOCH)
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let index = std::fs::read_to_string(out.join("index.html")).unwrap();
        Built {
            out,
            stdout: String::from_utf8(run.stdout).unwrap(),
            index,
        }
    })
}

/// The values of attribute `name` (`href`, `src`, `id`) in the page, in order.
fn attributes(html: &str, name: &str) -> Vec<String> {
    let key = format!(" {name}=\"");
    let mut found = Vec::new();
    let mut rest = html;
    while let Some(at) = rest.find(&key) {
        let value = &rest[at + key.len()..];
        let end = value.find('"').expect("a closed attribute");
        found.push(value[..end].to_string());
        rest = &value[end..];
    }
    found
}

/// The text of a page or part of one: its markup removed (and a page's head), entities decoded.
fn text(html: &str) -> String {
    let body = &html[html.find("<body>").unwrap_or(0)..];
    let mut out = String::new();
    let mut in_tag = false;
    for c in body.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            _ if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&middot;", "·")
        .replace("&nbsp;", " ")
        .replace("&uarr;", "↑")
        .replace("&amp;", "&")
}

/// The labels of the summary `qov report` printed, in order.
fn summary_labels(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("  "))
        .map(|l| {
            let l = l.trim_start();
            l[..l.find("  ").expect("label and value")].to_string()
        })
        .collect()
}

#[test]
fn the_pages_anchors_links_and_images_resolve_in_the_folder() {
    let r = report();
    let html = &r.index;
    let ids = attributes(html, "id");
    let unique: BTreeSet<&String> = ids.iter().collect();
    assert_eq!(unique.len(), ids.len(), "duplicate ids: {ids:?}");
    let hrefs = attributes(html, "href");
    let anchors: Vec<&String> = hrefs.iter().filter(|h| h.starts_with('#')).collect();
    // The contents list every section, the key numbers, the parameters and the data files.
    assert!(anchors.len() >= 10, "{anchors:?}");
    for a in &anchors {
        assert!(
            unique.contains(&a[1..].to_string()),
            "no element with id {a}"
        );
    }
    let nav = &html[html.find("<nav").unwrap()..html.find("</nav>").unwrap()];
    let sections = html.matches("<section id=\"").count();
    assert_eq!(attributes(nav, "href").len(), sections + 1, "{nav}");
    // Every other link and every image is a file of the folder, named relative to the page.
    let files: Vec<String> = hrefs
        .iter()
        .filter(|h| !h.starts_with('#'))
        .chain(&attributes(html, "src"))
        .cloned()
        .collect();
    let svgs = std::fs::read_dir(&r.out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".svg")
        })
        .count();
    // Each figure's SVG twice (the picture and its link), its PNG and its CSV.
    assert!(
        svgs > 0 && files.len() >= 4 * svgs,
        "{} links, {svgs} SVGs",
        files.len()
    );
    for f in &files {
        assert!(
            !f.contains(':') && !f.starts_with('/') && !f.contains(".."),
            "{f} is not a file beside the page"
        );
        assert!(
            r.out.join(f).is_file(),
            "{f} is linked but not in the folder"
        );
    }
    // Every CSV, SVG and PNG of the folder is linked from the page.
    for entry in std::fs::read_dir(&r.out).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if [".csv", ".svg", ".png"].iter().any(|e| name.ends_with(e)) {
            assert!(files.contains(&name), "{name} is not linked from the page");
        }
    }
    // Each figure and each table names its data as a link.
    let figures = html.matches("<figure ").count();
    let tables = html
        .matches("<div class=\"table-wrap\" id=\"table-")
        .count();
    assert!(
        figures == svgs && tables >= 1,
        "{figures} figures, {tables} tables, {svgs} SVGs"
    );
    assert_eq!(
        html.matches("data: <a href=\"").count(),
        figures + tables,
        "a figure or table whose data is not a link"
    );
    assert!(!text(html).contains("table data:"), "an unlinked data name");
    // One folder, nothing from a network: no scripts, no style sheets or fonts from elsewhere.
    for outside in [
        "<script", "<link", "<iframe", "@import", "url(", "http://", "https://",
    ] {
        assert!(!html.contains(outside), "the page holds `{outside}`");
    }
}

#[test]
fn the_page_has_no_markdown_and_its_header_names_version_date_and_parameters() {
    let r = report();
    let html = &r.index;
    let page_text = text(html);
    assert!(!html.contains('`'), "a backtick is left on the page");
    let b = qov::builtin(MODEL).unwrap();
    let model = qov::load(b.file, b.text).unwrap();
    let name = format!("<code>{}</code>", model.name);
    assert!(html.contains(&name), "no code span {name}");
    let header = &html[html.find("<header").unwrap()..html.find("</header>").unwrap()];
    let version = format!("qov {}", env!("CARGO_PKG_VERSION"));
    let title = format!("<h1>qov report: {}</h1>", model.name);
    let command = format!("<code>qov report {MODEL} --paper</code>");
    for part in [
        title.as_str(),
        version.as_str(),
        "2026-12-25 12:15 UTC",
        command.as_str(),
        "skyhook 5000 Ns/m",
    ] {
        assert!(header.contains(part), "the header lacks {part}:\n{header}");
    }
    assert!(!model.parameters.is_empty());
    for p in &model.parameters {
        let line = format!(
            "<code>{}</code> = <span class=\"num\">{}</span>&nbsp;{}",
            p.name, p.value, p.unit_text
        );
        assert!(header.contains(&line), "the header lacks {line}");
    }
    // The style keeps every image inside its box and the box inside the window.
    for rule in ["img { max-width: 100%; height: auto; }", "display: grid"] {
        assert!(html.contains(rule), "the style lacks {rule}");
    }
    let count = format!("Parameters ({})", model.parameters.len());
    assert!(page_text.contains(&count), "no {count}: {page_text}");
}

#[test]
fn the_key_numbers_are_the_printed_summary_in_its_order_with_the_band_edge_marked() {
    let r = report();
    let html = &r.index;
    let labels = summary_labels(&r.stdout);
    assert!(labels.len() >= 10, "{}", r.stdout);
    let start = html.find("<section id=\"key-numbers\">").unwrap();
    let key_numbers = &html[start..start + html[start..].find("</section>").unwrap()];
    let key_text = text(key_numbers);
    let mut at = 0;
    for label in &labels {
        let found = key_text[at..]
            .find(label.as_str())
            .unwrap_or_else(|| panic!("the key numbers lack `{label}` after position {at}"));
        at += found + label.len();
    }
    // Each links to its section, and the sections on the page come in the study's order.
    let rows = key_numbers.matches("<tr><td>").count();
    assert_eq!(rows, labels.len());
    assert_eq!(
        key_numbers
            .matches("<td class=\"text\"><a href=\"#")
            .count(),
        rows
    );
    let titles: Vec<&str> = html
        .split("<section id=\"")
        .skip(1)
        .map(|s| {
            let h2 = &s[s.find("<h2>").unwrap() + 4..];
            &h2[..h2.find("</h2>").unwrap()]
        })
        .collect();
    assert_eq!(titles.first(), Some(&"Key numbers"));
    assert_eq!(titles.last(), Some(&"Data files"));
    for (title, next) in [
        ("Road bump", "Skyhook gain study"),
        ("Skyhook gain study", "The paper&#39;s criteria"),
        ("The paper&#39;s criteria", "Modes"),
        ("Modes", "Ride comfort"),
    ] {
        let i = titles.iter().position(|t| t.starts_with(title)).unwrap();
        let j = titles.iter().position(|t| t.starts_with(next)).unwrap();
        assert!(i < j, "{title} comes after {next}: {titles:?}");
    }
    // The skyhook ride-comfort peak is the sweep's first frequency (read here from the sweep's CSV):
    // marked on stdout, on the page and in the criteria's CSV; the passive one (inside the band) is not.
    let sweep = std::fs::read_to_string(r.out.join("transmissibility_zsp_sweep.csv")).unwrap();
    let points: Vec<(f64, f64)> = sweep
        .lines()
        .skip(1)
        .map(|l| {
            let (f, g) = l.split_once(',').unwrap();
            (f.parse().unwrap(), g.parse().unwrap())
        })
        .filter(|&(f, _)| f <= 4.0)
        .collect();
    let peak =
        points.iter().copied().fold(
            (f64::NAN, f64::NEG_INFINITY),
            |a, p| if p.1 > a.1 { p } else { a },
        );
    assert_eq!(
        peak.0, points[0].0,
        "the skyhook peak is inside the band: {sweep}"
    );
    let at_edge = format!("{:.3} at {:.2} Hz (band edge)", peak.1, peak.0);
    let ride = r
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("ride comfort"))
        .unwrap();
    assert!(
        ride.contains(&format!("skyhook {at_edge}")) && ride.matches("band edge").count() == 1,
        "{ride}: no skyhook {at_edge}"
    );
    let criteria = &html[html.find("id=\"table-criteria\"").unwrap()..];
    let criteria = &criteria[..criteria.find("</table>").unwrap()];
    let ride_row = criteria
        .split("<tr>")
        .find(|row| row.contains("ride comfort"))
        .unwrap();
    assert_eq!(
        ride_row.matches("<span class=\"edge\"").count(),
        1,
        "{ride_row}"
    );
    let csv = std::fs::read_to_string(r.out.join("criteria.csv")).unwrap();
    assert!(csv.contains(&at_edge), "{csv}");
    // The verdicts are coloured and say so in words.
    assert!(criteria.contains("<td class=\"verdict pass\">pass</td>"));
    assert!(criteria.contains("<td class=\"verdict fail\">fail</td>"));
    let peaks = std::fs::read_to_string(r.out.join("transmissibility_peaks.csv")).unwrap();
    let zsp = peaks.lines().find(|l| l.starts_with("zsp,")).unwrap();
    assert!(zsp.ends_with(",skyhook"), "{zsp}");
    assert!(peaks.lines().next().unwrap().ends_with(",at band edge"));
}

#[test]
fn a_malformed_source_date_epoch_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = Command::new(env!("CARGO_BIN_EXE_qov"))
        .args(["report", "--out"])
        .arg(&out)
        .env("SOURCE_DATE_EPOCH", "yesterday")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.starts_with("error: SOURCE_DATE_EPOCH must be a whole number of seconds")
            && err.contains("`yesterday`")
            && !err.contains("panicked"),
        "{err}"
    );
    assert!(!out.exists());
}

// ---- the browser ------------------------------------------------------------------------------------

/// The Chromium to run (`QOV_CHROMIUM`, else `chromium` or `chromium-browser` on PATH), or why there is
/// none.
fn chromium() -> Result<String, String> {
    let candidates: Vec<String> = match std::env::var("QOV_CHROMIUM") {
        Ok(path) if !path.is_empty() => vec![path],
        _ => vec!["chromium".into(), "chromium-browser".into()],
    };
    let mut problems = Vec::new();
    for program in &candidates {
        match common::tool_problem(program, &["--version"], "Chromium") {
            None => return Ok(program.clone()),
            Some(why) => problems.push(why),
        }
    }
    Err(problems.join("; "))
}

/// The Chromium to run, or None when there is none and the test named `test` is skipped (it fails
/// instead with `QOV_REQUIRE_TOOLS=1`).
fn chromium_for(test: &str) -> Option<String> {
    match chromium() {
        Ok(program) => Some(program),
        Err(why) => {
            common::skip_or_fail(test, &why, INSTALL_HINT, common::tools_required());
            None
        }
    }
}

/// A `file://` URL of an existing path, every byte outside `A-Z a-z 0-9 - . _ ~ /` percent-encoded.
fn file_url(path: &Path) -> String {
    let path = path.canonicalize().unwrap();
    let mut url = String::from("file://");
    for b in path.to_str().expect("a UTF-8 path").bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            url.push(char::from(b));
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    url
}

/// How long one Chromium run may take before the test fails.
const CHROMIUM_LIMIT: Duration = Duration::from_secs(120);

/// Runs Chromium headless (with a fresh profile and no network of its own) at `width` by 900 px on
/// `url`, dumping the DOM after `load` and taking a screenshot into `screenshot`; stdout and stderr are
/// kept as `name.stdout` and `name.stderr` in `logs`. Returns the DOM and the log.
fn headless(
    program: &str,
    logs: &Path,
    name: &str,
    width: u32,
    url: &str,
    screenshot: &Path,
) -> (String, String) {
    std::fs::create_dir_all(logs).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let (stdout_path, stderr_path) = (
        logs.join(format!("{name}.stdout")),
        logs.join(format!("{name}.stderr")),
    );
    let _ = std::fs::remove_file(screenshot);
    let args = [
        "--headless".to_string(),
        "--no-sandbox".into(),
        "--disable-gpu".into(),
        "--disable-quic".into(),
        "--no-first-run".into(),
        "--disable-background-networking".into(),
        "--disable-component-update".into(),
        "--disable-sync".into(),
        "--enable-logging=stderr".into(),
        "--v=0".into(),
        format!("--user-data-dir={}", profile.path().display()),
        format!("--window-size={width},900"),
        "--virtual-time-budget=5000".into(),
        "--dump-dom".into(),
        format!("--screenshot={}", screenshot.display()),
        url.to_string(),
    ];
    let mut child = Command::new(program)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_path).unwrap())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("`{program}` does not start: {e}"));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > CHROMIUM_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("Chromium ran for over {CHROMIUM_LIMIT:?}: {args:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let stdout = std::fs::read_to_string(&stdout_path).unwrap_or_default();
    let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    assert!(
        status.success(),
        "Chromium failed ({status}): {args:?}\n{stderr}"
    );
    let png = std::fs::read(screenshot).unwrap_or_else(|e| panic!("{}: {e}", screenshot.display()));
    assert!(
        png.starts_with(b"\x89PNG"),
        "{} is not a PNG",
        screenshot.display()
    );
    (stdout, stderr)
}

/// The checks the page runs on itself after `load`, written as JSON into `<pre id="qov-check">`; put
/// first in `<head>`, so that it sees every image's load error.
const CHECK_SCRIPT: &str = include_str!("report_browser/check.js");

/// A copy of the page that checks itself: [`CHECK_SCRIPT`] first in its head, and a `<base>` so that
/// the copy, outside the report folder, loads the folder's files.
fn checking_copy(index: &str, folder: &Path) -> String {
    let base = format!("<base href=\"{}/\">\n", file_url(folder));
    let at = index.find("<head>").expect("a head") + "<head>".len();
    format!(
        "{}\n{base}<script>\n{CHECK_SCRIPT}</script>\n{}",
        &index[..at],
        &index[at..]
    )
}

/// The JSON the checking copy wrote into the DOM Chromium dumped.
fn check_result(dom: &str) -> Value {
    // The last one: the script's own comment names the element too.
    let start = dom
        .rfind("<pre id=\"qov-check\"")
        .unwrap_or_else(|| panic!("the page's check did not run (no load event?):\n{dom}"));
    let body = &dom[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</pre>").unwrap()];
    let json = body
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&");
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
}

/// What the page wrote to the console, as Chromium logs it. Chromium logs every level as `CONSOLE`
/// (a `console.error` too); a report page has no script of its own, so any line is a fault.
fn console_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught"))
        .collect()
}

/// What is wrong with the page at `width` px, from its check: sideways scroll, an image not loaded or
/// outside the window, an anchor without its target, an error. Empty when nothing is.
fn faults(check: &Value, width: u32) -> Vec<String> {
    let number = |key: &str| check[key].as_f64().unwrap_or(f64::NAN);
    let width = f64::from(width);
    let mut found = Vec::new();
    if number("innerWidth") != width {
        found.push(format!(
            "the window is {} px wide, not {width}",
            check["innerWidth"]
        ));
    }
    // Nothing is wider than the window, nor than the part of it beside a vertical scroll bar.
    let widest = number("scrollWidth").max(number("bodyScrollWidth"));
    // A number missing from the check (NaN) fits nowhere.
    let fits = widest <= number("clientWidth") && widest <= width;
    if !fits {
        found.push(format!(
            "the page scrolls sideways: {widest} px of content in {} px ({})",
            number("clientWidth"),
            check["wide"]
        ));
    }
    for image in check["images"].as_array().into_iter().flatten() {
        let side = |key: &str| image[key].as_f64().unwrap_or(f64::NAN);
        let loaded = image["complete"] == true && side("naturalWidth") > 0.0;
        let inside = side("left") >= 0.0 && side("right") <= number("clientWidth");
        if !loaded {
            found.push(format!("an image did not load: {image}"));
        } else if !inside {
            found.push(format!("an image is outside the window: {image}"));
        }
    }
    for id in check["missingAnchors"].as_array().into_iter().flatten() {
        found.push(format!(
            "no element has the id of the link #{}",
            id.as_str().unwrap_or("?")
        ));
    }
    for error in check["errors"].as_array().into_iter().flatten() {
        found.push(format!("error: {}", error.as_str().unwrap_or("?")));
    }
    found
}

#[test]
fn the_page_renders_in_chromium_at_1400_and_800_px_without_sideways_scroll() {
    let Some(program) =
        chromium_for("the_page_renders_in_chromium_at_1400_and_800_px_without_sideways_scroll")
    else {
        return;
    };
    let r = report();
    let dir = artefacts();
    let copy = dir.join("index-check.html");
    std::fs::write(&copy, checking_copy(&r.index, &r.out)).unwrap();
    let url = file_url(&copy);
    let images = r.index.matches("<img ").count();
    let nav = &r.index[r.index.find("<nav").unwrap()..r.index.find("</nav>").unwrap()];
    let contents = attributes(nav, "href").len();
    assert!(contents >= 8, "{nav}");
    for width in [1400, 800] {
        let started = Instant::now();
        let (dom, stderr) = headless(
            &program,
            &dir,
            &format!("chromium-{width}"),
            width,
            &url,
            &dir.join(format!("index-{width}.png")),
        );
        let check = check_result(&dom);
        let found = faults(&check, width);
        assert!(
            found.is_empty(),
            "at {width} px:\n{}\n{check}",
            found.join("\n")
        );
        // Every image of the page was seen, every link of the contents among the anchors checked.
        assert_eq!(
            check["images"].as_array().map(Vec::len),
            Some(images),
            "{check}"
        );
        assert_eq!(check["contents"].as_f64(), Some(contents as f64), "{check}");
        assert!(
            check["anchors"].as_f64() >= Some(contents as f64),
            "{check}"
        );
        assert_eq!(
            check["sections"].as_f64(),
            Some(r.index.matches("<section id=\"").count() as f64),
            "{check}"
        );
        let logged = console_lines(&stderr);
        assert!(
            logged.is_empty(),
            "at {width} px the console says:\n{}",
            logged.join("\n")
        );
        eprintln!(
            "chromium at {width} px: {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
}

#[test]
fn the_browser_check_finds_a_wide_element_a_missing_image_and_anchor_and_an_error() {
    // A page that scrolls sideways, misses an image and an anchor target, and logs an error: each is a
    // fault, so the test above can fail. Its screenshot is kept beside the report's.
    let Some(program) = chromium_for(
        "the_browser_check_finds_a_wide_element_a_missing_image_and_anchor_and_an_error",
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("dot.svg"),
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\"/>",
    )
    .unwrap();
    let page = |wide: &str, image: &str, anchor: &str, script: &str| {
        format!(
            "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"></head><body>\
             <nav><a href=\"#here\">here</a></nav><p id=\"here\" style=\"width: {wide}\">text</p>\
             <img src=\"{image}\" alt=\"x\"><a href=\"#{anchor}\">x</a><script>{script}</script></body></html>\n"
        )
    };
    let good = page("100px", "dot.svg", "here", "");
    let bad = page(
        "3000px",
        "missing.svg",
        "nowhere",
        "console.error('broken')",
    );
    let logs = artefacts();
    let mut checks = Vec::new();
    for (name, html) in [("good", good), ("bad", bad)] {
        let copy = dir.path().join(format!("{name}.html"));
        std::fs::write(&copy, checking_copy(&html, dir.path())).unwrap();
        let (dom, stderr) = headless(
            &program,
            &logs,
            &format!("chromium-{name}-page"),
            800,
            &file_url(&copy),
            &logs.join(format!("{name}-page-800.png")),
        );
        checks.push((check_result(&dom), console_lines(&stderr).len()));
    }
    let (good, good_console) = &checks[0];
    assert_eq!(faults(good, 800), Vec::<String>::new(), "{good}");
    assert_eq!(*good_console, 0);
    assert_eq!(good["contents"], 1, "{good}");
    let (bad, bad_console) = &checks[1];
    let found = faults(bad, 800).join("\n");
    for fault in [
        "the page scrolls sideways",
        "an image did not load",
        "no element has the id of the link #nowhere",
        "error: failed to load missing.svg",
        "error: console.error: broken",
    ] {
        assert!(
            found.contains(fault),
            "the check missed `{fault}`:\n{found}\n{bad}"
        );
    }
    assert!(bad["wide"].to_string().contains("p."), "{bad}");
    assert!(
        *bad_console > 0,
        "Chromium's log shows no console line for the bad page"
    );
}

#[test]
fn a_missing_browser_skips_its_test_unless_tools_are_required() {
    let missing = common::tool_problem("qov-test-no-such-browser", &["--version"], "Chromium")
        .expect("it is missing");
    let failed =
        std::panic::catch_unwind(|| common::skip_or_fail("a test", &missing, INSTALL_HINT, true));
    let message = failed.expect_err("a required tool that is missing fails the test");
    let message = message
        .downcast_ref::<String>()
        .expect("a formatted panic message");
    assert!(
        message.contains("Chromium is missing") && message.contains(".ci/install-tools"),
        "{message}"
    );
    assert!(!common::skip_or_fail(
        "a test",
        &missing,
        INSTALL_HINT,
        false
    ));
}
