//! Blends as pictures: one blended shape, and blend grids — for three shapes a triangle of
//! barycentric weights, for four a square of bilinear weights — one labelled cell per weight
//! combination, every cell in one shared view (docs/cli.md, `morph blend`).

use tiny_skia::Pixmap;

use crate::error::{Error, Result};
use crate::mesh::shapes::Shapes;
use crate::method::blend::{Blend, BlendDim};
use crate::record::trajectory::{Frame, Summary, Trajectory};
use crate::render::label::{draw_text, text_height, text_width};
use crate::render::scene::{RenderDim, RenderOptions, Scene};

/// Gap between grid cells, in pixels.
const GAP: u32 = 4;

/// A grid cell: its place (row from the top, column from the left, in cells; a triangle's rows
/// are offset by half a cell per row) and its weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Row from the top.
    pub row: usize,
    /// Column from the left, in half cells.
    pub half_column: usize,
    /// One weight per shape, summing to 1.
    pub weights: Vec<f64>,
}

/// The cells of a blend grid of `shapes` (3: a triangle, 4: a square) with `steps` intervals
/// along a side: for three shapes every (i, j, k)/steps with i + j + k = steps (shape 0 bottom
/// left, 1 bottom right, 2 at the top); for four, bilinear weights at (u, v) = (i, j)/steps
/// (shape 0 bottom left, 1 bottom right, 2 top left, 3 top right).
pub fn grid_cells(shapes: usize, steps: usize) -> Result<Vec<Cell>> {
    if !(1..=12).contains(&steps) {
        return Err(Error::option("steps", format!("{steps} is not in 1..=12")));
    }
    let n = steps as f64;
    let mut cells = Vec::new();
    match shapes {
        3 => {
            for k in (0..=steps).rev() {
                for i in 0..=steps - k {
                    let (w1, w2) = (i as f64 / n, k as f64 / n);
                    cells.push(Cell {
                        row: steps - k,
                        half_column: k + 2 * i,
                        weights: vec![(steps - k - i) as f64 / n, w1, w2],
                    });
                }
            }
        }
        4 => {
            for j in (0..=steps).rev() {
                for i in 0..=steps {
                    let (u, v) = (i as f64 / n, j as f64 / n);
                    cells.push(Cell {
                        row: steps - j,
                        half_column: 2 * i,
                        weights: vec![(1.0 - u) * (1.0 - v), u * (1.0 - v), (1.0 - u) * v, u * v],
                    });
                }
            }
        }
        n => {
            return Err(Error::option(
                "shapes",
                format!("a blend grid takes 3 shapes (a triangle) or 4 (a square), not {n}"),
            ));
        }
    }
    Ok(cells)
}

/// The colours of blends of `shapes` with each of `weights` (`[k][f]`: triangle k's in blend
/// f), each the OKLab mix of the shapes' colours ([`Colour::mix`](crate::mesh::colour::Colour::mix));
/// `None` when the shapes have no colours.
pub fn blend_colours<P: crate::math::point::Point>(
    shapes: &Shapes<P>,
    weights: &[Vec<f64>],
) -> Option<Vec<Vec<crate::mesh::colour::Colour>>> {
    shapes.colours().map(|colours| {
        colours
            .iter()
            .map(|keys| {
                weights
                    .iter()
                    .map(|w| crate::mesh::colour::Colour::mix(keys, w))
                    .collect()
            })
            .collect()
    })
}

/// A trajectory holding `frames` as its frames (the blend results), for drawing them in one
/// view; with `colours` (`colours[k][f]`: triangle k's colour in frame f), each frame is
/// filled in its own colours.
pub fn frames_trajectory<P: Copy>(
    triangles: &[crate::math::dim::Triangle],
    frames: Vec<Vec<P>>,
    colours: Option<Vec<Vec<crate::mesh::colour::Colour>>>,
) -> Trajectory<P> {
    let target = frames.last().cloned().unwrap_or_default();
    // One key per frame, at the frame's colour time (k / (frames − 1)).
    let n = frames.len();
    let key_colours = colours.map(|colours| crate::record::colours::KeyColours {
        times: (0..n)
            .map(|k| {
                if n > 1 {
                    k as f64 / (n - 1) as f64
                } else {
                    0.0
                }
            })
            .collect(),
        colours,
    });
    Trajectory {
        command: "blend".to_owned(),
        params: serde_json::Value::Null,
        triangles: triangles.to_vec(),
        colours: None,
        key_colours,
        target,
        frames: frames
            .into_iter()
            .enumerate()
            .map(|(index, vertices)| Frame {
                index,
                t: None,
                iteration: None,
                energy: None,
                vertices,
            })
            .collect(),
        view_box: None,
        summary: Summary::done(),
    }
}

/// The label of a cell: its weights in percent, `50/25/25`.
pub fn weights_label(weights: &[f64]) -> String {
    weights
        .iter()
        .map(|w| format!("{:.0}", (w * 100.0).round() + 0.0))
        .collect::<Vec<_>>()
        .join("/")
}

/// The blend grid picture of `blend` over `shapes` ([`grid_cells`]), each cell the size of a
/// strip cell of `options`, labelled with its weights, all in one view.
pub fn blend_grid<D: BlendDim + RenderDim>(
    blend: &Blend<D>,
    shapes: &Shapes<D::Point>,
    steps: usize,
    options: &RenderOptions,
    camera: &D::Camera,
) -> Result<Pixmap> {
    let cells = grid_cells(blend.shape_count(), steps)?;
    let frames = cells
        .iter()
        .map(|c| blend.blend(&c.weights))
        .collect::<Result<Vec<_>>>()?;
    let weights: Vec<Vec<f64>> = cells.iter().map(|c| c.weights.clone()).collect();
    let trajectory = frames_trajectory(shapes.triangles(), frames, blend_colours(shapes, &weights));
    let render = RenderOptions {
        target_outline: false,
        ..*options
    };
    let scene = Scene::<D>::with_camera(&trajectory, &render, camera);
    let (w, h) = options.strip_cell();
    let indices: Vec<usize> = (0..cells.len()).collect();
    let images = scene.frames_at(&indices, (w, h));
    let columns = steps + 1;
    let label = text_height(1) + 4;
    let width = columns as u32 * (w + GAP) + GAP;
    let height = (steps as u32 + 1) * (h + label + GAP) + GAP;
    let mut picture = Pixmap::new(width, height)
        .ok_or_else(|| Error::option("size", "the grid picture is too large".to_owned()))?;
    let [r, g, b] = options.style.background;
    picture.fill(tiny_skia::Color::from_rgba8(r, g, b, 255));
    for (cell, image) in cells.iter().zip(&images) {
        let x = GAP + cell.half_column as u32 * (w + GAP) / 2;
        let y = GAP + cell.row as u32 * (h + label + GAP);
        picture.draw_pixmap(
            x as i32,
            y as i32,
            image.as_ref(),
            &tiny_skia::PixmapPaint::default(),
            tiny_skia::Transform::identity(),
            None,
        );
        let text = weights_label(&cell.weights);
        let tx = x as i32 + (w as i32 - text_width(&text, 1) as i32) / 2;
        draw_text(
            &mut picture,
            &text,
            tx,
            (y + h + 2) as i32,
            1,
            options.style.stroke,
        );
    }
    Ok(picture)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_cells_are_barycentric_or_bilinear_and_sum_to_one() {
        let tri = grid_cells(3, 4).expect("triangle");
        assert_eq!(tri.len(), 15);
        let square = grid_cells(4, 3).expect("square");
        assert_eq!(square.len(), 16);
        for c in tri.iter().chain(&square) {
            assert!((c.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(c.weights.iter().all(|w| (0.0..=1.0).contains(w)));
        }
        // The corners are the shapes themselves.
        assert_eq!(tri[0].weights, vec![0.0, 0.0, 1.0]);
        assert_eq!(tri[0].half_column, 4, "the top cell is centred");
        assert!(
            tri.iter()
                .any(|c| c.weights == [1.0, 0.0, 0.0] && c.row == 4 && c.half_column == 0)
        );
        assert!(
            square
                .iter()
                .any(|c| c.weights == [0.0, 0.0, 0.0, 1.0] && c.row == 0 && c.half_column == 6)
        );
        assert!(grid_cells(5, 3).is_err() && grid_cells(3, 0).is_err());
        assert_eq!(weights_label(&[0.5, 0.25, 0.25]), "50/25/25");
        assert_eq!(weights_label(&[1.0 / 3.0, 2.0 / 3.0, -0.0]), "33/67/0");
    }
}
