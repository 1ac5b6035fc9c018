//! `sweep.png`: one small cell per run of the grid, each the run's final frame with the
//! target's outline fitted onto it, all in one shared viewport so sizes compare.
//!
//! **Layout.** Cells go left to right, top to bottom in run order. The number of columns
//! follows the grid ([`columns`]): the lengths of the varied axes, fastest first, multiplied
//! while the product stays ≤ 2⌈√R⌉, so that with two varied parameters each row of cells is
//! one value of the slower one and each column one value of the faster one; otherwise
//! ⌈√R⌉. The image is exactly columns × rows cells of the cell size. A shard's picture has
//! the same layout, the other shards' cells left blank but for their number.
//!
//! **Cells.** A border says how the run went: green, converged without flipped triangles (in
//! any iterate) or a self-crossing outline; red, diverged, a triangle flipped or an outline
//! crossed itself; grey, the rest (iteration limit, stalled). The label
//! (run number, stop, iterations, then the varied parameters with short names `s`, `m`,
//! `ws`, `we`, `wa`, `wc`) is drawn above the frame with [`crate::render::label`]. The viewport is
//! fitted over the final frames (and fitted outlines) of every run that did not diverge (of
//! every run when all diverged), so one blown-up run does not shrink the others.

use glam::DVec2;
use rayon::prelude::*;
use tiny_skia::{Paint, Pixmap, PixmapPaint, Rect, Transform};

use crate::math::dim::{Dim, Plane};
use crate::mesh::topology::boundary_edges;
use crate::render::label::{draw_text, text_height, text_width};
use crate::render::plane::{MAX_SIDE, Overlay, Style, Viewport, render_frame};

use super::files::SweepFile;
use super::grid::Grid;
use super::run::RunRow;
use super::values::canonical;

/// The default cell size in pixels.
pub const DEFAULT_CELL: (u32, u32) = (160, 160);
/// The smallest cell side accepted (room for a label and a frame).
pub const MIN_CELL: u32 = 48;
/// The largest cell side accepted.
pub const MAX_CELL: u32 = 1024;
/// Border width in pixels.
pub const BORDER: u32 = 2;
/// Border of a run that converged without flips.
pub const CLEAN: [u8; 3] = [40, 160, 70];
/// Border of a run that diverged or flipped a triangle.
pub const FAILED: [u8; 3] = [205, 50, 45];
/// Border of the other runs.
pub const OTHER: [u8; 3] = [170, 170, 170];
/// Label ink.
const INK: [u8; 3] = [32, 32, 32];
/// Label ink of cells of other shards.
const FAINT: [u8; 3] = [170, 170, 170];

/// The number of cell columns for `grid` (see the module docs).
pub fn columns(grid: &Grid) -> usize {
    let total = grid.len().max(1);
    let side = (total as f64).sqrt().ceil() as usize;
    let lengths = grid.axes.lengths();
    let mut cols = 1usize;
    for &n in lengths.iter().rev().filter(|&&n| n > 1) {
        if cols * n <= 2 * side {
            cols *= n;
        } else {
            break;
        }
    }
    if cols == 1 { side } else { cols }
}

/// The short stop name in a label.
fn short_stop(stop: &str) -> &str {
    match stop {
        "converged" => "conv",
        "iteration-limit" => "limit",
        "stalled" => "stall",
        "diverged" => "div",
        "step-failed" => "fail",
        other => other,
    }
}

/// The label's words: `#r stop iterations`, then the varied parameters.
fn label_words(grid: &Grid, row: &RunRow) -> Vec<String> {
    let mut words = vec![
        format!("#{}", row.run),
        short_stop(&row.stop).to_owned(),
        format!("{}it", row.iterations),
    ];
    if grid.stepper_varies() {
        words.push(row.params.stepper.to_string());
    }
    for p in grid.varied() {
        words.push(format!("{}={}", p.short(), canonical(row.params.value(p))));
    }
    words
}

/// Words packed into lines no wider than `width` pixels at `scale` (a longer word gets a
/// line of its own and is clipped).
fn wrap(words: &[String], width: u32, scale: u32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for w in words {
        match lines.last_mut() {
            Some(line) if text_width(&format!("{line} {w}"), scale) <= width => {
                line.push(' ');
                line.push_str(w);
            }
            _ => lines.push(w.clone()),
        }
    }
    lines
}

/// Fills a rectangle (clipped to the pixmap).
fn fill_rect(pixmap: &mut Pixmap, x: u32, y: u32, w: u32, h: u32, rgb: [u8; 3]) {
    if let Some(rect) = Rect::from_xywh(x as f32, y as f32, w as f32, h as f32) {
        let mut paint = Paint::default();
        paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
        pixmap.fill_rect(rect, &paint, Transform::identity(), None);
    }
}

/// Where a cell's parts go.
struct CellLayout {
    size: (u32, u32),
    scale: u32,
    /// Left/top of the label text and of the frame.
    inset: u32,
    /// Lines of label that fit.
    max_lines: usize,
    /// The frame's top and size.
    frame_top: u32,
    frame: (u32, u32),
}

impl CellLayout {
    fn new(size: (u32, u32)) -> CellLayout {
        let scale = (size.0.min(size.1) / 160).clamp(1, 4);
        let inset = BORDER + 2 * scale;
        let line = text_height(scale) + 2 * scale;
        // At most three lines, and at most a third of the cell.
        let max_lines = ((size.1 / 3) / line).clamp(1, 3) as usize;
        let frame_top = inset + max_lines as u32 * line;
        let frame = (
            size.0.saturating_sub(2 * inset).max(1),
            size.1.saturating_sub(frame_top + inset).max(1),
        );
        CellLayout {
            size,
            scale,
            inset,
            max_lines,
            frame_top,
            frame,
        }
    }

    /// Draws label lines from the top of the cell.
    fn label(&self, cell: &mut Pixmap, words: &[String], ink: [u8; 3]) {
        let width = self.size.0 - 2 * self.inset;
        let line = text_height(self.scale) + 2 * self.scale;
        for (k, text) in wrap(words, width, self.scale)
            .iter()
            .take(self.max_lines)
            .enumerate()
        {
            let y = self.inset + k as u32 * line;
            draw_text(cell, text, self.inset as i32, y as i32, self.scale, ink);
        }
    }
}

/// The columns and rows of cells of `grid`'s picture at `cell` size, or why it cannot be
/// drawn: a cell side outside `MIN_CELL`..=`MAX_CELL` or a picture larger than
/// [`MAX_SIDE`] per side.
pub fn picture_cells(grid: &Grid, cell: (u32, u32)) -> Result<(usize, usize), String> {
    let sides = MIN_CELL..=MAX_CELL;
    if !sides.contains(&cell.0) || !sides.contains(&cell.1) {
        return Err(format!(
            "a {}x{} cell is outside {MIN_CELL}..={MAX_CELL} px per side",
            cell.0, cell.1
        ));
    }
    let total = grid.len().max(1);
    let cols = columns(grid).min(total);
    let rows = total.div_ceil(cols);
    let (width, height) = (
        cols as u64 * u64::from(cell.0),
        rows as u64 * u64::from(cell.1),
    );
    if width > u64::from(MAX_SIDE) || height > u64::from(MAX_SIDE) {
        return Err(format!(
            "{cols}×{rows} cells of {}x{} px make a {width}×{height} picture, larger than \
             {MAX_SIDE} px per side; use a smaller `size`",
            cell.0, cell.1
        ));
    }
    Ok((cols, rows))
}

/// The picture of a sweep file's rows at `cell` size per run; errors for a cell size outside
/// `MIN_CELL`..=`MAX_CELL` or a picture larger than [`MAX_SIDE`] per side.
pub fn sweep_picture(file: &SweepFile, cell: (u32, u32), style: &Style) -> Result<Pixmap, String> {
    let (cols, rows) = picture_cells(&file.grid, cell)?;
    let total = file.runs.max(1);
    let (width, height) = (cols as u32 * cell.0, rows as u32 * cell.1);
    let mut picture = Pixmap::new(width, height)
        .ok_or_else(|| format!("a {width}×{height} image is too large"))?;
    let [r, g, b] = style.background;
    picture.fill(tiny_skia::Color::from_rgba8(r, g, b, 255));

    let layout = CellLayout::new(cell);
    let edges = boundary_edges(&file.triangles);
    let outlines: Vec<Option<Vec<DVec2>>> = file
        .rows
        .par_iter()
        .map(|row| {
            row.vertices
                .as_ref()
                .map(|v| Plane::fit_rigid(&file.target, v).apply_all(&file.target))
        })
        .collect();
    let shapes = |all: bool| -> Vec<&[DVec2]> {
        file.rows
            .iter()
            .zip(&outlines)
            .filter(|(row, _)| all || row.stop != "diverged")
            .filter_map(|(row, o)| Some([row.vertices.as_deref()?, o.as_deref()?]))
            .flatten()
            .collect()
    };
    let mut fitted = shapes(false);
    if fitted.is_empty() {
        fitted = shapes(true); // every run diverged: show them all the same
    }
    let viewport = Viewport::for_frames(&fitted, &[], layout.frame.0, layout.frame.1, style.margin);

    // Render in batches, so that only a batch of cells is held besides the picture.
    let position = |run: usize| ((run % cols) as u32 * cell.0, (run / cols) as u32 * cell.1);
    let mut present = vec![false; total];
    const BATCH: usize = 64;
    let pairs: Vec<(&RunRow, &Option<Vec<DVec2>>)> = file.rows.iter().zip(&outlines).collect();
    for batch in pairs.chunks(BATCH) {
        let cells: Vec<(usize, Pixmap)> = batch
            .par_iter()
            .map(|(row, outline)| {
                (
                    row.run,
                    draw_cell(
                        file,
                        row,
                        outline.as_deref(),
                        &edges,
                        &viewport,
                        &layout,
                        style,
                    ),
                )
            })
            .collect();
        for (run, image) in cells {
            let (x, y) = position(run);
            picture.draw_pixmap(
                x as i32,
                y as i32,
                image.as_ref(),
                &PixmapPaint::default(),
                Transform::identity(),
                None,
            );
            if let Some(p) = present.get_mut(run) {
                *p = true;
            }
        }
    }
    // Cells of runs this file does not hold (other shards): their number only.
    for run in (0..file.runs).filter(|&r| !present[r]) {
        let mut image = Pixmap::new(cell.0, cell.1).ok_or("a cell is too large")?;
        image.fill(tiny_skia::Color::from_rgba8(r, g, b, 255));
        layout.label(
            &mut image,
            &[format!("#{run}"), "(other shard)".into()],
            FAINT,
        );
        let (x, y) = position(run);
        picture.draw_pixmap(
            x as i32,
            y as i32,
            image.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
    Ok(picture)
}

/// One run's cell: border, label and final frame.
fn draw_cell(
    file: &SweepFile,
    row: &RunRow,
    outline: Option<&[DVec2]>,
    edges: &[[usize; 2]],
    viewport: &Viewport,
    layout: &CellLayout,
    style: &Style,
) -> Pixmap {
    let (w, h) = layout.size;
    let colour = if row.clean() {
        CLEAN
    } else if row.failed() {
        FAILED
    } else {
        OTHER
    };
    let mut cell = Pixmap::new(w, h).expect("cell sides are checked to be in MIN_CELL..=MAX_CELL");
    fill_rect(&mut cell, 0, 0, w, h, colour);
    fill_rect(
        &mut cell,
        BORDER,
        BORDER,
        w - 2 * BORDER,
        h - 2 * BORDER,
        style.background,
    );
    layout.label(&mut cell, &label_words(&file.grid, row), INK);
    if let Some(vertices) = &row.vertices {
        let overlay = outline.map(|o| Overlay { vertices: o, edges });
        let frame = render_frame(vertices, &file.triangles, overlay.as_ref(), viewport, style);
        cell.draw_pixmap(
            layout.inset as i32,
            layout.frame_top as i32,
            frame.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
    cell
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workflow::sweep::grid::{Axes, Shared};
    use crate::workflow::sweep::values::Param;

    fn grid(lists: &[(Param, &str)]) -> Grid {
        let mut axes = Axes::default();
        for &(p, text) in lists {
            *axes.values_mut(p) = p.parse(text).unwrap();
        }
        Grid::new(axes, Shared::default()).unwrap()
    }

    #[test]
    fn columns_follow_the_fastest_axes() {
        // 4 steps × 3 area weights: a row per step, a column per weight.
        assert_eq!(
            columns(&grid(&[(Param::Step, "1:4:4"), (Param::WArea, "0:2:3")])),
            3
        );
        // 2 × 2 × 2: 2·2 = 4 ≤ 2⌈√8⌉ = 6, 8 > 6.
        let g = grid(&[
            (Param::Step, "1,2"),
            (Param::WEdge, "1,2"),
            (Param::WArea, "1,2"),
        ]);
        assert_eq!(columns(&g), 4);
        // One axis of 30 values is too long for one row: ⌈√30⌉ = 6.
        assert_eq!(columns(&grid(&[(Param::Step, "1:30:30")])), 6);
        assert_eq!(columns(&grid(&[])), 1);
    }

    #[test]
    fn wrapping_keeps_lines_inside_the_width() {
        let words: Vec<String> = ["#12", "conv", "194it", "s=0.05", "wa=10"]
            .map(String::from)
            .to_vec();
        let lines = wrap(&words, text_width("#12 conv 194it", 1), 1);
        assert_eq!(lines, ["#12 conv 194it", "s=0.05 wa=10"]);
    }
}
