//! Drawing plumbing shared by the strip chart and the X-Y plot: the pen
//! palette, text placement with the embedded font, the in-memory RGB canvas
//! and PNG encoding. The recorder runs after a simulation and before the CLI;
//! nothing here knows about patches or runs, only pixels.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::{ensure_font, FAMILY};
use crate::RecorderError;

/// The canvas every chart is drawn on: a plotters area over an RGB buffer.
pub(crate) type Canvas<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// Pen inks. Dark and well separated in hue so six stacked lanes (and six
/// X-Y curves) stay distinguishable on cream paper and in greyscale copies.
/// Red is deliberately absent: it is reserved for the over-range marks.
pub(crate) const PENS: [RGBColor; 8] = [
    RGBColor(0, 48, 150),   // blue-black ink
    RGBColor(0, 110, 50),   // green
    RGBColor(115, 30, 150), // violet
    RGBColor(20, 20, 20),   // black
    RGBColor(0, 112, 125),  // teal
    RGBColor(140, 72, 0),   // brown
    RGBColor(80, 80, 175),  // slate blue
    RGBColor(95, 95, 0),    // olive
];

pub(crate) fn pen(i: usize) -> RGBColor {
    PENS[i % PENS.len()]
}

pub(crate) const INK: RGBColor = RGBColor(30, 30, 30);
pub(crate) const INK_SOFT: RGBColor = RGBColor(85, 85, 85);
pub(crate) const ALARM_RED: RGBColor = RGBColor(210, 20, 20);

/// Converts any plotters drawing error into our in-memory render error.
pub(crate) fn plot_err<E: std::fmt::Display>(e: E) -> RecorderError {
    RecorderError::Render {
        message: e.to_string(),
    }
}

/// Allocates the RGB buffer and runs `draw` on a canvas over it. The font is
/// registered first so no drawing code can reach plotters without it.
pub(crate) fn render_rgb(
    width: u32,
    height: u32,
    draw: impl FnOnce(&Canvas) -> Result<(), RecorderError>,
) -> Result<Vec<u8>, RecorderError> {
    ensure_font().map_err(|message| RecorderError::Render { message })?;
    if width == 0 || height == 0 {
        return Err(RecorderError::Render {
            message: format!("image size {width}x{height} has no pixels"),
        });
    }
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(plot_err)?;
    }
    Ok(buf)
}

/// Encodes a packed RGB8 buffer (as returned by the render functions) to PNG
/// bytes, so callers can write the image atomically themselves.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, RecorderError> {
    use image::ImageEncoder;
    if rgb.len() != width as usize * height as usize * 3 {
        return Err(RecorderError::Render {
            message: format!(
                "RGB buffer has {} bytes, expected {} for {width}x{height}",
                rgb.len(),
                width as usize * height as usize * 3
            ),
        });
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, width, height, image::ColorType::Rgb8)
        .map_err(plot_err)?;
    Ok(out)
}

/// Text style in the embedded font.
pub(crate) fn style(size: f64, color: &RGBColor) -> TextStyle<'_> {
    TextStyle::from((FAMILY, size).into_font())
        .color(color)
        .pos(Pos::new(HPos::Left, VPos::Top))
}

/// Fraction of the font size between the top of capitals and the baseline
/// (DejaVu Sans cap height is ~0.73 em).
const CAP: f64 = 0.73;

/// Draws `text` so that the top of its capital letters sits at `cap_top`,
/// aligned left, centred or right on `x`.
///
/// plotters' ab_glyph path puts the baseline half a font size below the
/// anchor regardless of the anchor's vertical setting, so we place text by
/// its cap line ourselves; that keeps labels aligned to grid lines exactly.
pub(crate) fn put_text(
    area: &Canvas,
    text: &str,
    x: i32,
    cap_top: f64,
    size: f64,
    color: &RGBColor,
    h: HPos,
) -> Result<(), RecorderError> {
    if text.is_empty() {
        return Ok(());
    }
    let st = style(size, color);
    let w = text_width(area, text, size)?;
    let x = match h {
        HPos::Left => x,
        HPos::Center => x - w / 2,
        HPos::Right => x - w,
    };
    let y = cap_top + CAP * size - size / 2.0;
    area.draw(&Text::new(text.to_string(), (x, y.round() as i32), st))
        .map_err(plot_err)
}

/// Draws `text` with its capitals vertically centred on `y_mid`.
pub(crate) fn put_text_mid(
    area: &Canvas,
    text: &str,
    x: i32,
    y_mid: f64,
    size: f64,
    color: &RGBColor,
    h: HPos,
) -> Result<(), RecorderError> {
    put_text(area, text, x, y_mid - CAP * size / 2.0, size, color, h)
}

/// Cap height of text drawn at `size`, for stacking lines.
pub(crate) fn cap_height(size: f64) -> f64 {
    CAP * size
}

pub(crate) fn text_width(area: &Canvas, text: &str, size: f64) -> Result<i32, RecorderError> {
    let (w, _) = area
        .estimate_text_size(text, &style(size, &INK))
        .map_err(plot_err)?;
    Ok(w as i32)
}

/// Fits a label into `max_w` pixels: one line at `size` if possible, else
/// (when `wrap` allows) word-wrapped into two lines, shrinking step by step
/// down to `min_size`, and as a last resort cut with an ellipsis. Returns
/// the lines and the size chosen.
pub(crate) fn fit_label(
    area: &Canvas,
    text: &str,
    max_w: i32,
    size: f64,
    min_size: f64,
    wrap: bool,
) -> Result<(Vec<String>, f64), RecorderError> {
    let mut s = size;
    while s >= min_size {
        if text_width(area, text, s)? <= max_w {
            return Ok((vec![text.to_string()], s));
        }
        if wrap {
            if let Some(lines) = wrap_two(area, text, max_w, s)? {
                return Ok((lines, s));
            }
        }
        s -= 1.0;
    }
    let s = min_size;
    let mut cut: String = text.to_string();
    while !cut.is_empty() && text_width(area, &format!("{cut}…"), s)? > max_w {
        cut.pop();
    }
    Ok((vec![format!("{}…", cut.trim_end())], s))
}

fn wrap_two(
    area: &Canvas,
    text: &str,
    max_w: i32,
    size: f64,
) -> Result<Option<Vec<String>>, RecorderError> {
    let words: Vec<&str> = text.split_whitespace().collect();
    // Prefer the split whose longer line is shortest: balanced lines read
    // better than a long first line and a stub.
    let mut best: Option<(i32, Vec<String>)> = None;
    for k in 1..words.len() {
        let a = words[..k].join(" ");
        let b = words[k..].join(" ");
        let wa = text_width(area, &a, size)?;
        let wb = text_width(area, &b, size)?;
        let worst = wa.max(wb);
        if worst <= max_w && best.as_ref().is_none_or(|(w, _)| worst < *w) {
            best = Some((worst, vec![a, b]));
        }
    }
    Ok(best.map(|(_, l)| l))
}

/// A one-pixel line between two points.
pub(crate) fn line(
    area: &Canvas,
    a: (i32, i32),
    b: (i32, i32),
    color: &RGBColor,
    width: u32,
) -> Result<(), RecorderError> {
    area.draw(&PathElement::new(
        vec![a, b],
        ShapeStyle::from(color).stroke_width(width),
    ))
    .map_err(plot_err)
}

/// A filled axis-aligned rectangle, corners inclusive.
pub(crate) fn fill_rect(
    area: &Canvas,
    a: (i32, i32),
    b: (i32, i32),
    color: &RGBColor,
) -> Result<(), RecorderError> {
    area.draw(&Rectangle::new([a, b], color.filled()))
        .map_err(plot_err)
}
