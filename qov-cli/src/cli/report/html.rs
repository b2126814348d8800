//! The report's `index.html`: one self-contained page (inline CSS, system fonts, no scripts, nothing
//! fetched from a network) that opens from the folder itself.
//!
//! A header with the model, its parameters with units, the controllers, qov's version and the date; a
//! table of contents; the key numbers `qov report` prints, each linked to its section; then the study's
//! sections in order, figures in a grid that fits any window, tables that scroll inside their own box,
//! every CSV linked; last, every data file of the folder.

use std::collections::BTreeSet;
use std::fmt::Write as _;

/// Escapes text for HTML, in element content and in quoted attribute values alike.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A file name as a relative URL: every byte outside `A-Z a-z 0-9 - . _ ~` percent-encoded, so that a
/// name is never read as a scheme, a query or a fragment.
pub fn href(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(char::from(b));
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// Text with Markdown-style code spans as HTML: each pair of backticks becomes `<code>`, everything is
/// escaped, and a word naming one of `files` becomes a link to it. An unpaired backtick stays as written.
pub fn inline(text: &str, files: &BTreeSet<String>) -> String {
    let parts: Vec<&str> = text.split('`').collect();
    // With an even number of backticks every span is closed; otherwise the last one is literal.
    let paired = parts.len() % 2 == 1;
    let mut out = String::with_capacity(text.len() + 16);
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        if i % 2 == 1 && (paired || !last) {
            let _ = write!(out, "<code>{}</code>", escape(part));
        } else {
            if i % 2 == 1 {
                out.push('`');
            }
            out.push_str(&linked(part, files));
        }
    }
    out
}

/// Escaped text in which each word naming one of `files` is a link to it.
fn linked(text: &str, files: &BTreeSet<String>) -> String {
    let word_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(word_char) {
        out.push_str(&escape(&rest[..start]));
        let word_len = rest[start..]
            .find(|c: char| !word_char(c))
            .unwrap_or(rest.len() - start);
        let word = &rest[start..start + word_len];
        // A sentence's full stop after a file name is not part of it.
        let name = word.trim_end_matches('.');
        if !name.is_empty() && files.contains(name) {
            let _ = write!(
                out,
                "<a href=\"{}\">{}</a>{}",
                href(name),
                escape(name),
                escape(&word[name.len()..])
            );
        } else {
            out.push_str(&escape(word));
        }
        rest = &rest[start + word_len..];
    }
    out.push_str(&escape(rest));
    out
}

/// An element id from a title: lower-case ASCII letters and digits, other runs as one `-`, at most about
/// 60 characters (cut at a `-`); `section` when nothing is left.
pub fn slug(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.is_empty() && !out.ends_with('-') {
            out.push('-');
        }
    }
    if out.len() > 60 {
        let cut = out[..60].rfind('-').unwrap_or(60);
        out.truncate(cut);
    }
    let out = out.trim_end_matches('-');
    if out.is_empty() {
        "section".into()
    } else {
        out.into()
    }
}

/// A moment as `YYYY-MM-DD HH:MM UTC`, from seconds since 1970-01-01 00:00 UTC.
pub fn utc_date(seconds: u64) -> String {
    let days = seconds / 86_400;
    let in_day = seconds % 86_400;
    // Howard Hinnant's civil_from_days, for days since the epoch.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        in_day / 3600,
        in_day % 3600 / 60
    )
}

/// The `width` and `height` of an SVG's root element, when both are whole numbers.
pub fn svg_size(svg: &str) -> Option<(u32, u32)> {
    let start = svg.find("<svg")?;
    let tag = &svg[start..start + svg[start..].find('>')?];
    let attribute = |name: &str| -> Option<u32> {
        let key = format!(" {name}=\"");
        let at = tag.find(&key)? + key.len();
        let end = tag[at..].find('"')?;
        tag[at..at + end].trim().parse().ok().filter(|v| *v > 0)
    };
    Some((attribute("width")?, attribute("height")?))
}

/// A parameter as the header shows it.
pub struct ParameterLine {
    /// Its symbol.
    pub name: String,
    /// Its value, formatted.
    pub value: String,
    /// Its unit.
    pub unit: String,
    /// What it is.
    pub description: Option<String>,
}

/// What the page's header says.
pub struct Header {
    /// The page's title.
    pub title: String,
    /// The model's name.
    pub model: String,
    /// What the model is and how it is controlled.
    pub intro: String,
    /// The controllers compared.
    pub controller: String,
    /// The model's parameters at the values used.
    pub parameters: Vec<ParameterLine>,
    /// qov's version.
    pub version: String,
    /// When the report was made (see [`utc_date`]).
    pub date: String,
    /// The command that made it.
    pub command: String,
}

/// One line of the key numbers: the section it comes from, its label and its value.
pub struct SummaryLine {
    /// The title of the section the number comes from.
    pub section: Option<String>,
    /// The label.
    pub label: String,
    /// The value.
    pub value: String,
}

/// One item of a section.
enum Item {
    Paragraph(String),
    Figure {
        stem: String,
        caption: String,
        csv: String,
        size: Option<(u32, u32)>,
    },
    Table {
        stem: String,
        header: Vec<String>,
        rows: Vec<Vec<String>>,
        csv: String,
    },
}

/// A section: its title and items.
struct Section {
    title: String,
    items: Vec<Item>,
}

/// Ids the page itself uses; a section's title never takes one of them.
const RESERVED_IDS: [&str; 4] = ["contents", "key-numbers", "parameters", "data-files"];

/// A page under construction: sections of paragraphs, figures and tables, and the files beside it.
#[derive(Default)]
pub struct Page {
    /// Items before the first heading.
    preamble: Vec<Item>,
    sections: Vec<Section>,
    files: BTreeSet<String>,
}

impl Page {
    fn current(&mut self) -> &mut Vec<Item> {
        match self.sections.last_mut() {
            Some(s) => &mut s.items,
            None => &mut self.preamble,
        }
    }

    /// Starts a section.
    pub fn heading(&mut self, text: &str) {
        self.sections.push(Section {
            title: text.to_string(),
            items: Vec::new(),
        });
    }

    /// A paragraph (code spans in backticks; file names of the folder become links).
    pub fn paragraph(&mut self, text: &str) {
        self.current().push(Item::Paragraph(text.to_string()));
    }

    /// Notes a data file written into the folder: listed at the end and linked wherever a text names it.
    pub fn file(&mut self, name: &str) {
        self.files.insert(name.to_string());
    }

    /// A figure (its SVG, linked to the SVG, PNG and CSV) with a caption; `size` is the SVG's own.
    pub fn figure(&mut self, stem: &str, caption: &str, csv: &str, size: Option<(u32, u32)>) {
        self.file(csv);
        self.current().push(Item::Figure {
            stem: stem.to_string(),
            caption: caption.to_string(),
            csv: csv.to_string(),
            size,
        });
    }

    /// A table with a header row, and a link to its CSV.
    pub fn table(&mut self, stem: &str, header: &[String], rows: &[Vec<String>], csv: &str) {
        self.file(csv);
        self.current().push(Item::Table {
            stem: stem.to_string(),
            header: header.to_vec(),
            rows: rows.to_vec(),
            csv: csv.to_string(),
        });
    }

    /// The ids of the sections, unique and none of [`RESERVED_IDS`].
    fn section_ids(&self) -> Vec<String> {
        let mut used: BTreeSet<String> = RESERVED_IDS.iter().map(|s| s.to_string()).collect();
        self.sections
            .iter()
            .map(|s| {
                let mut base = slug(&s.title);
                // Figure and table ids start with `figure-` and `table-`: a title never takes one.
                if base.starts_with("figure-") || base.starts_with("table-") {
                    base = format!("section-{base}");
                }
                let mut id = base.clone();
                let mut n = 2;
                while used.contains(&id) {
                    id = format!("{base}-{n}");
                    n += 1;
                }
                used.insert(id.clone());
                id
            })
            .collect()
    }

    /// The whole page.
    pub fn finish(&self, header: &Header, summary: &[SummaryLine]) -> String {
        let ids = self.section_ids();
        let mut out = String::new();
        let _ = write!(
            out,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta name=\"generator\" content=\"qov {v}\">\n<title>{t}</title>\n<style>\n{STYLE}</style>\n\
             </head>\n<body>\n<div class=\"page\">\n",
            v = escape(&header.version),
            t = escape(&header.title),
        );
        self.header(&mut out, header);
        self.contents(&mut out, &ids, summary, !header.parameters.is_empty());
        self.summary(&mut out, &ids, summary);
        for (section, id) in self.sections.iter().zip(&ids) {
            let _ = writeln!(
                out,
                "<section id=\"{id}\">\n<h2>{}</h2>",
                inline(&section.title, &self.files)
            );
            self.render_items(&mut out, &section.items);
            out.push_str(
                "<p class=\"back\"><a href=\"#contents\">&uarr; contents</a></p>\n</section>\n",
            );
        }
        self.data_files(&mut out);
        let _ = write!(
            out,
            "<footer>Made by qov {} on {}.</footer>\n</div>\n</body>\n</html>\n",
            escape(&header.version),
            escape(&header.date)
        );
        out
    }

    /// The title, what made the page and when, the model, the controllers and the parameters.
    fn header(&self, out: &mut String, h: &Header) {
        let _ = write!(
            out,
            "<header class=\"top\">\n<h1>{}</h1>\n<p class=\"meta\">qov {} &middot; {} &middot; made by {}</p>\n",
            escape(&h.title),
            escape(&h.version),
            escape(&h.date),
            inline(&format!("`{}`", h.command.replace('`', "'")), &self.files),
        );
        let _ = writeln!(out, "<p>{}</p>", inline(&h.intro, &self.files));
        self.render_items(out, &self.preamble);
        let _ = write!(
            out,
            "<dl class=\"facts\">\n<dt>model</dt><dd><code>{}</code></dd>\n<dt>controllers</dt><dd>{}</dd>\n\
             <dt>qov</dt><dd>{}</dd>\n<dt>made</dt><dd>{}</dd>\n</dl>\n",
            escape(&h.model),
            inline(&h.controller, &self.files),
            escape(&h.version),
            escape(&h.date),
        );
        if !h.parameters.is_empty() {
            let _ = writeln!(
                out,
                "<h2 id=\"parameters\">Parameters ({})</h2>\n<ul class=\"params\">",
                h.parameters.len()
            );
            for p in &h.parameters {
                let description = p
                    .description
                    .as_deref()
                    .map(|d| format!(" <span class=\"muted\">{}</span>", inline(d, &self.files)))
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "<li><code>{}</code> = <span class=\"num\">{}</span>&nbsp;{}{description}</li>",
                    escape(&p.name),
                    escape(&p.value),
                    escape(&p.unit),
                );
            }
            out.push_str("</ul>\n");
        }
        out.push_str("</header>\n");
    }

    /// The table of contents: the key numbers, every section with what it holds, the data files.
    fn contents(
        &self,
        out: &mut String,
        ids: &[String],
        summary: &[SummaryLine],
        has_parameters: bool,
    ) {
        out.push_str("<nav class=\"toc\" id=\"contents\">\n<h2>Contents</h2>\n<ol>\n");
        if has_parameters {
            out.push_str("<li><a href=\"#parameters\">Parameters</a></li>\n");
        }
        if !summary.is_empty() {
            out.push_str("<li><a href=\"#key-numbers\">Key numbers</a></li>\n");
        }
        for (section, id) in self.sections.iter().zip(ids) {
            let figures = section
                .items
                .iter()
                .filter(|i| matches!(i, Item::Figure { .. }))
                .count();
            let tables = section
                .items
                .iter()
                .filter(|i| matches!(i, Item::Table { .. }))
                .count();
            let plural = |n: usize, what: &str| match n {
                0 => None,
                1 => Some(format!("1 {what}")),
                n => Some(format!("{n} {what}s")),
            };
            let holds: Vec<String> = [plural(figures, "figure"), plural(tables, "table")]
                .into_iter()
                .flatten()
                .collect();
            let holds = if holds.is_empty() {
                String::new()
            } else {
                format!(" <span class=\"muted\">({})</span>", holds.join(", "))
            };
            let _ = writeln!(
                out,
                "<li><a href=\"#{id}\">{}</a>{holds}</li>",
                inline(&section.title, &self.files)
            );
        }
        if !self.files.is_empty() {
            out.push_str("<li><a href=\"#data-files\">Data files</a></li>\n");
        }
        out.push_str("</ol>\n</nav>\n");
    }

    /// The key numbers as `qov report` prints them, in its order, each with a link to its section.
    fn summary(&self, out: &mut String, ids: &[String], summary: &[SummaryLine]) {
        if summary.is_empty() {
            return;
        }
        out.push_str(
            "<section id=\"key-numbers\">\n<h2>Key numbers</h2>\n\
             <p>The numbers <code>qov report</code> prints, in its order; each links to the section it comes from.</p>\n\
             <div class=\"table-wrap\"><table class=\"summary\">\n<thead><tr><th>quantity</th><th>value</th>\
             <th>section</th></tr></thead>\n<tbody>\n",
        );
        for line in summary {
            let section = line
                .section
                .as_deref()
                .and_then(|t| {
                    let i = self.sections.iter().position(|s| s.title == t)?;
                    Some(format!(
                        "<a href=\"#{}\">{}</a>",
                        ids[i],
                        inline(&short_title(t), &self.files)
                    ))
                })
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td class=\"text\">{}</td><td class=\"text\">{section}</td></tr>",
                inline(&line.label, &self.files),
                marked(&line.value)
            );
        }
        out.push_str("</tbody>\n</table></div>\n</section>\n");
    }

    /// Paragraphs, figures (consecutive ones in one grid) and tables.
    fn render_items(&self, out: &mut String, items: &[Item]) {
        let mut in_grid = false;
        for item in items {
            let figure = matches!(item, Item::Figure { .. });
            if figure && !in_grid {
                out.push_str("<div class=\"figures\">\n");
            } else if !figure && in_grid {
                out.push_str("</div>\n");
            }
            in_grid = figure;
            match item {
                Item::Paragraph(text) => {
                    let _ = writeln!(out, "<p>{}</p>", inline(text, &self.files));
                }
                Item::Figure {
                    stem,
                    caption,
                    csv,
                    size,
                } => {
                    let size = size
                        .map(|(w, h)| format!(" width=\"{w}\" height=\"{h}\""))
                        .unwrap_or_default();
                    let (svg, png) = (format!("{stem}.svg"), format!("{stem}.png"));
                    let _ = writeln!(
                        out,
                        "<figure id=\"figure-{id}\"><a href=\"{svg_href}\"><img src=\"{svg_href}\" alt=\"{alt}\"{size}></a>\
                         <figcaption>{caption} <span class=\"files\"><a href=\"{svg_href}\">SVG</a> &middot; \
                         <a href=\"{png_href}\">PNG</a> &middot; data: <a href=\"{csv_href}\">{csv}</a></span>\
                         </figcaption></figure>",
                        id = escape(stem),
                        svg_href = href(&svg),
                        png_href = href(&png),
                        csv_href = href(csv),
                        alt = escape(&caption.replace('`', "")),
                        caption = inline(caption, &self.files),
                        csv = escape(csv),
                    );
                }
                Item::Table {
                    stem,
                    header,
                    rows,
                    csv,
                } => self.render_table(out, stem, header, rows, csv),
            }
        }
        if in_grid {
            out.push_str("</div>\n");
        }
    }

    /// A table in a box of its own width (it scrolls there, not the page), verdicts coloured and named.
    fn render_table(
        &self,
        out: &mut String,
        stem: &str,
        header: &[String],
        rows: &[Vec<String>],
        csv: &str,
    ) {
        let _ = write!(
            out,
            "<div class=\"table-wrap\" id=\"table-{}\"><table>\n<thead><tr>",
            escape(stem)
        );
        for h in header {
            let _ = write!(out, "<th scope=\"col\">{}</th>", inline(h, &self.files));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for r in rows {
            out.push_str("<tr>");
            for (i, c) in r.iter().enumerate() {
                let class = match c.as_str() {
                    "pass" => " class=\"verdict pass\"",
                    "fail" => " class=\"verdict fail\"",
                    _ if is_number_like(c) => "",
                    _ if i == 0 => "",
                    _ => " class=\"text\"",
                };
                let _ = write!(out, "<td{class}>{}</td>", marked(c));
            }
            out.push_str("</tr>\n");
        }
        let _ = writeln!(
            out,
            "</tbody>\n</table></div>\n<p class=\"data\">data: <a href=\"{}\">{}</a></p>",
            href(csv),
            escape(csv)
        );
    }

    /// Every data file of the folder, linked.
    fn data_files(&self, out: &mut String) {
        if self.files.is_empty() {
            return;
        }
        out.push_str(
            "<section id=\"data-files\">\n<h2>Data files</h2>\n\
             <p>The numbers behind every figure and table, as CSV with a header row.</p>\n<ul class=\"files-list\">\n",
        );
        for f in &self.files {
            let _ = writeln!(out, "<li><a href=\"{}\">{}</a></li>", href(f), escape(f));
        }
        out.push_str(
            "</ul>\n<p class=\"back\"><a href=\"#contents\">&uarr; contents</a></p>\n</section>\n",
        );
    }
}

/// A section title without its parenthesised source (`Modes`, not `Modes (paper section 4)`).
fn short_title(title: &str) -> String {
    match title.find(" (") {
        Some(i) if title.ends_with(')') && i > 0 => title[..i].to_string(),
        _ => title.to_string(),
    }
}

/// Whether a cell reads as a number (with a sign, a unit or a percent), shown right-aligned.
fn is_number_like(cell: &str) -> bool {
    let first = cell.trim_start_matches(['+', '-', '±']).chars().next();
    cell == "-" || first.is_some_and(|c| c.is_ascii_digit())
}

/// A cell or value as HTML, a band-edge mark shown as a tag that says what it means.
fn marked(text: &str) -> String {
    let mark = escape(qov::core::study::report::BAND_EDGE);
    escape(text).replace(
        &mark,
        "<span class=\"edge\" title=\"the peak is at the first or last frequency of its band: the curve \
         still rises there, so the true maximum may lie outside\">band edge</span>",
    )
}

/// The page's style: system fonts, a grid of figures that never grows wider than the window.
const STYLE: &str = "\
:root { --fg: #1d232a; --muted: #56616c; --line: #d8dee4; --soft: #f4f6f8; --accent: #1d5fa6;
  --pass: #11602a; --pass-bg: #e2f3e6; --fail: #9c1c1c; --fail-bg: #fbe3e3; --edge: #6b4b00; --edge-bg: #fff0c2; }
*, *::before, *::after { box-sizing: border-box; }
html { -webkit-text-size-adjust: 100%; }
body { margin: 0; color: var(--fg); background: #fff;
  font: 16px/1.5 system-ui, -apple-system, \"Segoe UI\", Roboto, \"Noto Sans\", \"DejaVu Sans\", Arial, sans-serif; }
.page { max-width: 1400px; margin: 0 auto; padding: 1.5rem clamp(0.75rem, 3vw, 2.5rem) 3rem; overflow-wrap: anywhere; }
a { color: var(--accent); }
h1 { font-size: 1.9rem; line-height: 1.2; margin: 0 0 0.3rem; }
h2 { font-size: 1.35rem; line-height: 1.3; margin: 0 0 0.6rem; padding-bottom: 0.2rem; border-bottom: 1px solid var(--line); }
header.top h2 { font-size: 1.1rem; margin-top: 1.2rem; }
section { margin-top: 2.6rem; }
section, [id] { scroll-margin-top: 0.75rem; }
p { max-width: 75rem; }
.meta, .muted, .back, .data, figcaption, footer { color: var(--muted); }
.meta { margin: 0 0 0.8rem; }
code { font-family: ui-monospace, \"SFMono-Regular\", \"DejaVu Sans Mono\", Menlo, Consolas, monospace;
  font-size: 0.9em; background: var(--soft); padding: 0.05em 0.3em; border-radius: 3px; }
dl.facts { display: grid; grid-template-columns: max-content minmax(0, 1fr); gap: 0.2rem 1rem; margin: 0.8rem 0; }
dl.facts dt { font-weight: 600; }
dl.facts dd { margin: 0; }
ul.params { list-style: none; padding: 0; margin: 0; display: grid; gap: 0.15rem 1.5rem;
  grid-template-columns: repeat(auto-fill, minmax(min(100%, 19rem), 1fr)); font-size: 0.92rem; }
.num { font-variant-numeric: tabular-nums; }
nav.toc { margin-top: 2rem; background: var(--soft); border-radius: 6px; padding: 0.8rem 1.2rem; }
nav.toc h2 { border: 0; margin: 0 0 0.3rem; }
nav.toc ol { margin: 0; padding-left: 1.4rem; columns: 2 26rem; column-gap: 2.5rem; }
nav.toc li { break-inside: avoid; margin: 0.1rem 0; }
img { max-width: 100%; height: auto; }
.figures { display: grid; gap: 1.2rem; margin: 1rem 0;
  grid-template-columns: repeat(auto-fill, minmax(min(100%, 30rem), 1fr)); }
figure { margin: 0; min-width: 0; border: 1px solid var(--line); border-radius: 6px; padding: 0.5rem; background: #fff; }
figure img { display: block; width: 100%; }
figcaption { font-size: 0.9rem; margin-top: 0.4rem; }
figcaption .files { white-space: nowrap; }
.table-wrap { max-width: 100%; overflow-x: auto; margin: 0.8rem 0 0.2rem; }
table { border-collapse: collapse; font-variant-numeric: tabular-nums; font-size: 0.93rem; }
th, td { padding: 0.3rem 0.65rem; border-bottom: 1px solid var(--line); text-align: right; white-space: nowrap; }
th { background: var(--soft); font-weight: 600; vertical-align: bottom; }
th:first-child, td:first-child, td.text { text-align: left; }
table.summary th, table.summary td { text-align: left; white-space: normal; }
table.summary td.text { min-width: 12rem; }
tbody tr:hover { background: #fafbfc; }
td.verdict { font-weight: 600; text-align: center; }
td.pass { color: var(--pass); background: var(--pass-bg); }
td.fail { color: var(--fail); background: var(--fail-bg); }
td.pass::before { content: \"\\2713\\00a0\"; }
td.fail::before { content: \"\\2717\\00a0\"; }
.edge { color: var(--edge); background: var(--edge-bg); border-radius: 3px; padding: 0 0.3em; font-size: 0.85em; white-space: nowrap; }
.data { margin: 0 0 1rem; font-size: 0.9rem; }
.back { font-size: 0.85rem; margin: 0.6rem 0 0; }
ul.files-list { columns: 3 16rem; font-size: 0.9rem; }
footer { margin-top: 3rem; padding-top: 0.6rem; border-top: 1px solid var(--line); font-size: 0.85rem; }
@media print { nav.toc, .back { display: none; } figure, table { break-inside: avoid; } .page { max-width: none; } }
";

#[cfg(test)]
mod tests {
    use super::*;

    fn files(names: &[&str]) -> BTreeSet<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn escape_covers_text_and_attributes() {
        assert_eq!(
            escape(r#"<a href="x">'&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn backticks_become_code_and_the_rest_is_escaped() {
        let none = files(&[]);
        assert_eq!(
            inline("Model `quarter_7dof`: a <b> & c.", &none),
            "Model <code>quarter_7dof</code>: a &lt;b&gt; &amp; c."
        );
        assert_eq!(inline("`<x>`", &none), "<code>&lt;x&gt;</code>");
        assert_eq!(
            inline("a `b` c `d`", &none),
            "a <code>b</code> c <code>d</code>"
        );
        // An unpaired backtick is kept as written; the pair before it is still code.
        assert_eq!(inline("`a` b ` c", &none), "<code>a</code> b ` c");
        assert_eq!(inline("it`s", &none), "it`s");
    }

    #[test]
    fn file_names_of_the_folder_become_links_and_others_do_not() {
        let f = files(&["transmissibility_zsp_sweep.csv", "a b.csv"]);
        assert_eq!(
            inline("(numbers in transmissibility_zsp_sweep.csv).", &f),
            "(numbers in <a href=\"transmissibility_zsp_sweep.csv\">transmissibility_zsp_sweep.csv</a>)."
        );
        assert_eq!(
            inline("see transmissibility_zsp_sweep.csv.", &f),
            "see <a href=\"transmissibility_zsp_sweep.csv\">transmissibility_zsp_sweep.csv</a>."
        );
        assert_eq!(inline("other.csv", &f), "other.csv");
        // Inside code, no link.
        assert_eq!(
            inline("`transmissibility_zsp_sweep.csv`", &f),
            "<code>transmissibility_zsp_sweep.csv</code>"
        );
        assert_eq!(href("a b.csv"), "a%20b.csv");
        assert_eq!(href("x#y?.csv"), "x%23y%3F.csv");
    }

    #[test]
    fn slugs_are_short_readable_ids() {
        assert_eq!(slug("Modes"), "modes");
        assert_eq!(
            slug("Skyhook gain study (paper section 3.2)"),
            "skyhook-gain-study-paper-section-3-2"
        );
        assert_eq!(slug("2-, 3- and 7-DOF"), "2-3-and-7-dof");
        assert_eq!(slug("«»"), "section");
        let long = slug(
            "Transmissibility of every mass and of the suspension deflection (paper Figure 4)",
        );
        assert!(long.len() <= 60 && !long.ends_with('-'), "{long}");
        assert!(long.starts_with("transmissibility-of-every-mass"), "{long}");
    }

    #[test]
    fn dates_are_utc_calendar_dates() {
        assert_eq!(utc_date(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc_date(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(utc_date(1_798_200_900), "2026-12-25 12:15 UTC");
        assert_eq!(utc_date(4_107_542_399), "2100-02-28 23:59 UTC");
        assert_eq!(utc_date(4_107_542_400), "2100-03-01 00:00 UTC");
    }

    #[test]
    fn svg_sizes_come_from_the_root_element() {
        assert_eq!(
            svg_size("<svg width=\"900\" height=\"520\" viewBox=\"0 0 900 520\">"),
            Some((900, 520))
        );
        assert_eq!(
            svg_size("<?xml version=\"1.0\"?>\n<svg viewBox=\"0 0 1 1\" height=\"3\" width=\"4\">"),
            Some((4, 3))
        );
        assert_eq!(svg_size("<svg width=\"100%\" height=\"520\">"), None);
        assert_eq!(svg_size("not an svg"), None);
    }

    fn page() -> Page {
        let mut p = Page::default();
        p.heading("Modes");
        p.paragraph("Some `code` here.");
        p.figure("f1", "First figure.", "f1.csv", Some((900, 520)));
        p.figure("f2", "Second, see f1.csv.", "f2.csv", None);
        p.table(
            "crit",
            &[
                "criterion".into(),
                "passive".into(),
                "passive verdict".into(),
            ],
            &[
                vec![
                    "ride".into(),
                    "0.908 at 0.50 Hz (band edge)".into(),
                    "pass".into(),
                ],
                vec!["road".into(), "2.1 at 1.00 Hz".into(), "fail".into()],
            ],
            "crit.csv",
        );
        p.heading("Modes");
        p.heading("Contents");
        p
    }

    fn header() -> Header {
        Header {
            title: "qov report: m".into(),
            model: "m".into(),
            intro: "Model `m`.".into(),
            controller: "skyhook".into(),
            parameters: vec![ParameterLine {
                name: "ksp".into(),
                value: "20000".into(),
                unit: "N/m".into(),
                description: Some("spring <stiff>".into()),
            }],
            version: "1.2.3".into(),
            date: utc_date(0),
            command: "qov report m".into(),
        }
    }

    #[test]
    fn the_page_has_unique_section_ids_every_anchor_resolves_and_no_backtick_is_left() {
        let p = page();
        assert_eq!(p.section_ids(), ["modes", "modes-2", "contents-2"]);
        let summary = [SummaryLine {
            section: Some("Modes".into()),
            label: "peak".into(),
            value: "0.9 at 0.50 Hz (band edge)".into(),
        }];
        let html = p.finish(&header(), &summary);
        let mut rest = html.as_str();
        let mut anchors = 0;
        while let Some(at) = rest.find("href=\"#") {
            let id = &rest[at + 7..];
            let id = &id[..id.find('"').unwrap()];
            assert!(
                html.contains(&format!("id=\"{id}\"")),
                "no element with id {id}"
            );
            anchors += 1;
            rest = &rest[at + 7..];
        }
        assert!(anchors >= 6, "{anchors} anchors");
        assert!(!html.contains('`'), "{html}");
        for part in [
            "qov 1.2.3",
            "1970-01-01 00:00 UTC",
            "<code>ksp</code> = <span class=\"num\">20000</span>&nbsp;N/m",
            "spring &lt;stiff&gt;",
            "<img src=\"f1.svg\" alt=\"First figure.\" width=\"900\" height=\"520\">",
            "<img src=\"f2.svg\" alt=\"Second, see f1.csv.\">",
            "see <a href=\"f1.csv\">f1.csv</a>.",
            "data: <a href=\"crit.csv\">crit.csv</a>",
            "<td class=\"verdict pass\">pass</td>",
            "<td class=\"verdict fail\">fail</td>",
            "<span class=\"edge\"",
            "<a href=\"#modes\">Modes</a>",
        ] {
            assert!(html.contains(part), "no {part} in\n{html}");
        }
        // Both figures share one grid; the table is outside it.
        assert_eq!(html.matches("<div class=\"figures\">").count(), 1);
        let grid = html.find("<div class=\"figures\">").unwrap();
        let table = html.find("id=\"table-crit\"").unwrap();
        assert!(html[grid..table].contains("figure-f2"));
        assert!(
            !html.contains("<script") && !html.contains("http://") && !html.contains("https://")
        );
    }

    #[test]
    fn short_titles_drop_the_source_in_parentheses() {
        assert_eq!(short_title("Modes"), "Modes");
        assert_eq!(
            short_title("Skyhook gain study (paper section 3.2)"),
            "Skyhook gain study"
        );
        assert_eq!(short_title("(x)"), "(x)");
    }
}
