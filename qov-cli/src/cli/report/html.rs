//! The report's `index.html`: one self-contained page (no server, no scripts) showing every figure with a
//! caption, every table, and links to the CSV beside each figure.

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A page under construction.
#[derive(Default)]
pub struct Page {
    body: String,
}

impl Page {
    /// A section heading.
    pub fn heading(&mut self, text: &str) {
        self.body.push_str(&format!("<h2>{}</h2>\n", escape(text)));
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) {
        self.body.push_str(&format!("<p>{}</p>\n", escape(text)));
    }

    /// A figure (the SVG, linked to its PNG and CSV) with a caption.
    pub fn figure(&mut self, stem: &str, caption: &str, csv: &str) {
        self.body.push_str(&format!(
            "<figure><img src=\"{s}.svg\" alt=\"{c}\" width=\"900\"><figcaption>{c} \
             (<a href=\"{s}.png\">PNG</a>, <a href=\"{csv}\">data: {csv}</a>)</figcaption></figure>\n",
            s = escape(stem),
            c = escape(caption),
            csv = escape(csv)
        ));
    }

    /// A table with a header row.
    pub fn table(&mut self, header: &[String], rows: &[Vec<String>]) {
        self.body.push_str("<table>\n<tr>");
        for h in header {
            self.body.push_str(&format!("<th>{}</th>", escape(h)));
        }
        self.body.push_str("</tr>\n");
        for r in rows {
            self.body.push_str("<tr>");
            for c in r {
                self.body.push_str(&format!("<td>{}</td>", escape(c)));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</table>\n");
    }

    /// The whole page.
    pub fn finish(&self, title: &str) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>\n\
             body {{ font-family: sans-serif; max-width: 960px; margin: 2em auto; color: #222; }}\n\
             figure {{ margin: 1.5em 0; }} figcaption {{ font-size: 0.9em; color: #444; }}\n\
             table {{ border-collapse: collapse; margin: 1em 0; }} td, th {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }}\n\
             th {{ background: #f0f0f0; }}\n</style>\n</head>\n<body>\n<h1>{t}</h1>\n{b}</body>\n</html>\n",
            t = escape(title),
            b = self.body
        )
    }
}
