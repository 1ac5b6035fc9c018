//! The simulator in the plane: the unknowns are the mesh's vertices, the triangles are
//! re-oriented (for the energy only) so that every target triangle has positive signed area,
//! the alignment is a 2D Procrustes fit, `trajectory.json` records the options without the
//! space-only ones, and frame crossings are counted.

use glam::DVec2;
use serde::Serialize;

use crate::math::dim::{Plane, Triangle};
use crate::math::geometry::triangle_area;
use crate::mesh::align::align;
use crate::mesh::crossing;
use crate::mesh::normalisation::Normalisation;
use crate::mesh::pair::Pair;
use crate::method::energy::weights::PlaneWeights;
use crate::method::stepper::StepperKind;
use crate::record::frames::FrameSpacing;
use crate::record::trajectory::Frame;

use super::options::{End, SimulateOptions, is_zero};
use super::{Setup, SimulateDim};

/// The plane's options as `trajectory.json` records them: no `tets`, no volume weight (the
/// bytes of 2D runs are those before space was added).
#[derive(Serialize)]
struct PlaneParams {
    weights: PlaneWeights,
    stepper: StepperKind,
    step: f64,
    momentum: f64,
    max_iters: usize,
    tol: f64,
    align: bool,
    frames: usize,
    spacing: FrameSpacing,
    log_every: usize,
    #[serde(skip_serializing_if = "End::is_relaxed")]
    end: End,
    #[serde(skip_serializing_if = "is_zero")]
    turns: i32,
    #[serde(skip_serializing_if = "Option::is_none")]
    chase: Option<super::chase::Chase>,
}

impl SimulateDim for Plane {
    type Extra = Vec<Triangle>;

    fn align(pair: &Pair<DVec2>) -> Pair<DVec2> {
        align(pair)
    }

    fn setup(
        pair: &Pair<DVec2>,
        norm: &Normalisation<DVec2>,
        _options: &SimulateOptions,
    ) -> Setup<Plane> {
        let target = norm.forward(pair.target());
        let triangles = oriented_on(&target, pair.triangles());
        let x = norm.forward(pair.source());
        Setup {
            target_extended: target.clone(),
            target,
            n: x.len(),
            x,
            start: pair.source().to_vec(),
            extra: triangles,
        }
    }

    fn mesh<'a>(setup: &'a Setup<Plane>, _faces: &'a [Triangle]) -> &'a [Triangle] {
        &setup.extra
    }

    fn params(o: &SimulateOptions) -> serde_json::Value {
        serde_json::to_value(PlaneParams {
            weights: o.weights.into(),
            stepper: o.stepper,
            step: o.step,
            momentum: o.momentum,
            max_iters: o.max_iters,
            tol: o.tol,
            align: o.align,
            frames: o.frames,
            spacing: o.spacing,
            log_every: o.log_every,
            end: o.end,
            turns: o.turns,
            chase: o.chase,
        })
        .unwrap_or_default()
    }

    fn outline(triangles: &[Triangle]) -> Vec<[usize; 2]> {
        crate::mesh::topology::boundary_edges(triangles)
    }

    fn crossing_frames(outline: &[[usize; 2]], frames: &[Frame<DVec2>]) -> Option<usize> {
        // crossing::crossing_frames, with the frames tested in parallel (a count: any order).
        use rayon::prelude::*;
        Some(
            frames
                .par_iter()
                .filter(|f| crossing::outline_crosses(&f.vertices, outline))
                .count(),
        )
    }
}

/// The triangles with each one's corners ordered so that its area on `target` is positive.
pub fn oriented_on(target: &[DVec2], triangles: &[Triangle]) -> Vec<Triangle> {
    triangles
        .iter()
        .map(|&t| {
            if triangle_area(target, t) < 0.0 {
                [t[0], t[2], t[1]]
            } else {
                t
            }
        })
        .collect()
}
