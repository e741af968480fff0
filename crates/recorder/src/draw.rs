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
    let (base, marks) = split_marks(text);
    let st = style(size, color);
    let w = text_width(area, &base, size)?;
    let x = match h {
        HPos::Left => x,
        HPos::Center => x - w / 2,
        HPos::Right => x - w,
    };
    let y = cap_top + CAP * size - size / 2.0;
    area.draw(&Text::new(base.clone(), (x, y.round() as i32), st))
        .map_err(plot_err)?;
    for (at, mark) in marks {
        draw_mark(area, &base, at, mark, x, cap_top, size, color)?;
    }
    Ok(())
}

/// A combining accent the recorder draws itself: the font's own mark glyph
/// comes out beside its letter, not over it (so t̄ read as "t¯").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mark {
    /// U+0304 macron, U+0305 overline: t̄, x̄.
    Bar,
    /// U+0307 dot above: ẋ written with a combining dot.
    Dot,
    /// U+0308 diaeresis: η̈.
    TwoDots,
}

/// `text` without the accents [`Mark`] knows, and each one with the index
/// (in chars of the returned text) of the letter it sits on.
fn split_marks(text: &str) -> (String, Vec<(usize, Mark)>) {
    let mut base = String::with_capacity(text.len());
    let mut marks = Vec::new();
    let mut n = 0usize;
    for c in text.chars() {
        let mark = match c {
            '\u{0304}' | '\u{0305}' => Some(Mark::Bar),
            '\u{0307}' => Some(Mark::Dot),
            '\u{0308}' => Some(Mark::TwoDots),
            _ => None,
        };
        match mark {
            Some(m) if n > 0 => marks.push((n - 1, m)),
            _ => {
                base.push(c);
                n += 1;
            }
        }
    }
    (base, marks)
}

/// Draws `mark` over the `at`-th char of `base`, drawn from `x`.
#[allow(clippy::too_many_arguments)]
fn draw_mark(
    area: &Canvas,
    base: &str,
    at: usize,
    mark: Mark,
    x: i32,
    cap_top: f64,
    size: f64,
    color: &RGBColor,
) -> Result<(), RecorderError> {
    let before: String = base.chars().take(at).collect();
    let upto: String = base.chars().take(at + 1).collect();
    let x0 = x + text_width(area, &before, size)?;
    let x1 = x + text_width(area, &upto, size)?;
    // Just above the letter: its x-height for a short lower-case letter,
    // the cap line for a capital or a letter with an ascender.
    let letter = base.chars().nth(at).unwrap_or('x');
    let short = letter.is_lowercase() && !"bdfhklt".contains(letter);
    let top = if short {
        cap_top + (CAP - 0.56) * size
    } else {
        cap_top + 0.04 * size
    };
    let y = (top - 0.1 * size).round() as i32;
    let t = ((size / 14.0).round() as i32).max(1);
    let inset = ((x1 - x0) as f64 * 0.12).round() as i32;
    let mid = (x0 + x1) / 2;
    // plotters fills a rectangle's pixels up to, not including, its far
    // corner: a w × h box from (x, y).
    let dot = |x: i32, y: i32, w: i32, h: i32| fill_rect(area, (x, y), (x + w, y + h), color);
    match mark {
        Mark::Bar => dot(x0 + inset, y - t, (x1 - x0 - 2 * inset).max(1), t),
        Mark::Dot => dot(mid - t, y - 2 * t, 2 * t, 2 * t),
        Mark::TwoDots => {
            let d = ((x1 - x0) / 4).max(t + 1);
            dot(mid - d - t, y - 2 * t, 2 * t, 2 * t)?;
            dot(mid + d - t, y - 2 * t, 2 * t, 2 * t)
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combining_accents_are_split_off_their_letter() {
        let (b, m) = split_marks("t\u{0304} = t₂ − t₁, η\u{0308}");
        assert_eq!(b, "t = t₂ − t₁, η");
        assert_eq!(m, [(0, Mark::Bar), (13, Mark::TwoDots)]);
        // A mark with no letter before it is kept as text.
        assert_eq!(split_marks("\u{0304}x").0, "\u{0304}x");
    }

    /// Rows of `text` drawn at 14 px (cap line at y = 10) that hold ink.
    fn inked_rows(text: &str) -> Vec<usize> {
        let (w, h) = (40usize, 30usize);
        let buf = render_rgb(w as u32, h as u32, |a| {
            a.fill(&WHITE).map_err(plot_err)?;
            put_text(a, text, 5, 10.0, 14.0, &INK, HPos::Left)
        })
        .unwrap();
        (0..h)
            .filter(|y| (0..w).any(|x| buf[3 * (y * w + x)] < 128))
            .collect()
    }

    #[test]
    fn a_macron_is_drawn_over_its_letter() {
        let plain = inked_rows("t");
        let barred = inked_rows("t\u{0304}");
        let top = plain[0];
        let above: Vec<_> = barred.iter().filter(|&&y| y < top).collect();
        assert!(!above.is_empty(), "no bar over t: {barred:?} vs {plain:?}");
        assert!(
            top - *above[0] <= 5,
            "the bar floats: rows {above:?}, t from {top}"
        );
        // and it is not beside the letter, as the font's own glyph was
        assert!(barred.iter().filter(|&&y| y >= top).eq(plain.iter()));
    }
}
