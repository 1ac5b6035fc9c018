//! Short text labels drawn into a [`Pixmap`] with a built-in 5×7 bitmap font.
//!
//! Comparison figures need a word or two beside each row ("simulate", "linear", ...); a
//! font crate and a font file would be a large dependency for that, and anti-aliased text
//! would add colours to every GIF palette. The glyphs here are the classic 5×7 LCD font for
//! printable ASCII (32..=126) plus a few symbols (`° × ± ·`); any other character is drawn as a
//! hollow box. Text is scaled by an integer factor, drawn in one opaque colour without
//! anti-aliasing (so output pixels depend only on the input), and clipped to the pixmap.

use tiny_skia::{ColorU8, Pixmap};

/// Glyph width in font pixels (at scale 1).
pub const GLYPH_WIDTH: u32 = 5;
/// Glyph height in font pixels (at scale 1).
pub const GLYPH_HEIGHT: u32 = 7;
/// Horizontal distance from one glyph to the next in font pixels: the glyph and one blank
/// column.
pub const ADVANCE: u32 = GLYPH_WIDTH + 1;

/// One glyph as five columns, left to right; bit `r` of a column (least significant first) is
/// the pixel in row `r`, counted from the top.
type Glyph = [u8; 5];

/// The glyph drawn for characters the font lacks: a hollow box the size of a capital.
const MISSING: Glyph = [0x7F, 0x41, 0x41, 0x41, 0x7F];

/// Glyphs of ASCII 32 (space) to 126 (`~`), in order.
const ASCII: [Glyph; 95] = [
    [0x00, 0x00, 0x00, 0x00, 0x00], // ' '
    [0x00, 0x00, 0x5F, 0x00, 0x00], // !
    [0x00, 0x07, 0x00, 0x07, 0x00], // "
    [0x14, 0x7F, 0x14, 0x7F, 0x14], // #
    [0x24, 0x2A, 0x7F, 0x2A, 0x12], // $
    [0x23, 0x13, 0x08, 0x64, 0x62], // %
    [0x36, 0x49, 0x55, 0x22, 0x50], // &
    [0x00, 0x05, 0x03, 0x00, 0x00], // '
    [0x00, 0x1C, 0x22, 0x41, 0x00], // (
    [0x00, 0x41, 0x22, 0x1C, 0x00], // )
    [0x14, 0x08, 0x3E, 0x08, 0x14], // *
    [0x08, 0x08, 0x3E, 0x08, 0x08], // +
    [0x00, 0x50, 0x30, 0x00, 0x00], // ,
    [0x08, 0x08, 0x08, 0x08, 0x08], // -
    [0x00, 0x60, 0x60, 0x00, 0x00], // .
    [0x20, 0x10, 0x08, 0x04, 0x02], // /
    [0x3E, 0x51, 0x49, 0x45, 0x3E], // 0
    [0x00, 0x42, 0x7F, 0x40, 0x00], // 1
    [0x42, 0x61, 0x51, 0x49, 0x46], // 2
    [0x21, 0x41, 0x45, 0x4B, 0x31], // 3
    [0x18, 0x14, 0x12, 0x7F, 0x10], // 4
    [0x27, 0x45, 0x45, 0x45, 0x39], // 5
    [0x3C, 0x4A, 0x49, 0x49, 0x30], // 6
    [0x01, 0x71, 0x09, 0x05, 0x03], // 7
    [0x36, 0x49, 0x49, 0x49, 0x36], // 8
    [0x06, 0x49, 0x49, 0x29, 0x1E], // 9
    [0x00, 0x36, 0x36, 0x00, 0x00], // :
    [0x00, 0x56, 0x36, 0x00, 0x00], // ;
    [0x08, 0x14, 0x22, 0x41, 0x00], // <
    [0x14, 0x14, 0x14, 0x14, 0x14], // =
    [0x00, 0x41, 0x22, 0x14, 0x08], // >
    [0x02, 0x01, 0x51, 0x09, 0x06], // ?
    [0x32, 0x49, 0x79, 0x41, 0x3E], // @
    [0x7E, 0x11, 0x11, 0x11, 0x7E], // A
    [0x7F, 0x49, 0x49, 0x49, 0x36], // B
    [0x3E, 0x41, 0x41, 0x41, 0x22], // C
    [0x7F, 0x41, 0x41, 0x22, 0x1C], // D
    [0x7F, 0x49, 0x49, 0x49, 0x41], // E
    [0x7F, 0x09, 0x09, 0x09, 0x01], // F
    [0x3E, 0x41, 0x49, 0x49, 0x7A], // G
    [0x7F, 0x08, 0x08, 0x08, 0x7F], // H
    [0x00, 0x41, 0x7F, 0x41, 0x00], // I
    [0x20, 0x40, 0x41, 0x3F, 0x01], // J
    [0x7F, 0x08, 0x14, 0x22, 0x41], // K
    [0x7F, 0x40, 0x40, 0x40, 0x40], // L
    [0x7F, 0x02, 0x0C, 0x02, 0x7F], // M
    [0x7F, 0x04, 0x08, 0x10, 0x7F], // N
    [0x3E, 0x41, 0x41, 0x41, 0x3E], // O
    [0x7F, 0x09, 0x09, 0x09, 0x06], // P
    [0x3E, 0x41, 0x51, 0x21, 0x5E], // Q
    [0x7F, 0x09, 0x19, 0x29, 0x46], // R
    [0x46, 0x49, 0x49, 0x49, 0x31], // S
    [0x01, 0x01, 0x7F, 0x01, 0x01], // T
    [0x3F, 0x40, 0x40, 0x40, 0x3F], // U
    [0x1F, 0x20, 0x40, 0x20, 0x1F], // V
    [0x3F, 0x40, 0x38, 0x40, 0x3F], // W
    [0x63, 0x14, 0x08, 0x14, 0x63], // X
    [0x07, 0x08, 0x70, 0x08, 0x07], // Y
    [0x61, 0x51, 0x49, 0x45, 0x43], // Z
    [0x00, 0x7F, 0x41, 0x41, 0x00], // [
    [0x02, 0x04, 0x08, 0x10, 0x20], // \
    [0x00, 0x41, 0x41, 0x7F, 0x00], // ]
    [0x04, 0x02, 0x01, 0x02, 0x04], // ^
    [0x40, 0x40, 0x40, 0x40, 0x40], // _
    [0x00, 0x01, 0x02, 0x04, 0x00], // `
    [0x20, 0x54, 0x54, 0x54, 0x78], // a
    [0x7F, 0x48, 0x44, 0x44, 0x38], // b
    [0x38, 0x44, 0x44, 0x44, 0x20], // c
    [0x38, 0x44, 0x44, 0x48, 0x7F], // d
    [0x38, 0x54, 0x54, 0x54, 0x18], // e
    [0x08, 0x7E, 0x09, 0x01, 0x02], // f
    [0x08, 0x54, 0x54, 0x54, 0x3C], // g
    [0x7F, 0x08, 0x04, 0x04, 0x78], // h
    [0x00, 0x44, 0x7D, 0x40, 0x00], // i
    [0x20, 0x40, 0x44, 0x3D, 0x00], // j
    [0x7F, 0x10, 0x28, 0x44, 0x00], // k
    [0x00, 0x41, 0x7F, 0x40, 0x00], // l
    [0x7C, 0x04, 0x18, 0x04, 0x78], // m
    [0x7C, 0x08, 0x04, 0x04, 0x78], // n
    [0x38, 0x44, 0x44, 0x44, 0x38], // o
    [0x7C, 0x14, 0x14, 0x14, 0x08], // p
    [0x08, 0x14, 0x14, 0x18, 0x7C], // q
    [0x7C, 0x08, 0x04, 0x04, 0x08], // r
    [0x48, 0x54, 0x54, 0x54, 0x20], // s
    [0x04, 0x3F, 0x44, 0x40, 0x20], // t
    [0x3C, 0x40, 0x40, 0x20, 0x7C], // u
    [0x1C, 0x20, 0x40, 0x20, 0x1C], // v
    [0x3C, 0x40, 0x30, 0x40, 0x3C], // w
    [0x44, 0x28, 0x10, 0x28, 0x44], // x
    [0x0C, 0x50, 0x50, 0x50, 0x3C], // y
    [0x44, 0x64, 0x54, 0x4C, 0x44], // z
    [0x00, 0x08, 0x36, 0x41, 0x00], // {
    [0x00, 0x00, 0x7F, 0x00, 0x00], // |
    [0x00, 0x41, 0x36, 0x08, 0x00], // }
    [0x08, 0x04, 0x08, 0x10, 0x08], // ~
];

/// The glyph of `c` (the hollow box for characters the font lacks).
fn glyph(c: char) -> Glyph {
    match c {
        ' '..='~' => ASCII[c as usize - ' ' as usize],
        '°' => [0x00, 0x06, 0x09, 0x09, 0x06],
        '×' => [0x22, 0x14, 0x08, 0x14, 0x22],
        '±' => [0x44, 0x44, 0x5F, 0x44, 0x44],
        '·' => [0x00, 0x00, 0x08, 0x00, 0x00],
        _ => MISSING,
    }
}

/// The width in pixels of `text` drawn at `scale` (one glyph advance per character, without
/// the blank column after the last); saturates instead of overflowing.
pub fn text_width(text: &str, scale: u32) -> u32 {
    let chars = u32::try_from(text.chars().count()).unwrap_or(u32::MAX);
    if chars == 0 {
        return 0;
    }
    chars
        .saturating_mul(ADVANCE)
        .saturating_sub(1)
        .saturating_mul(scale)
}

/// The height in pixels of a line of text drawn at `scale`.
pub fn text_height(scale: u32) -> u32 {
    GLYPH_HEIGHT.saturating_mul(scale)
}

/// Draws one line of `text` with its top-left corner at (`x`, `y`), each font pixel a
/// `scale × scale` square of opaque `rgb`; whatever falls outside the pixmap is skipped.
pub fn draw_text(pixmap: &mut Pixmap, text: &str, x: i32, y: i32, scale: u32, rgb: [u8; 3]) {
    if scale == 0 {
        return;
    }
    let (width, height) = (i64::from(pixmap.width()), i64::from(pixmap.height()));
    let s = i64::from(scale);
    let (x, y) = (i64::from(x), i64::from(y));
    // Opaque, so the premultiplied colour is the colour itself.
    let ink = ColorU8::from_rgba(rgb[0], rgb[1], rgb[2], 255).premultiply();
    let pixels = pixmap.pixels_mut();
    for (i, c) in text.chars().enumerate() {
        let left = x + i as i64 * i64::from(ADVANCE) * s;
        if left >= width {
            break; // this glyph and all after it are right of the pixmap
        }
        if left + i64::from(GLYPH_WIDTH) * s <= 0 {
            continue;
        }
        for (col, bits) in glyph(c).into_iter().enumerate() {
            for row in 0..GLYPH_HEIGHT as i64 {
                if bits & (1 << row) == 0 {
                    continue;
                }
                // The font pixel's square, clipped to the pixmap.
                let x0 = (left + col as i64 * s).clamp(0, width);
                let x1 = (left + (col as i64 + 1) * s).clamp(0, width);
                let y0 = (y + row * s).clamp(0, height);
                let y1 = (y + (row + 1) * s).clamp(0, height);
                for py in y0..y1 {
                    let start = (py * width) as usize;
                    pixels[start + x0 as usize..start + x1 as usize].fill(ink);
                }
            }
        }
    }
}

/// The tag of a frame at time `t`: `t=1.30` (two decimals).
pub fn time_tag(t: f64) -> String {
    format!("t={t:.2}")
}

/// The font scale of a corner tag on an image `height` pixels tall: 1 below 256 pixels (strip
/// cells), 2 below 512, and so on.
pub fn tag_scale(height: u32) -> u32 {
    (height / 256).max(1)
}

/// Draws `text` in the top-left corner of `pixmap`, inset by one font pixel, at
/// [`tag_scale`]: the mark of an extrapolated frame (docs/conventions.md §2).
pub fn draw_corner_tag(pixmap: &mut Pixmap, text: &str, rgb: [u8; 3]) {
    let scale = tag_scale(pixmap.height());
    let inset = i32::try_from(2 * scale).unwrap_or(i32::MAX);
    draw_text(pixmap, text, inset, inset, scale, rgb);
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [u8; 3] = [255, 255, 255];
    const RED: [u8; 3] = [200, 0, 0];

    fn canvas(w: u32, h: u32) -> Pixmap {
        let mut p = Pixmap::new(w, h).expect("size");
        p.fill(tiny_skia::Color::WHITE);
        p
    }

    /// The (x, y) of every pixel that is not white.
    fn ink(p: &Pixmap) -> Vec<(u32, u32)> {
        let w = p.width();
        p.pixels()
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                let c = c.demultiply();
                [c.red(), c.green(), c.blue()] != WHITE
            })
            .map(|(i, _)| (i as u32 % w, i as u32 / w))
            .collect()
    }

    #[test]
    fn capital_i_has_exactly_its_pixels() {
        let mut p = canvas(20, 12);
        draw_text(&mut p, "I", 3, 2, 1, RED);
        // a bar across the top and bottom rows of columns 1..=3, a stem down column 2
        let mut expected: Vec<(u32, u32)> = Vec::new();
        for y in 0..7 {
            for x in 0..5 {
                let bar = (y == 0 || y == 6) && (1..=3).contains(&x);
                if bar || x == 2 {
                    expected.push((3 + x, 2 + y));
                }
            }
        }
        expected.sort_by_key(|&(x, y)| (y, x));
        assert_eq!(ink(&p), expected);
        let c = p.pixel(5, 5).expect("inside").demultiply();
        assert_eq!([c.red(), c.green(), c.blue(), c.alpha()], [200, 0, 0, 255]);
    }

    #[test]
    fn scaled_dash_is_one_solid_block() {
        let mut p = canvas(30, 30);
        draw_text(&mut p, "-", 4, 1, 3, RED);
        // the middle row (3) of all five columns, each font pixel 3×3
        let mut expected: Vec<(u32, u32)> = Vec::new();
        for y in 1 + 9..1 + 12 {
            for x in 4..4 + 15 {
                expected.push((x, y));
            }
        }
        assert_eq!(ink(&p), expected);
    }

    #[test]
    fn width_matches_the_ink() {
        for (text, scale) in [("shape-only", 1), ("Linear t=0.5", 2), ("W", 3), ("MW", 1)] {
            let w = text_width(text, scale);
            let mut p = canvas(w + 20, text_height(scale) + 20);
            draw_text(&mut p, text, 10, 10, scale, RED);
            let pixels = ink(&p);
            assert!(!pixels.is_empty());
            let min_x = pixels.iter().map(|p| p.0).min().expect("ink");
            let max_x = pixels.iter().map(|p| p.0).max().expect("ink");
            let max_y = pixels.iter().map(|p| p.1).max().expect("ink");
            // These texts start and end with a glyph whose outer columns are inked.
            assert_eq!((min_x, max_x + 1 - min_x), (10, w), "{text}");
            assert!(max_y < 10 + text_height(scale));
        }
        assert_eq!(text_width("", 4), 0);
        assert_eq!(text_width("ab", 2), 2 * (2 * ADVANCE - 1));
        assert_eq!(text_width(&"x".repeat(1000), u32::MAX), u32::MAX);
    }

    #[test]
    fn different_strings_render_differently() {
        let render = |text: &str| {
            let mut p = canvas(80, 10);
            draw_text(&mut p, text, 1, 1, 1, RED);
            p
        };
        let a = render("simulate");
        assert_ne!(a.data(), render("linear").data());
        assert_ne!(a.data(), render("simulatf").data());
        assert_eq!(a.data(), render("simulate").data());
        // every printable ASCII character but space has ink, and no two look alike
        let glyphs: Vec<Vec<(u32, u32)>> =
            ('!'..='~').map(|c| ink(&render(&c.to_string()))).collect();
        for (i, g) in glyphs.iter().enumerate() {
            assert!(!g.is_empty(), "{:?} has no ink", char::from(b'!' + i as u8));
            for (j, h) in glyphs.iter().enumerate().skip(i + 1) {
                assert_ne!(g, h, "{i} and {j} look alike");
            }
        }
        assert!(ink(&render(" ")).is_empty());
    }

    #[test]
    fn unknown_characters_are_boxes() {
        let draw = |text: &str| {
            let mut p = canvas(10, 10);
            draw_text(&mut p, text, 0, 0, 1, RED);
            ink(&p)
        };
        let boxed = draw("\u{2603}");
        assert_eq!(boxed.len(), 2 * 7 + 3 * 2); // the outline of a 5 × 7 box
        assert_eq!(boxed, draw("\t"));
        assert_ne!(draw("°"), boxed);
    }

    #[test]
    fn text_off_the_edges_is_clipped() {
        let mut p = canvas(16, 9);
        for (x, y) in [
            (-7, -3),
            (12, 5),
            (-1000, 0),
            (0, 1000),
            (i32::MIN, i32::MIN),
            (i32::MAX, i32::MAX),
            (i32::MAX - 3, 0),
        ] {
            draw_text(&mut p, "Clip me: ()/+=°", x, y, 3, RED);
        }
        draw_text(&mut p, &"M".repeat(10_000), -5, -2, u32::MAX, RED);
        // Partly visible text draws exactly its visible part.
        let mut whole = canvas(40, 20);
        draw_text(&mut whole, "Hi", 10, 5, 2, RED);
        let mut cut = canvas(14, 9);
        draw_text(&mut cut, "Hi", -4, -1, 2, RED);
        let visible: Vec<(u32, u32)> = ink(&whole)
            .into_iter()
            .filter(|&(x, y)| (14..28).contains(&x) && (6..15).contains(&y))
            .map(|(x, y)| (x - 14, y - 6))
            .collect();
        assert!(!visible.is_empty());
        assert_eq!(ink(&cut), visible);
    }
}
