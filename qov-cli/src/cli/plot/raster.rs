//! The two file formats: SVG (drawn at twice its nominal size for half-unit precision, round line joins,
//! qov's signature comment first) and PNG (drawn at four times the figure's size and averaged down to
//! twice it, so lines are anti-aliased, then encoded with qov's text chunks and 144 dpi).

use super::draw::{self, Layout};
use super::{Figure, LAYOUT_KEYWORD, Rendered, SVG_SIGNATURE};
use plotters::prelude::*;
use std::fmt::Write as _;

/// SVG units drawn per figure unit.
const SVG_DETAIL: u32 = 2;
/// Pixels of the PNG per figure unit (HiDPI).
pub const PNG_SCALE: u32 = 2;
/// Samples per PNG pixel each way.
const SUPERSAMPLE: u32 = 2;

/// The figure as SVG.
pub fn svg(figure: &Figure<'_>) -> Result<Rendered, String> {
    let (w, h) = figure.size();
    let (dw, dh) = (w * SVG_DETAIL, h * SVG_DETAIL);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (dw, dh)).into_drawing_area();
        draw::draw(&root, figure, f64::from(SVG_DETAIL), false)?;
        root.present().map_err(|e| e.to_string())?;
    }
    // Nominal size in CSS pixels, drawing units at twice that; round joins and caps on every line.
    let header = format!("width=\"{dw}\" height=\"{dh}\" viewBox");
    let text = text
        .replacen(&header, &format!("width=\"{w}\" height=\"{h}\" viewBox"), 1)
        .replace(
            "<polyline ",
            "<polyline stroke-linejoin=\"round\" stroke-linecap=\"round\" ",
        );
    let bytes = format!("{SVG_SIGNATURE}\n{text}").into_bytes();
    Ok(Rendered { bytes })
}

/// The `qov:layout` text: `axes X0 Y0 X1 Y1` per panel and `legend X0 Y0 X1 Y1`, in pixels, a line each.
fn layout_text(layout: &Layout, k: f64) -> String {
    let mut out = String::new();
    for r in &layout.axes {
        let r = r.scaled(k);
        let _ = writeln!(out, "axes {} {} {} {}", r.x0, r.y0, r.x1, r.y1);
    }
    if let Some(r) = &layout.legend {
        let r = r.scaled(k);
        let _ = writeln!(
            out,
            "legend {} {} {} {}",
            r.x0.floor(),
            r.y0.floor(),
            r.x1.ceil(),
            r.y1.ceil()
        );
    }
    out
}

/// The figure as PNG.
pub fn png(figure: &Figure<'_>) -> Result<Rendered, String> {
    let (w, h) = figure.size();
    let (pw, ph) = (w * PNG_SCALE, h * PNG_SCALE);
    let (sw, sh) = (pw * SUPERSAMPLE, ph * SUPERSAMPLE);
    let mut big = vec![255u8; sw as usize * sh as usize * 3];
    let layout = {
        let root = BitMapBackend::with_buffer(&mut big, (sw, sh)).into_drawing_area();
        let layout = draw::draw(&root, figure, f64::from(PNG_SCALE * SUPERSAMPLE), true)?;
        root.present().map_err(|e| e.to_string())?;
        layout
    };
    let small = downsample(&big, sw as usize, sh as usize, SUPERSAMPLE as usize);
    let k = 1.0 / f64::from(SUPERSAMPLE);
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, pw, ph);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // 144 dpi: twice the 72 of a figure unit.
        encoder.set_pixel_dims(Some(png::PixelDimensions {
            xppu: 5669,
            yppu: 5669,
            unit: png::Unit::Meter,
        }));
        let chunk = |e: png::EncodingError| e.to_string();
        encoder
            .add_text_chunk("Software".into(), "qov".into())
            .map_err(chunk)?;
        encoder
            .add_text_chunk(LAYOUT_KEYWORD.into(), layout_text(&layout, k))
            .map_err(chunk)?;
        let mut writer = encoder.write_header().map_err(chunk)?;
        writer.write_image_data(&small).map_err(chunk)?;
        writer.finish().map_err(chunk)?;
    }
    Ok(Rendered { bytes })
}

/// Averages `n` x `n` blocks of an RGB image `w` x `h`.
fn downsample(rgb: &[u8], w: usize, h: usize, n: usize) -> Vec<u8> {
    let (ow, oh) = (w / n, h / n);
    let mut out = vec![0u8; ow * oh * 3];
    let area = (n * n) as u32;
    for y in 0..oh {
        for x in 0..ow {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..n {
                    let row = (y * n + dy) * w;
                    for dx in 0..n {
                        sum += u32::from(rgb[(row + x * n + dx) * 3 + c]);
                    }
                }
                out[(y * ow + x) * 3 + c] = ((sum + area / 2) / area) as u8;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsampling_averages_blocks() {
        // 2x2 image: white, black, white, black -> one mid-grey pixel.
        let img = [255, 255, 255, 0, 0, 0, 255, 255, 255, 0, 0, 0];
        assert_eq!(downsample(&img, 2, 2, 2), vec![128, 128, 128]);
    }
}
