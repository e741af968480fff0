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
///
/// The encoder is written for charts, which are mostly flat paper, ruled
/// lines and thin traces: each row is filtered with Up (the difference from
/// the row above) or Sub (from the pixel to the left), whichever leaves more
/// zero bytes, and the filtered rows are compressed by `fdeflate`, whose
/// fixed code is built for long runs of zeros. On Figure 16's strip chart
/// that is a fifth of the instructions of the `png` crate's adaptive filter
/// (which tries five filters on every row) at a similar file size
/// (docs/performance.md, "Whole process").
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, RecorderError> {
    encode_png_in_place(&mut rgb.to_vec(), width, height)
}

/// [`encode_png`], filtering the rows in `rgb` itself (which is left
/// filtered): the charts are several megabytes, and a second buffer of that
/// size costs more in page faults than the filter costs in work.
pub(crate) fn encode_png_in_place(
    rgb: &mut [u8],
    width: u32,
    height: u32,
) -> Result<Vec<u8>, RecorderError> {
    let (w, h) = (width as usize, height as usize);
    if rgb.len() != w * h * 3 {
        return Err(RecorderError::Render {
            message: format!(
                "RGB buffer has {} bytes, expected {} for {width}x{height}",
                rgb.len(),
                w * h * 3
            ),
        });
    }
    if w == 0 || h == 0 {
        return Err(RecorderError::Render {
            message: format!("image size {width}x{height} has no pixels"),
        });
    }
    let stride = w * 3;
    // Bottom up, so that the row above is still unfiltered when a row is.
    let mut kinds = vec![0u8; h];
    let mut copy = vec![0u8; stride];
    for y in (0..h).rev() {
        let (upper, lower) = rgb.split_at_mut(y * stride);
        let row = &mut lower[..stride];
        let above: &[u8] = if y == 0 {
            &[]
        } else {
            &upper[(y - 1) * stride..]
        };
        let same_up = if y == 0 {
            row.iter().filter(|&&b| b == 0).count()
        } else {
            same(row, above)
        };
        let same_left =
            same(&row[3..], &row[..stride - 3]) + row[..3].iter().filter(|&&b| b == 0).count();
        if same_up >= same_left {
            kinds[y] = 2;
            if y > 0 {
                copy.copy_from_slice(row);
                difference(row, &copy, above);
            }
        } else {
            kinds[y] = 1;
            copy.copy_from_slice(row);
            difference(&mut row[3..], &copy[3..], &copy[..stride - 3]);
        }
    }
    let deflate = |rgb: &[u8]| -> std::io::Result<Vec<u8>> {
        let mut z = fdeflate::Compressor::new(Vec::with_capacity(rgb.len() / 16))?;
        for (kind, row) in kinds.iter().zip(rgb.chunks_exact(stride)) {
            z.write_data(std::slice::from_ref(kind))?;
            z.write_data(row)?;
        }
        z.finish()
    };
    let idat = deflate(rgb).map_err(plot_err)?;
    let mut out = Vec::with_capacity(idat.len() + 64);
    out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    // 8 bits per sample, colour type 2 (RGB), deflate, adaptive filtering, no interlace.
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr)?;
    chunk(&mut out, b"IDAT", &idat)?;
    chunk(&mut out, b"IEND", &[])?;
    Ok(out)
}

/// How many bytes of `a` equal those of `b`, 32 at a time (so that the
/// compiler keeps it in vector registers).
fn same(a: &[u8], b: &[u8]) -> usize {
    let (ca, cb) = (a.chunks_exact(32), b.chunks_exact(32));
    let tail: usize = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .filter(|(x, y)| x == y)
        .count();
    ca.zip(cb)
        .map(|(x, y)| {
            let mut n = 0u8;
            for i in 0..32 {
                n += (x[i] == y[i]) as u8;
            }
            n as usize
        })
        .sum::<usize>()
        + tail
}

/// `out = a − b`, bytewise modulo 256 (a PNG filter).
fn difference(out: &mut [u8], a: &[u8], b: &[u8]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x.wrapping_sub(*y);
    }
}

/// One PNG chunk: length, type, data, CRC of type and data.
fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) -> Result<(), RecorderError> {
    let len = u32::try_from(data.len()).map_err(|_| RecorderError::Render {
        message: format!(
            "a PNG chunk of {} bytes is over the format's 4 GiB",
            data.len()
        ),
    })?;
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let mut crc = crc32fast::Hasher::new();
    crc.update(kind);
    crc.update(data);
    out.extend_from_slice(&crc.finalize().to_be_bytes());
    Ok(())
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

    /// The encoder's PNG decodes, with an independent decoder, to the very
    /// pixels it was given: flat areas, rules, a gradient and noise, so that
    /// both filters and the first row and column are exercised.
    #[test]
    fn png_round_trips_through_an_independent_decoder() {
        for (w, h) in [(1u32, 1u32), (2, 3), (97, 41), (300, 200)] {
            let mut rgb = vec![0u8; (w * h * 3) as usize];
            let mut x: u32 = 12345;
            for (i, px) in rgb.chunks_mut(3).enumerate() {
                let (c, r) = (i as u32 % w, i as u32 / w);
                x = x.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                let v: [u8; 3] = if r % 7 == 0 {
                    [216, 170, 130]
                } else if c % 11 == 0 {
                    [(r * 3) as u8, 10, 200]
                } else if (c + r) % 13 < 2 {
                    [(x >> 16) as u8, (x >> 8) as u8, x as u8]
                } else {
                    [254, 250, 236]
                };
                px.copy_from_slice(&v);
            }
            let png = encode_png(&rgb, w, h).unwrap();
            let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
                .unwrap_or_else(|e| panic!("{w}x{h}: {e}"))
                .to_rgb8();
            assert_eq!((img.width(), img.height()), (w, h));
            assert!(img.as_raw() == &rgb, "{w}x{h}: decoded pixels differ");
        }
        assert!(encode_png(&[], 0, 0).is_err());
        assert!(encode_png(&[0; 5], 1, 2).is_err());
    }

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
