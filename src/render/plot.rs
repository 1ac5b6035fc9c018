//! The energy plot (`energy.png`): every weighted energy term, the total and the Procrustes
//! distance of a simulation log against iteration, on a base-10 log scale. A 3D log (terms
//! with a `volume`) also gets its volume term's line.
//!
//! Lines are anti-aliased tiny-skia strokes clipped to the plot area, one colour per series
//! (the total thicker, the Procrustes distance dashed); values ≤ 0 or non-finite leave a gap,
//! and a value with no drawable neighbour is drawn as a dot. A weighted term with no positive
//! finite value (e.g. 0 throughout because its weight is 0) is left out, legend included. The
//! y axis spans the data's positive values rounded out to whole decades (at least one, within
//! 1e-16..1e16) with a tick at each decade; the x axis is linear with a few round ticks. The
//! legend sits in a strip above the plot. All text goes through [`crate::render::label`], so the
//! pixels depend only on the input.
//!
//! An empty log (or one without any drawable value) still gives a valid picture: the axes, the
//! legend of the total and Procrustes distance, and the words "no data".

use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Mask, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash,
    Transform,
};

use crate::method::energy::TERMS;
use crate::record::log::LogRow;
use crate::record::terms::Terms;
use crate::render::label::{draw_text, text_height, text_width};

/// Default picture size (width, height) in pixels.
pub const DEFAULT_SIZE: (u32, u32) = (640, 400);

/// The largest side [`energy_plot`] draws.
pub const MAX_SIDE: u32 = crate::render::plane::MAX_SIDE;
/// The lowest decade the y axis reaches (1e-16).
pub const MIN_DECADE: i32 = -16;
/// The highest decade the y axis reaches (1e16).
pub const MAX_DECADE: i32 = 16;

/// Background colour.
const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Axis, frame and tick colour.
const AXIS: [u8; 3] = [110, 110, 110];
/// Text colour.
const TEXT: [u8; 3] = [60, 60, 60];
/// Decade grid line colour.
const GRID: [u8; 3] = [232, 232, 232];

/// Colour of the total line.
pub const TOTAL_COLOUR: [u8; 3] = [0, 0, 0];
/// Colour of the Procrustes distance.
pub const PROCRUSTES_COLOUR: [u8; 3] = [148, 103, 189];

/// What a series plots.
#[derive(Clone, Copy)]
enum Quantity {
    /// A weighted energy term, from the registry ([`crate::method::energy::TERMS`]); 0 where
    /// it does not apply.
    Term(fn(&Terms) -> Option<f64>),
    /// The Procrustes distance.
    Procrustes,
    /// The total energy.
    Total,
}

/// One plotted quantity.
struct Series {
    /// Legend name.
    name: &'static str,
    /// Line colour.
    colour: [u8; 3],
    /// Line width at text scale 1.
    width: f32,
    /// Whether the line is dashed.
    dashed: bool,
    /// Whether it is drawn even without drawable values.
    always: bool,
    /// What it plots.
    quantity: Quantity,
}

impl Series {
    /// The value of a row.
    fn value(&self, r: &LogRow) -> f64 {
        match self.quantity {
            Quantity::Term(f) => f(&r.terms).unwrap_or(0.0),
            Quantity::Procrustes => r.procrustes,
            Quantity::Total => r.terms.total,
        }
    }
}

/// Every series in drawing order: the registry's terms, the Procrustes distance, and the total
/// last, on top. The legend lists the total first, then the terms, then the Procrustes
/// distance.
fn all_series() -> Vec<Series> {
    let terms = TERMS.iter().map(|t| Series {
        name: t.label,
        colour: t.colour,
        width: 1.5,
        dashed: false,
        always: false,
        quantity: Quantity::Term(t.value),
    });
    terms
        .chain([
            Series {
                name: "procrustes",
                colour: PROCRUSTES_COLOUR,
                width: 1.5,
                dashed: true,
                always: true,
                quantity: Quantity::Procrustes,
            },
            Series {
                name: "total",
                colour: TOTAL_COLOUR,
                width: 2.5,
                dashed: false,
                always: true,
                quantity: Quantity::Total,
            },
        ])
        .collect()
}

/// A series' place in the legend: the total, the terms in the registry's order, the
/// Procrustes distance.
fn legend_rank(name: &str) -> usize {
    match name {
        "total" => 0,
        "procrustes" => TERMS.len() + 1,
        _ => TERMS
            .iter()
            .position(|t| t.label == name)
            .map_or(TERMS.len() + 2, |k| k + 1),
    }
}

/// Whether `v` can be drawn on a log scale.
fn drawable(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// A paint of one opaque colour.
fn paint(rgb: [u8; 3], anti_alias: bool) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    p.anti_alias = anti_alias;
    p
}

/// Where things go in the picture (pixels).
#[derive(Clone, Copy, Debug)]
struct Layout {
    /// Text scale.
    scale: u32,
    /// Plot area left edge.
    left: f32,
    /// Plot area top edge.
    top: f32,
    /// Plot area width.
    width: f32,
    /// Plot area height.
    height: f32,
}

/// The y range in decades and the x range in iterations.
#[derive(Clone, Copy, Debug)]
struct Ranges {
    /// Lowest decade (bottom of the plot).
    y_lo: i32,
    /// Highest decade (top of the plot).
    y_hi: i32,
    /// Iteration at the left edge.
    x_lo: f64,
    /// Iteration at the right edge.
    x_hi: f64,
}

impl Ranges {
    /// The ranges covering every drawable value of `series` in `log`.
    fn of(log: &[LogRow], series: &[&Series]) -> Ranges {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in series {
            for v in log.iter().map(|r| s.value(r)).filter(|&v| drawable(v)) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let (y_lo, y_hi) = if lo <= hi {
            // log10 of a positive finite f64 lies within ±324, so the casts are exact.
            // A hair of slack keeps an exact decade (log10 a rounding error off) its own end.
            let a = ((lo.log10() + 1e-9).floor() as i32).clamp(MIN_DECADE, MAX_DECADE - 1);
            let b = ((hi.log10() - 1e-9).ceil() as i32).clamp(a + 1, MAX_DECADE);
            (a, b)
        } else {
            (-1, 0)
        };
        let first = log.iter().map(|r| r.iteration).min();
        let last = log.iter().map(|r| r.iteration).max();
        let (mut x_lo, mut x_hi) = match (first, last) {
            (Some(a), Some(b)) if a < b => (a as f64, b as f64),
            (Some(a), _) => (a as f64 - 1.0, a as f64 + 1.0),
            _ => (0.0, 1.0),
        };
        if x_hi <= x_lo {
            // Iterations so large that ±1 vanishes in f64.
            (x_lo, x_hi) = (x_lo * (1.0 - 1e-9), x_hi * (1.0 + 1e-9));
        }
        Ranges {
            y_lo,
            y_hi,
            x_lo,
            x_hi,
        }
    }
}

impl Layout {
    /// Pixel x of an iteration.
    fn x(&self, r: &Ranges, iteration: f64) -> f32 {
        let t = (iteration - r.x_lo) / (r.x_hi - r.x_lo);
        self.left + (t as f32 * self.width).clamp(-1.0e5, 1.0e5)
    }

    /// Pixel y of a positive value.
    fn y(&self, r: &Ranges, value: f64) -> f32 {
        let t = (value.log10() - f64::from(r.y_lo)) / f64::from(r.y_hi - r.y_lo);
        self.top + self.height - (t as f32 * self.height).clamp(-1.0e5, 1.0e5)
    }
}

/// Legend entries placed in rows: (series, x, row).
fn legend_rows(
    series: &[&Series],
    scale: u32,
    first_row_start: i64,
    row_start: i64,
    right: i64,
) -> Vec<(usize, i64, i64)> {
    let s = i64::from(scale);
    let (sample, gap, between) = (18 * s, 4 * s, 14 * s);
    let mut out = Vec::new();
    let (mut x, mut row) = (first_row_start, 0);
    let mut order: Vec<usize> = (0..series.len()).collect();
    order.sort_by_key(|&i| legend_rank(series[i].name));
    for i in order {
        let se = series[i];
        let w = sample + gap + i64::from(text_width(se.name, scale));
        if x + w > right && x > row_start {
            row += 1;
            x = row_start;
        }
        out.push((i, x, row));
        x += w + between;
    }
    out
}

/// A round step (1, 2 or 5 × 10^k, at least 1) near `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 1.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// Draws the energy plot of `log` at `width × height` pixels; errs when the size is 0, larger
/// than [`MAX_SIDE`] or too small to hold the axes.
pub fn energy_plot(log: &[LogRow], width: u32, height: u32) -> Result<Pixmap, String> {
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!(
            "energy plot {width}×{height} is larger than {MAX_SIDE} pixels a side"
        ));
    }
    let mut pixmap = Pixmap::new(width, height)
        .ok_or_else(|| format!("energy plot {width}×{height} has no pixels"))?;
    pixmap.fill(Color::from_rgba8(
        BACKGROUND[0],
        BACKGROUND[1],
        BACKGROUND[2],
        255,
    ));
    let all = all_series();
    let series: Vec<&Series> = all
        .iter()
        .filter(|s| s.always || log.iter().any(|r| drawable(s.value(r))))
        .collect();

    // Layout: y title and legend in rows above the plot, tick labels left and below.
    let scale: u32 = if width >= 1200 && height >= 750 { 2 } else { 1 };
    let s = i64::from(scale);
    let th = i64::from(text_height(scale));
    let pad = 6 * s;
    let tick = 5 * s;
    let left = pad + i64::from(text_width("1e-16", scale)) + pad + tick;
    let right = i64::from(width) - pad - i64::from(text_width("000000", scale)) / 2;
    let y_title = "energy / procrustes";
    let legend = legend_rows(
        &series,
        scale,
        pad + i64::from(text_width(y_title, scale)) + 3 * pad,
        left,
        right,
    );
    let rows = legend.iter().map(|e| e.2).max().unwrap_or(0) + 1;
    let row_h = th + pad;
    let top = pad + rows * row_h + pad;
    let bottom = i64::from(height) - (tick + pad + th + pad + th + pad);
    if right - left < 20 || bottom - top < 20 {
        return Err(format!(
            "energy plot {width}×{height} is too small for its axes"
        ));
    }
    let lay = Layout {
        scale,
        left: left as f32,
        top: top as f32,
        width: (right - left) as f32,
        height: (bottom - top) as f32,
    };
    let ranges = Ranges::of(log, &series);
    draw_axes(&mut pixmap, &lay, &ranges);

    // Titles.
    draw_text(&mut pixmap, y_title, pad as i32, pad as i32, scale, TEXT);
    let x_title = "iteration";
    let xt = (left + right - i64::from(text_width(x_title, scale))) / 2;
    draw_text(
        &mut pixmap,
        x_title,
        xt as i32,
        (i64::from(height) - pad - th) as i32,
        scale,
        TEXT,
    );

    // Legend: a line sample and the name.
    for &(i, x, row) in &legend {
        let se = series[i];
        let y = pad + row * row_h;
        let mid = (y + th / 2) as f32 + 0.5;
        let mut pb = PathBuilder::new();
        pb.move_to(x as f32, mid);
        pb.line_to((x + 18 * s) as f32, mid);
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(
                &path,
                &paint(se.colour, true),
                &stroke(se, scale, LineCap::Butt),
                Transform::identity(),
                None,
            );
        }
        draw_text(
            &mut pixmap,
            se.name,
            (x + 22 * s) as i32,
            y as i32,
            scale,
            TEXT,
        );
    }

    // The data, clipped to the plot area.
    let mut mask = Mask::new(width, height).ok_or("energy plot mask has no pixels")?;
    if let Some(rect) = Rect::from_xywh(lay.left, lay.top, lay.width, lay.height) {
        mask.fill_path(
            &PathBuilder::from_rect(rect),
            FillRule::Winding,
            false,
            Transform::identity(),
        );
    }
    let mut any = false;
    for se in &series {
        any |= draw_series(&mut pixmap, &mask, &lay, &ranges, log, se);
    }
    if !any {
        let msg = "no data";
        let x = (left + right - i64::from(text_width(msg, scale))) / 2;
        let y = (top + bottom - th) / 2;
        draw_text(&mut pixmap, msg, x as i32, y as i32, scale, TEXT);
    }
    Ok(pixmap)
}

/// The stroke of a series at text `scale`.
fn stroke(se: &Series, scale: u32, line_cap: LineCap) -> Stroke {
    let k = scale as f32;
    Stroke {
        width: se.width * k,
        line_cap,
        line_join: LineJoin::Round,
        dash: if se.dashed {
            StrokeDash::new(vec![6.0 * k, 3.0 * k], 0.0)
        } else {
            None
        },
        ..Stroke::default()
    }
}

/// Draws one series' polyline (with gaps) and dots for isolated values; whether anything was
/// drawable.
fn draw_series(
    pixmap: &mut Pixmap,
    mask: &Mask,
    lay: &Layout,
    ranges: &Ranges,
    log: &[LogRow],
    se: &Series,
) -> bool {
    let mut line = PathBuilder::new();
    let mut dots = PathBuilder::new();
    let mut run: Vec<(f32, f32)> = Vec::new();
    let mut any = false;
    let mut flush = |run: &mut Vec<(f32, f32)>| {
        match run.as_slice() {
            [] => {}
            [(x, y)] => dots.push_circle(*x, *y, se.width * lay.scale as f32 * 1.2),
            [(x, y), rest @ ..] => {
                line.move_to(*x, *y);
                for (x, y) in rest {
                    line.line_to(*x, *y);
                }
            }
        }
        run.clear();
    };
    for r in log {
        let v = se.value(r);
        if drawable(v) {
            any = true;
            run.push((lay.x(ranges, r.iteration as f64), lay.y(ranges, v)));
        } else {
            flush(&mut run);
        }
    }
    flush(&mut run);
    let p = paint(se.colour, true);
    if let Some(path) = line.finish() {
        pixmap.stroke_path(
            &path,
            &p,
            &stroke(se, lay.scale, LineCap::Round),
            Transform::identity(),
            Some(mask),
        );
    }
    if let Some(path) = dots.finish() {
        pixmap.fill_path(
            &path,
            &p,
            FillRule::Winding,
            Transform::identity(),
            Some(mask),
        );
    }
    any
}

/// Draws the grid, the frame, the ticks and their labels.
fn draw_axes(pixmap: &mut Pixmap, lay: &Layout, r: &Ranges) {
    let scale = lay.scale;
    let s = scale as f32;
    let th = text_height(scale) as f32;
    let tick = 5.0 * s;
    let (l, t) = (lay.left, lay.top);
    let (rt, b) = (l + lay.width, t + lay.height);
    let hair = Stroke {
        width: s,
        ..Stroke::default()
    };
    let mut grid = PathBuilder::new();
    let mut ticks = PathBuilder::new();
    // Integer-aligned lines of odd width sit on pixel centres.
    let crisp = |v: f32| v.round() + if scale % 2 == 1 { 0.5 } else { 0.0 };

    // y: a tick at every decade, a label where there is room.
    let decades = r.y_hi - r.y_lo;
    let per_decade = lay.height / decades as f32;
    let every = ((2.0 * th / per_decade).ceil() as i32).max(1);
    for d in r.y_lo..=r.y_hi {
        let y = crisp(lay.y(r, 10f64.powi(d)));
        if d != r.y_lo && d != r.y_hi {
            grid.move_to(l, y);
            grid.line_to(rt, y);
        }
        ticks.move_to(l - tick, y);
        ticks.line_to(l, y);
        if (d - r.y_lo) % every == 0 {
            let label = format!("1e{d}");
            let x = l - tick - 3.0 * s - text_width(&label, scale) as f32;
            draw_text(
                pixmap,
                &label,
                x as i32,
                (y - th / 2.0).floor() as i32,
                scale,
                TEXT,
            );
        }
    }

    // x: round iteration ticks about every 80 pixels.
    let span = r.x_hi - r.x_lo;
    let count = f64::from((lay.width / (80.0 * s)).max(1.0));
    let step = nice_step(span / count);
    let first = (r.x_lo / step).ceil();
    // Bounded: `step` gives about `count` ticks, and huge iterations may not advance at all.
    for j in 0..=(count as usize + 2) * 2 {
        let it = (first + j as f64) * step;
        if it > r.x_hi + 1e-9 * step {
            break;
        }
        if it < 0.0 {
            continue;
        }
        let x = crisp(lay.x(r, it));
        if x > l + 1.0 && x < rt - 1.0 {
            grid.move_to(x, t);
            grid.line_to(x, b);
        }
        ticks.move_to(x, b);
        ticks.line_to(x, b + tick);
        let label = format!("{it:.0}");
        let lx = x - text_width(&label, scale) as f32 / 2.0;
        draw_text(
            pixmap,
            &label,
            lx.round() as i32,
            (b + tick + 3.0 * s) as i32,
            scale,
            TEXT,
        );
    }

    for (lines, colour) in [(grid, GRID), (ticks, AXIS)] {
        if let Some(path) = lines.finish() {
            pixmap.stroke_path(
                &path,
                &paint(colour, false),
                &hair,
                Transform::identity(),
                None,
            );
        }
    }
    if let Some(rect) = Rect::from_ltrb(crisp(l) - 1.0, crisp(t) - 1.0, crisp(rt), crisp(b)) {
        let path = PathBuilder::from_rect(rect);
        pixmap.stroke_path(
            &path,
            &paint(AXIS, false),
            &hair,
            Transform::identity(),
            None,
        );
    }
}

#[cfg(test)]
pub(crate) mod tests {
    /// The plot colour of the registry's term `name`.
    fn term_colour(name: &str) -> [u8; 3] {
        TERMS
            .iter()
            .find(|t| t.name == name)
            .map_or([0; 3], |t| t.colour)
    }

    use super::*;
    use crate::record::terms::Terms;

    fn row(
        iteration: usize,
        total: f64,
        shape: f64,
        edge: f64,
        area: f64,
        centroid: f64,
    ) -> LogRow {
        LogRow {
            iteration,
            terms: Terms {
                total,
                shape,
                edge,
                area,
                centroid,
                volume: None,
            },
            procrustes: total.sqrt() * 0.5,
        }
    }

    /// 500 rows of geometric decay with all four terms.
    pub(crate) fn decay(area_on: bool) -> Vec<LogRow> {
        (0..500)
            .map(|i| {
                let t = i as f64;
                let shape = 2.0 * 0.97f64.powf(t);
                let edge = 0.5 * 0.98f64.powf(t);
                let area = if area_on { 0.1 * 0.99f64.powf(t) } else { 0.0 };
                let centroid = 1e-3 * 0.95f64.powf(t);
                row(
                    i,
                    shape + edge + area + centroid,
                    shape,
                    edge,
                    area,
                    centroid,
                )
            })
            .collect()
    }

    fn rgb(p: &Pixmap, x: u32, y: u32) -> [u8; 3] {
        let c = p.pixel(x, y).expect("inside").demultiply();
        [c.red(), c.green(), c.blue()]
    }

    /// Every (x, y) whose colour is exactly `colour`.
    fn pixels_of(p: &Pixmap, colour: [u8; 3]) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for y in 0..p.height() {
            for x in 0..p.width() {
                if rgb(p, x, y) == colour {
                    out.push((x, y));
                }
            }
        }
        out
    }

    #[test]
    fn has_the_size_and_is_not_blank() {
        let (w, h) = DEFAULT_SIZE;
        let p = energy_plot(&decay(true), w, h).expect("plot");
        assert_eq!((p.width(), p.height()), (w, h));
        let inked = (w * h) as usize - pixels_of(&p, BACKGROUND).len();
        assert!(inked > 5000, "only {inked} pixels drawn");
        let colour = |name| TERMS.iter().find(|t| t.name == name).map(|t| t.colour);
        for c in [
            Some(TOTAL_COLOUR),
            colour("shape"),
            colour("edge"),
            colour("area"),
            colour("centroid"),
            Some(PROCRUSTES_COLOUR),
        ]
        .into_iter()
        .flatten()
        {
            assert!(pixels_of(&p, c).len() > 20, "{c:?} missing");
        }
        let big = energy_plot(&decay(true), 1300, 800).expect("plot");
        assert_eq!((big.width(), big.height()), (1300, 800));
    }

    #[test]
    fn a_zero_term_draws_nothing_of_its_colour() {
        let (w, h) = DEFAULT_SIZE;
        let with = energy_plot(&decay(true), w, h).expect("plot");
        let without = energy_plot(&decay(false), w, h).expect("plot");
        assert!(pixels_of(&with, term_colour("area")).len() > 50);
        assert!(pixels_of(&without, term_colour("area")).is_empty());
        assert!(pixels_of(&without, term_colour("shape")).len() > 50);
    }

    #[test]
    fn a_volume_term_is_drawn_only_when_present() {
        let (w, h) = DEFAULT_SIZE;
        let plain = energy_plot(&decay(true), w, h).expect("plot");
        assert!(pixels_of(&plain, term_colour("volume")).is_empty());
        let with: Vec<LogRow> = decay(true)
            .into_iter()
            .map(|r| LogRow {
                terms: Terms {
                    volume: Some(0.3 * 0.985f64.powf(r.iteration as f64)),
                    ..r.terms
                },
                ..r
            })
            .collect();
        let p = energy_plot(&with, w, h).expect("plot");
        assert!(pixels_of(&p, term_colour("volume")).len() > 50);
    }

    #[test]
    fn a_higher_total_is_drawn_higher() {
        // total 1e-1 in the first half, 1e-5 in the second; procrustes in between.
        let log: Vec<LogRow> = (0..200)
            .map(|i| {
                let total = if i < 100 { 1e-1 } else { 1e-5 };
                LogRow {
                    procrustes: 1e-3,
                    ..row(i, total, 0.0, 0.0, 0.0, 0.0)
                }
            })
            .collect();
        let (w, h) = DEFAULT_SIZE;
        let p = energy_plot(&log, w, h).expect("plot");
        let all = all_series();
        let n = all.len();
        let ranges = Ranges::of(&log, &[&all[n - 2], &all[n - 1]]);
        assert_eq!((ranges.y_lo, ranges.y_hi), (-5, -1));
        let total = pixels_of(&p, TOTAL_COLOUR);
        // The plot columns a quarter and three quarters of the way along.
        let column = |x: u32| {
            let ys: Vec<u32> = total
                .iter()
                .filter(|&&(px, py)| px == x && py > 20) // below the legend
                .map(|&(_, y)| y)
                .collect();
            assert!(!ys.is_empty(), "no total at x = {x}");
            ys.iter().sum::<u32>() as f64 / ys.len() as f64
        };
        let left = 6 + text_width("1e-16", 1) + 6 + 5;
        let right = w - 6 - text_width("000000", 1) / 2;
        let (a, b) = (
            column(left + (right - left) / 4),
            column(left + 3 * (right - left) / 4),
        );
        assert!(a + 100.0 < b, "first half at y {a}, second at {b}");
        // 1e-1 is the top of the plot and 1e-5 the bottom: the lines lie at the frame.
        let bottom = h - (5 + 6 + 7 + 6 + 7 + 6);
        assert!((b - bottom as f64).abs() < 2.0, "{b} vs {bottom}");
    }

    #[test]
    fn awkward_logs_do_not_panic() {
        let (w, h) = DEFAULT_SIZE;
        // One row: a dot of the total.
        let one = energy_plot(&[row(7, 0.3, 0.2, 0.1, 0.0, 0.0)], w, h).expect("plot");
        assert!(pixels_of(&one, TOTAL_COLOUR).len() > 5);
        // Empty: a valid plot with axes and "no data".
        let empty = energy_plot(&[], w, h).expect("plot");
        assert_eq!((empty.width(), empty.height()), (w, h));
        assert!(pixels_of(&empty, AXIS).len() > 100);
        // NaN, infinities, zeros, negatives and extremes.
        let nasty: Vec<LogRow> = (0..50)
            .map(|i| {
                let v = match i % 7 {
                    0 => f64::NAN,
                    1 => 0.0,
                    2 => -1.0,
                    3 => f64::INFINITY,
                    4 => 1e-300,
                    5 => f64::MAX,
                    _ => f64::MIN_POSITIVE / 1e10,
                };
                row(i, v, v, f64::NAN, 0.0, 1.0)
            })
            .collect();
        energy_plot(&nasty, w, h).expect("plot");
        let all_nan = vec![row(0, f64::NAN, f64::NAN, 0.0, 0.0, 0.0); 3];
        energy_plot(&all_nan, w, h).expect("plot");
        let same_iteration = vec![row(usize::MAX, 1.0, 1.0, 1.0, 1.0, 1.0); 3];
        energy_plot(&same_iteration, w, h).expect("plot");
        // Sizes that cannot hold a plot are errors, not panics.
        for (w, h) in [(0, 10), (10, 0), (30, 30), (MAX_SIDE + 1, 10)] {
            assert!(energy_plot(&decay(true), w, h).is_err(), "{w}×{h}");
        }
    }

    #[test]
    fn renders_are_deterministic() {
        let log = decay(true);
        let a = energy_plot(&log, 640, 400).expect("plot");
        let b = energy_plot(&log, 640, 400).expect("plot");
        assert_eq!(a.data(), b.data());
    }
}
