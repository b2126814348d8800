//! Laying out and drawing a [`Figure`] on any plotters backend, at a scale (SVG units or pixels per
//! figure unit). Lines are mapped to the backend's coordinates, thinned to the extremes of each pixel
//! column, clipped to their axes rectangle (inset by half the stroke, so not even the stroke's edge
//! leaves it) and only then drawn; text uses the embedded DejaVu Sans.

use super::ticks::{self, Tick};
use super::{Content, Figure, Panel, Scale, Style};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform};
use std::sync::Once;

/// A rectangle in the backend's coordinates (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    /// The rectangle shrunk by `d` on every side.
    fn inset(&self, d: f64) -> Rect {
        Rect {
            x0: self.x0 + d,
            y0: self.y0 + d,
            x1: self.x1 - d,
            y1: self.y1 - d,
        }
    }

    /// The rectangle with every coordinate times `k`.
    pub fn scaled(&self, k: f64) -> Rect {
        Rect {
            x0: self.x0 * k,
            y0: self.y0 * k,
            x1: self.x1 * k,
            y1: self.y1 * k,
        }
    }

    fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    fn height(&self) -> f64 {
        self.y1 - self.y0
    }
}

/// Where the axes and the legend ended up.
#[derive(Debug, Clone, Default)]
pub struct Layout {
    /// Each panel's axes rectangle (its frame), in panel order.
    pub axes: Vec<Rect>,
    /// The legend's box.
    pub legend: Option<Rect>,
}

/// The Okabe-Ito palette (Okabe and Ito 2008), ordered so that neighbours differ in lightness too;
/// yellow, faint on white, last.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
];

/// Dash patterns (on, off, ...) in figure units, one per palette colour: solid first.
const DASHES: [&[f64]; 8] = [
    &[],
    &[8.0, 4.0],
    &[2.0, 3.0],
    &[10.0, 3.5, 2.0, 3.5],
    &[14.0, 4.0],
    &[5.0, 5.0],
    &[10.0, 3.0, 2.0, 3.0, 2.0, 3.0],
    &[3.0, 1.5],
];

const TEXT: RGBColor = RGBColor(33, 33, 33);
const FRAME: RGBColor = RGBColor(77, 77, 77);
const GRID: RGBColor = RGBColor(222, 222, 222);
const MINOR_GRID: RGBColor = RGBColor(240, 240, 240);
const CONTEXT: RGBColor = RGBColor(200, 200, 200);

/// Sizes in figure units.
const MARGIN: f64 = 14.0;
const TITLE_SIZE: f64 = 18.0;
const PANEL_TITLE_SIZE: f64 = 14.0;
const LEGEND_SIZE: f64 = 13.0;
const TICK_SIZE: f64 = 12.0;
const AXIS_TITLE_SIZE: f64 = 13.0;
const TICK_LENGTH: f64 = 5.0;
const GAP: f64 = 5.0;
const LINE_WIDTH: f64 = 1.8;
const CONTEXT_WIDTH: f64 = 1.2;
const KEY_LENGTH: f64 = 36.0;
const LEGEND_ROW: f64 = 22.0;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (the tests draw text with it); registration cannot fail then.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../../assets/DejaVuSans.ttf"),
        );
    });
}

/// Colour, width (figure units) and dash pattern of a style.
fn stroke(style: Style) -> (RGBColor, f64, &'static [f64]) {
    match style {
        Style::Cycle(i) => (
            PALETTE[i % PALETTE.len()],
            LINE_WIDTH,
            DASHES[i % DASHES.len()],
        ),
        Style::Context => (CONTEXT, CONTEXT_WIDTH, &[]),
    }
}

/// The legend: every labelled curve's style and label, in order of first appearance, once each.
pub fn legend_entries(figure: &Figure<'_>) -> Vec<(Style, String)> {
    let mut out: Vec<(Style, String)> = Vec::new();
    for p in &figure.panels {
        if let Content::Lines(series) = &p.content {
            for s in series {
                if !s.label.is_empty() && !out.iter().any(|(st, l)| *st == s.style && *l == s.label)
                {
                    out.push((s.style, s.label.clone()));
                }
            }
        }
    }
    out
}

/// An axis's mapping from data to the backend's coordinates (through log10 on a log axis).
#[derive(Debug, Clone, Copy)]
struct Map {
    t0: f64,
    t1: f64,
    p0: f64,
    p1: f64,
    log: bool,
}

impl Map {
    fn new(range: (f64, f64), log: bool) -> Map {
        let f = |v: f64| if log { v.log10() } else { v };
        Map {
            t0: f(range.0),
            t1: f(range.1),
            p0: 0.0,
            p1: 1.0,
            log,
        }
    }

    fn at(&self, v: f64) -> Option<f64> {
        let t = if self.log {
            if v > 0.0 { v.log10() } else { return None }
        } else {
            v
        };
        t.is_finite()
            .then(|| self.p0 + (t - self.t0) / (self.t1 - self.t0) * (self.p1 - self.p0))
    }
}

/// A panel's ranges and ticks, before its place is known.
struct Prepared {
    x_range: (f64, f64),
    y_range: (f64, f64),
    x_log: bool,
    x_ticks: Vec<Tick>,
    y_ticks: Vec<Tick>,
}

/// The smallest and largest finite values.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// A range that is not empty: a single value gets room around it.
fn widen(range: (f64, f64)) -> (f64, f64) {
    let (a, b) = range;
    if b > a {
        return range;
    }
    let d = if a == 0.0 { 1.0 } else { a.abs() * 0.1 };
    (a - d, b + d)
}

fn prepare(p: &Panel<'_>, axes_height: f64, axes_width: f64) -> Prepared {
    let x_log = p.x.scale == Scale::Log;
    let (x_range, data_y) = match &p.content {
        Content::Lines(series) => {
            let xs = series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.0))
                .filter(|x| !x_log || *x > 0.0);
            let x_range = p.x.range.or_else(|| extent(xs)).unwrap_or((0.0, 1.0));
            let x_range = if x_log && !(x_range.1 > x_range.0 && x_range.0 > 0.0) {
                let lo = x_range.0.max(1e-6);
                (lo, lo * 10.0)
            } else {
                widen(x_range)
            };
            let inside = |x: f64| x >= x_range.0 && x <= x_range.1;
            let ys = series
                .iter()
                .flat_map(|s| s.points.iter().filter(|q| inside(q.0)).map(|q| q.1));
            (x_range, extent(ys))
        }
        Content::Bars(bars) => {
            let ys = bars.iter().map(|b| b.1).chain([0.0]);
            ((-0.5, bars.len() as f64 - 0.5), extent(ys))
        }
    };
    let y_range = match p.y.range {
        Some(r) => widen(r),
        None => {
            let (a, b) = widen(data_y.unwrap_or((0.0, 1.0)));
            let pad = 0.05 * (b - a);
            (a - pad, b + pad)
        }
    };
    let x_ticks = match (&p.content, x_log) {
        (Content::Bars(_), _) => Vec::new(),
        (_, true) => ticks::log(x_range.0, x_range.1),
        (_, false) => ticks::linear(
            x_range.0,
            x_range.1,
            (axes_width / 95.0).clamp(3.0, 10.0) as usize,
        ),
    };
    let y_ticks = ticks::linear(
        y_range.0,
        y_range.1,
        (axes_height / 36.0).clamp(4.0, 8.0) as usize,
    );
    Prepared {
        x_range,
        y_range,
        x_log,
        x_ticks,
        y_ticks,
    }
}

/// Draws on `root`: `scale` backend units per figure unit; `raster` for a bitmap backend (lines drawn
/// as quadrilaterals with round joins).
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    figure: &Figure<'_>,
    scale: f64,
    raster: bool,
) -> Result<Layout, String>
where
    DB::ErrorType: 'static,
{
    register_font();
    let mut d = Drawer {
        root,
        s: scale,
        raster,
    };
    d.figure(figure)
}

struct Drawer<'r, DB: DrawingBackend> {
    root: &'r DrawingArea<DB, plotters::coord::Shift>,
    s: f64,
    raster: bool,
}

type Pt = (f64, f64);

impl<DB: DrawingBackend> Drawer<'_, DB>
where
    DB::ErrorType: 'static,
{
    fn font(&self, size: f64) -> FontDesc<'static> {
        FontDesc::new(FontFamily::SansSerif, size * self.s, FontStyle::Normal)
    }

    fn err(e: DrawingAreaErrorKind<DB::ErrorType>) -> String {
        e.to_string()
    }

    fn text_width(&self, text: &str, size: f64) -> Result<f64, String> {
        if text.is_empty() {
            return Ok(0.0);
        }
        let (w, _) = self
            .root
            .estimate_text_size(text, &self.font(size).into_text_style(self.root))
            .map_err(Self::err)?;
        Ok(f64::from(w))
    }

    fn text(&self, text: &str, at: Pt, size: f64, h: HPos, v: VPos) -> Result<(), String> {
        if text.is_empty() {
            return Ok(());
        }
        let style = self.font(size).color(&TEXT).pos(Pos::new(h, v));
        self.root
            .draw(&Text::new(
                text.to_string(),
                (at.0.round() as i32, at.1.round() as i32),
                style,
            ))
            .map_err(Self::err)
    }

    fn vertical_text(&self, text: &str, at: Pt, size: f64) -> Result<(), String> {
        if text.is_empty() {
            return Ok(());
        }
        let style = self
            .font(size)
            .transform(FontTransform::Rotate270)
            .color(&TEXT)
            .pos(Pos::new(HPos::Center, VPos::Top));
        self.root
            .draw(&Text::new(
                text.to_string(),
                (at.0.round() as i32, at.1.round() as i32),
                style,
            ))
            .map_err(Self::err)
    }

    fn line(&self, a: Pt, b: Pt, color: RGBColor, width: f64) -> Result<(), String> {
        self.polyline(&[a, b], color, width)
    }

    /// A polyline in backend coordinates, already clipped.
    fn polyline(&self, points: &[Pt], color: RGBColor, width: f64) -> Result<(), String> {
        if points.len() < 2 {
            return Ok(());
        }
        let w = width * self.s;
        let round = |p: &Pt| (p.0.round() as i32, p.1.round() as i32);
        if !self.raster || w < 1.5 {
            let style = color.stroke_width(w.round().max(1.0) as u32);
            return self
                .root
                .draw(&PathElement::new(
                    points.iter().map(round).collect::<Vec<_>>(),
                    style,
                ))
                .map_err(Self::err);
        }
        // A bitmap: each segment a quadrilateral, each joint a disc (no miter spikes, no folds).
        let half = w / 2.0;
        for seg in points.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 1e-9 {
                continue;
            }
            let (nx, ny) = (-dy / len * half, dx / len * half);
            let quad = vec![
                round(&(a.0 + nx, a.1 + ny)),
                round(&(b.0 + nx, b.1 + ny)),
                round(&(b.0 - nx, b.1 - ny)),
                round(&(a.0 - nx, a.1 - ny)),
            ];
            self.root
                .draw(&Polygon::new(quad, color.filled()))
                .map_err(Self::err)?;
        }
        let r = (half - 0.5).max(0.0).round() as i32;
        if r >= 1 {
            for p in points {
                self.root
                    .draw(&Circle::new(round(p), r, color.filled()))
                    .map_err(Self::err)?;
            }
        }
        Ok(())
    }

    /// A polyline drawn in `style`'s dash pattern.
    fn styled(&self, points: &[Pt], style: Style) -> Result<(), String> {
        let (color, width, pattern) = stroke(style);
        let pattern: Vec<f64> = pattern.iter().map(|l| l * self.s).collect();
        for piece in dash(points, &pattern) {
            self.polyline(&piece, color, width)?;
        }
        Ok(())
    }

    fn rect_outline(&self, r: &Rect, color: RGBColor, width: f64) -> Result<(), String> {
        let c = [
            (r.x0, r.y0),
            (r.x1, r.y0),
            (r.x1, r.y1),
            (r.x0, r.y1),
            (r.x0, r.y0),
        ];
        self.polyline(&c, color, width)
    }

    fn figure(&mut self, figure: &Figure<'_>) -> Result<Layout, String> {
        let s = self.s;
        self.root.fill(&WHITE).map_err(Self::err)?;
        let (w, h) = figure.size();
        let (w, h) = (f64::from(w) * s, f64::from(h) * s);
        let mut top = MARGIN * s * 0.6;
        if !figure.title.is_empty() {
            // A long title is set smaller until it fits.
            let room = w - 2.0 * MARGIN * s;
            let full = self.text_width(&figure.title, TITLE_SIZE)?;
            let size = if full > room {
                (TITLE_SIZE * room / full).max(9.0)
            } else {
                TITLE_SIZE
            };
            self.text(&figure.title, (w / 2.0, top), size, HPos::Center, VPos::Top)?;
            top += (TITLE_SIZE + 10.0) * s;
        }
        let mut layout = Layout::default();
        let entries = legend_entries(figure);
        if !entries.is_empty() {
            let (rect, bottom) = self.legend(&entries, top, w)?;
            layout.legend = Some(rect);
            top = bottom + 4.0 * s;
        }
        let columns = figure.columns.max(1);
        let rows = figure.rows();
        let area = Rect {
            x0: MARGIN * s * 0.5,
            y0: top,
            x1: w - MARGIN * s,
            y1: h - MARGIN * s * 0.5,
        };
        let cell_w = area.width() / columns as f64;
        let cell_h = area.height() / rows as f64;
        // The space around each axes rectangle, the same in every cell so that the axes line up.
        let bar_labels = self.bar_label_height(figure, cell_w)?;
        let title_h = if figure.panels.iter().any(|p| !p.title.is_empty()) {
            (PANEL_TITLE_SIZE + 9.0) * s
        } else {
            6.0 * s
        };
        let x_title_h = if figure.panels.iter().any(|p| !p.x.label.is_empty()) {
            (AXIS_TITLE_SIZE + GAP) * s
        } else {
            0.0
        };
        let below = (TICK_LENGTH + GAP) * s + bar_labels.max(TICK_SIZE * s) + GAP * s + x_title_h;
        let approx_h = (cell_h - title_h - below) / s;
        let approx_w = (cell_w - 90.0 * s) / s;
        let prepared: Vec<Prepared> = figure
            .panels
            .iter()
            .map(|p| prepare(p, approx_h, approx_w))
            .collect();
        let mut label_w: f64 = 0.0;
        for p in &prepared {
            for t in &p.y_ticks {
                if let Some(l) = &t.label {
                    label_w = label_w.max(self.text_width(l, TICK_SIZE)?);
                }
            }
        }
        let left = (AXIS_TITLE_SIZE + 2.0 * GAP + TICK_LENGTH) * s + label_w + GAP * s;
        let right = 16.0 * s;
        for (k, (panel, prep)) in figure.panels.iter().zip(&prepared).enumerate() {
            if panel.is_blank() {
                continue;
            }
            let (row, col) = (k / columns, k % columns);
            let cell = Rect {
                x0: area.x0 + col as f64 * cell_w,
                y0: area.y0 + row as f64 * cell_h,
                x1: area.x0 + (col + 1) as f64 * cell_w,
                y1: area.y0 + (row + 1) as f64 * cell_h,
            };
            let axes = Rect {
                x0: (cell.x0 + left).round(),
                y0: (cell.y0 + title_h).round(),
                x1: (cell.x1 - right).round(),
                y1: (cell.y1 - below).round(),
            };
            self.panel(panel, prep, &cell, &axes, bar_labels)?;
            layout.axes.push(axes);
        }
        Ok(layout)
    }

    /// The height the category labels of bar panels need (rotated when they do not fit side by side).
    fn bar_label_height(&self, figure: &Figure<'_>, cell_w: f64) -> Result<f64, String> {
        let mut height: f64 = 0.0;
        for p in &figure.panels {
            if let Content::Bars(bars) = &p.content {
                let slot = (cell_w - 120.0 * self.s) / bars.len().max(1) as f64;
                let mut widest: f64 = 0.0;
                for (name, _) in bars {
                    widest = widest.max(self.text_width(name, TICK_SIZE)?);
                }
                height = height.max(if widest > slot * 0.9 {
                    widest
                } else {
                    TICK_SIZE * self.s
                });
            }
        }
        Ok(height)
    }

    /// The legend in rows centred below the title; its box and its bottom.
    fn legend(
        &self,
        entries: &[(Style, String)],
        top: f64,
        width: f64,
    ) -> Result<(Rect, f64), String> {
        let s = self.s;
        let mut widths = Vec::new();
        for (_, label) in entries {
            widths.push((KEY_LENGTH + 6.0) * s + self.text_width(label, LEGEND_SIZE)?);
        }
        let spacing = 22.0 * s;
        let usable = width - 2.0 * MARGIN * s;
        let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
        let mut used = 0.0;
        for (i, w) in widths.iter().enumerate() {
            let row = rows.last_mut().expect("a row");
            if !row.is_empty() && used + spacing + w > usable {
                rows.push(vec![i]);
                used = *w;
            } else {
                used += if row.is_empty() { *w } else { spacing + w };
                row.push(i);
            }
        }
        let mut bounds = Rect {
            x0: width,
            y0: top,
            x1: 0.0,
            y1: top + rows.len() as f64 * LEGEND_ROW * s,
        };
        for (r, row) in rows.iter().enumerate() {
            let total: f64 = row.iter().map(|&i| widths[i]).sum::<f64>()
                + spacing * (row.len().saturating_sub(1)) as f64;
            let mut x = (width - total) / 2.0;
            let y = top + (r as f64 + 0.5) * LEGEND_ROW * s;
            bounds.x0 = bounds.x0.min(x);
            for &i in row {
                let (style, label) = &entries[i];
                self.styled(&[(x, y), (x + KEY_LENGTH * s, y)], *style)?;
                self.text(
                    label,
                    (x + (KEY_LENGTH + 6.0) * s, y),
                    LEGEND_SIZE,
                    HPos::Left,
                    VPos::Center,
                )?;
                x += widths[i] + spacing;
            }
            bounds.x1 = bounds.x1.max(x - spacing);
        }
        let bottom = bounds.y1;
        Ok((bounds.inset(-3.0 * s), bottom))
    }

    fn panel(
        &self,
        panel: &Panel<'_>,
        prep: &Prepared,
        cell: &Rect,
        axes: &Rect,
        bar_labels: f64,
    ) -> Result<(), String> {
        let s = self.s;
        let mut xm = Map::new(prep.x_range, prep.x_log);
        (xm.p0, xm.p1) = (axes.x0, axes.x1);
        let mut ym = Map::new(prep.y_range, false);
        (ym.p0, ym.p1) = (axes.y1, axes.y0);
        // Grid lines: minor ticks lighter, then the major ones.
        for t in prep.x_ticks.iter().filter(|t| t.label.is_none()) {
            if let Some(x) = xm.at(t.value) {
                self.line((x, axes.y0), (x, axes.y1), MINOR_GRID, 1.0)?;
            }
        }
        for t in prep.x_ticks.iter().filter(|t| t.label.is_some()) {
            if let Some(x) = xm.at(t.value) {
                self.line((x, axes.y0), (x, axes.y1), GRID, 1.0)?;
            }
        }
        for t in &prep.y_ticks {
            if let Some(y) = ym.at(t.value) {
                self.line((axes.x0, y), (axes.x1, y), GRID, 1.0)?;
            }
        }
        match &panel.content {
            Content::Lines(series) => {
                // Context lines first, under the others.
                let order = series
                    .iter()
                    .filter(|s| s.style == Style::Context)
                    .chain(series.iter().filter(|s| s.style != Style::Context));
                for sr in order {
                    let (_, width, _) = stroke(sr.style);
                    let clip = axes.inset(width * s / 2.0 + 1.0);
                    let mapped: Vec<Option<Pt>> = sr
                        .points
                        .iter()
                        .map(|&(x, y)| Some((xm.at(x)?, ym.at(y)?)))
                        .collect();
                    for run in runs(&mapped) {
                        let thin = thin(&run, axes.width());
                        for piece in clip_polyline(&thin, &clip) {
                            self.styled(&piece, sr.style)?;
                        }
                    }
                }
            }
            Content::Bars(bars) => {
                if let Some(y0) = ym.at(0.0) {
                    self.line((axes.x0, y0), (axes.x1, y0), FRAME, 1.0)?;
                }
                let slot = axes.width() / bars.len().max(1) as f64;
                let rotate = bar_labels > TICK_SIZE * s * 1.01;
                for (i, (name, value)) in bars.iter().enumerate() {
                    let cx = axes.x0 + (i as f64 + 0.5) * slot;
                    let (Some(a), Some(b)) = (ym.at(0.0), ym.at(*value)) else {
                        continue;
                    };
                    let clip = axes.inset(1.0);
                    let (top, bottom) = (a.min(b).max(clip.y0), a.max(b).min(clip.y1));
                    let half = slot * 0.32;
                    self.root
                        .draw(&Rectangle::new(
                            [
                                ((cx - half).round() as i32, top.round() as i32),
                                ((cx + half).round() as i32, bottom.round() as i32),
                            ],
                            PALETTE[0].filled(),
                        ))
                        .map_err(Self::err)?;
                    let label_y = axes.y1 + (TICK_LENGTH + GAP) * s * 0.6;
                    if rotate {
                        let w = self.text_width(name, TICK_SIZE)?;
                        let style = self
                            .font(TICK_SIZE)
                            .transform(FontTransform::Rotate270)
                            .color(&TEXT)
                            .pos(Pos::new(HPos::Left, VPos::Center));
                        let _ = w;
                        self.root
                            .draw(&Text::new(
                                name.clone(),
                                (cx.round() as i32, (label_y + w).round() as i32),
                                style,
                            ))
                            .map_err(Self::err)?;
                    } else {
                        self.text(name, (cx, label_y), TICK_SIZE, HPos::Center, VPos::Top)?;
                    }
                }
            }
        }
        for m in &panel.marks {
            let (Some(x), Some(y)) = (xm.at(m.at.0), ym.at(m.at.1)) else {
                continue;
            };
            let r = 6.0 * s;
            let inner = axes.inset(r + 2.0 * s);
            let (cx, cy) = (x.clamp(inner.x0, inner.x1), y.clamp(inner.y0, inner.y1));
            let ring: Vec<Pt> = (0..=24)
                .map(|k| {
                    let a = f64::from(k) / 24.0 * std::f64::consts::TAU;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect();
            self.polyline(&ring, TEXT, 1.4)?;
            let right_half = cx > (axes.x0 + axes.x1) / 2.0;
            let (tx, h) = if right_half {
                (cx - r - 4.0 * s, HPos::Right)
            } else {
                (cx + r + 4.0 * s, HPos::Left)
            };
            let ty = cy.clamp(axes.y0 + TICK_SIZE * s, axes.y1 - TICK_SIZE * s);
            self.text(&m.label, (tx, ty), TICK_SIZE, h, VPos::Center)?;
        }
        // The frame over the data, the ticks outside it, their labels, the titles.
        self.rect_outline(axes, FRAME, 1.0)?;
        for t in &prep.x_ticks {
            let Some(x) = xm.at(t.value) else { continue };
            let len = if t.label.is_some() {
                TICK_LENGTH
            } else {
                TICK_LENGTH * 0.6
            };
            self.line((x, axes.y1), (x, axes.y1 + len * s), FRAME, 1.0)?;
            if let Some(l) = &t.label {
                self.text(
                    l,
                    (x, axes.y1 + (TICK_LENGTH + 2.0) * s),
                    TICK_SIZE,
                    HPos::Center,
                    VPos::Top,
                )?;
            }
        }
        for t in &prep.y_ticks {
            let Some(y) = ym.at(t.value) else { continue };
            self.line((axes.x0 - TICK_LENGTH * s, y), (axes.x0, y), FRAME, 1.0)?;
            if let Some(l) = &t.label {
                self.text(
                    l,
                    (axes.x0 - (TICK_LENGTH + 3.0) * s, y),
                    TICK_SIZE,
                    HPos::Right,
                    VPos::Center,
                )?;
            }
        }
        let below_ticks = axes.y1 + (TICK_LENGTH + GAP) * s + bar_labels.max(TICK_SIZE * s);
        self.text(
            &panel.x.label,
            ((axes.x0 + axes.x1) / 2.0, below_ticks + 2.0 * s),
            AXIS_TITLE_SIZE,
            HPos::Center,
            VPos::Top,
        )?;
        self.vertical_text(
            &panel.y.label,
            (cell.x0 + GAP * s * 0.5, (axes.y0 + axes.y1) / 2.0),
            AXIS_TITLE_SIZE,
        )?;
        self.text(
            &panel.title,
            ((axes.x0 + axes.x1) / 2.0, axes.y0 - 5.0 * s),
            PANEL_TITLE_SIZE,
            HPos::Center,
            VPos::Bottom,
        )?;
        Ok(())
    }
}

/// The maximal runs of defined points.
fn runs(points: &[Option<Pt>]) -> Vec<Vec<Pt>> {
    let mut out = Vec::new();
    let mut current = Vec::new();
    for p in points {
        match p {
            Some(p) => current.push(*p),
            None if !current.is_empty() => out.push(std::mem::take(&mut current)),
            None => {}
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// A run thinned to the first, lowest, highest and last point of each pixel column when it has many
/// more points than the axes have columns: the drawn line is the same.
fn thin(run: &[Pt], columns: f64) -> Vec<Pt> {
    if (run.len() as f64) < 4.0 * columns {
        return run.to_vec();
    }
    let mut out: Vec<Pt> = Vec::with_capacity((columns * 4.0) as usize + 8);
    let mut i = 0;
    while i < run.len() {
        let column = run[i].0.floor();
        let start = i;
        let (mut lo, mut hi) = (i, i);
        while i < run.len() && run[i].0.floor() == column {
            if run[i].1 < run[lo].1 {
                lo = i;
            }
            if run[i].1 > run[hi].1 {
                hi = i;
            }
            i += 1;
        }
        let mut keep = [start, lo, hi, i - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(run[k]);
                last = k;
            }
        }
    }
    out
}

/// The part of segment a-b inside `r` (Liang-Barsky), as the parameters (t0, t1) along it.
fn clip_segment(a: Pt, b: Pt, r: &Rect) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// A polyline cut to the parts inside `r`: each crossing of the edge ends a piece at the edge.
pub fn clip_polyline(points: &[Pt], r: &Rect) -> Vec<Vec<Pt>> {
    let lerp = |a: Pt, b: Pt, t: f64| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
    let inside = |p: Pt| p.0 >= r.x0 && p.0 <= r.x1 && p.1 >= r.y0 && p.1 <= r.y1;
    let mut out = Vec::new();
    let mut current: Vec<Pt> = Vec::new();
    if points.len() == 1 && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, r) {
            Some((t0, t1)) => {
                let (p, q) = (lerp(a, b, t0), lerp(a, b, t1));
                if current.is_empty() || t0 > 0.0 {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    }
                    current = vec![p];
                }
                current.push(q);
                if t1 < 1.0 {
                    out.push(std::mem::take(&mut current));
                }
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// A polyline cut into dashes of `pattern` (on, off, ... lengths; empty: solid).
fn dash(points: &[Pt], pattern: &[f64]) -> Vec<Vec<Pt>> {
    if pattern.is_empty() || points.len() < 2 {
        return vec![points.to_vec()];
    }
    let mut out = Vec::new();
    let mut current = vec![points[0]];
    let mut k = 0;
    let mut left = pattern[0];
    let mut on = true;
    for w in points.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while len > left {
            let t = left / len;
            let p = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            if on {
                current.push(p);
                out.push(std::mem::take(&mut current));
            } else {
                current = vec![p];
            }
            on = !on;
            k = (k + 1) % pattern.len();
            left = pattern[k];
            a = p;
            len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        }
        left -= len;
        if on {
            current.push(b);
        }
    }
    if on && current.len() >= 2 {
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rect = Rect {
        x0: 0.0,
        y0: 0.0,
        x1: 10.0,
        y1: 10.0,
    };

    #[test]
    fn a_line_through_the_frame_is_cut_at_its_edges() {
        // From inside up through the top edge and back down: two pieces, each ending on the edge.
        let pieces = clip_polyline(&[(1.0, 5.0), (3.0, -5.0), (5.0, 5.0)], &R);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0], vec![(1.0, 5.0), (2.0, 0.0)]);
        assert_eq!(pieces[1], vec![(4.0, 0.0), (5.0, 5.0)]);
        // Wholly outside: nothing; wholly inside: unchanged.
        assert!(clip_polyline(&[(-5.0, -5.0), (-1.0, 20.0)], &R).is_empty());
        let inside = [(1.0, 1.0), (2.0, 3.0), (9.0, 9.0)];
        assert_eq!(clip_polyline(&inside, &R), vec![inside.to_vec()]);
        // Crossing the whole rectangle.
        let through = clip_polyline(&[(-10.0, 5.0), (20.0, 5.0)], &R);
        assert_eq!(through, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
    }

    #[test]
    fn thinning_keeps_every_columns_extremes() {
        let run: Vec<Pt> = (0..10_000)
            .map(|i| {
                let x = i as f64 / 100.0;
                (x, if i == 5_123 { 1e3 } else { (x * 7.0).sin() })
            })
            .collect();
        let t = thin(&run, 100.0);
        assert!(t.len() <= 4 * 100 && t.len() > 100, "{}", t.len());
        // The spike survives, as do the ends.
        assert!(t.contains(&run[5_123]));
        assert_eq!(t[0], run[0]);
        assert_eq!(*t.last().unwrap(), run[9_999]);
        assert!(t.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn dashes_alternate_on_and_off() {
        let d = dash(&[(0.0, 0.0), (20.0, 0.0)], &[4.0, 2.0]);
        // 0-4, 6-10, 12-16, 18-20.
        assert_eq!(d.len(), 4, "{d:?}");
        assert_eq!(d[0], vec![(0.0, 0.0), (4.0, 0.0)]);
        assert_eq!(d[1], vec![(6.0, 0.0), (10.0, 0.0)]);
        assert_eq!(d[3], vec![(18.0, 0.0), (20.0, 0.0)]);
        assert_eq!(dash(&[(0.0, 0.0), (1.0, 1.0)], &[]).len(), 1);
    }

    #[test]
    fn every_palette_colour_has_its_own_dash_pattern() {
        for i in 0..DASHES.len() {
            for j in 0..i {
                assert_ne!(DASHES[i], DASHES[j]);
                assert_ne!(PALETTE[i], PALETTE[j]);
            }
        }
    }
}
