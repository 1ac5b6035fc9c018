//! A finished morph: its frames and summary, as written to `trajectory.json` (SPEC §5).
//!
//! Both methods produce a [`Trajectory`]; renderers and writers consume it and never need to
//! know which method made it.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::energy::Terms;
use crate::geometry::triangle_area;
use crate::pair::Triangle;

/// One frame of a morph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Position in the frame sequence, from 0.
    pub index: usize,
    /// Frame time in [0, 1] (interpolation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The simulator iteration this frame shows (simulation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iteration: Option<usize>,
    /// The weighted energy terms at this frame, in normalised units (simulation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<Terms>,
    /// Vertex positions in input units.
    pub vertices: Vec<DVec2>,
}

/// The figures that say how a run went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// True when the run reached the target within tolerance.
    pub converged: bool,
    /// Iterations taken (simulation) or frames computed (interpolation).
    pub iterations: usize,
    /// Procrustes distance of the last frame from the target, in normalised units.
    pub procrustes: f64,
    /// min over frames and triangles of aₖ(frame) / aₖ(source); negative when a triangle flips.
    pub min_area_ratio: f64,
    /// Why the run ended: `converged`, `iteration-limit`, `stalled`, `diverged` or `done`.
    pub stop: String,
}

/// A whole morph, as `trajectory.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The command that made it (`simulate`, `interpolate`).
    pub command: String,
    /// Every parameter the run used.
    pub params: serde_json::Value,
    /// The shared triangles, as in the input.
    pub triangles: Vec<Triangle>,
    /// The target shape Q in input units (for overlays and re-rendering).
    pub target: Vec<DVec2>,
    /// The frames, first to last.
    pub frames: Vec<Frame>,
    /// How the run went.
    pub summary: Summary,
}

impl Trajectory {
    /// The frames' vertex lists, in order.
    pub fn frame_vertices(&self) -> Vec<&[DVec2]> {
        self.frames.iter().map(|f| f.vertices.as_slice()).collect()
    }

    /// The trajectory as compact JSON, as `trajectory.json` holds it (one line: pretty
    /// printing would put every coordinate on a line of its own).
    pub fn to_json(&self) -> String {
        // Plain numbers, strings and maps always serialise.
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }
}

/// Reads a `trajectory.json` back, checking what rendering relies on: every frame has a vertex
/// per target vertex, every triangle's indices are in range, every coordinate is finite.
pub fn load(path: &std::path::Path) -> crate::Result<Trajectory> {
    let bad = |message: String| crate::Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read the file: {e}")))?;
    let t: Trajectory =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a trajectory file: {e}")))?;
    if t.frames.is_empty() {
        return Err(bad("the trajectory has no frames".into()));
    }
    let n = t.target.len();
    for f in &t.frames {
        if f.vertices.len() != n {
            return Err(bad(format!(
                "frame {} has {} vertices but the target has {n}",
                f.index,
                f.vertices.len()
            )));
        }
        if let Some(v) = f.vertices.iter().position(|p| !p.is_finite()) {
            return Err(bad(format!("frame {} vertex {v} is not finite", f.index)));
        }
    }
    if let Some((k, _)) = t
        .triangles
        .iter()
        .enumerate()
        .find(|(_, tri)| tri.iter().any(|&i| i >= n))
    {
        return Err(bad(format!(
            "triangle {k} has an index out of range 0..{n}"
        )));
    }
    Ok(t)
}

/// min over frames and triangles of aₖ(frame) / aₖ(source) (SPEC §5).
pub fn min_area_ratio<'a>(
    source: &[DVec2],
    triangles: &[Triangle],
    frames: impl IntoIterator<Item = &'a [DVec2]>,
) -> f64 {
    let base: Vec<f64> = triangles
        .iter()
        .map(|&t| triangle_area(source, t))
        .collect();
    frames
        .into_iter()
        .flat_map(|v| {
            triangles
                .iter()
                .zip(&base)
                .map(move |(&t, a0)| triangle_area(v, t) / a0)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_ratio_sees_flips() {
        let src = [DVec2::ZERO, DVec2::X, DVec2::Y];
        let half = [DVec2::ZERO, DVec2::X * 0.5, DVec2::Y];
        let flipped = [DVec2::ZERO, -DVec2::X, DVec2::Y];
        let tris = [[0, 1, 2]];
        assert_eq!(min_area_ratio(&src, &tris, [&half[..]]), 0.5);
        assert_eq!(min_area_ratio(&src, &tris, [&half[..], &flipped[..]]), -1.0);
    }
}
