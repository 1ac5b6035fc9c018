//! The simulator in space (conventions §4 for triangle meshes; issue 6 item 4): the unknowns
//! are the n mesh vertices followed by the ghosts of [`Tetrisation`] (`tets` face or edge),
//! initialised from the source pose's own ghosts; the energy compares them with the target's
//! extended pose Q̂ (Q with its own ghosts). The ghosts are placed on the normalised poses
//! (their construction commutes with translation and scaling). The alignment removes the best
//! proper rigid motion of the mesh vertices (3D Kabsch) first; `trajectory.json` records every
//! option; frame crossings are not measured for surfaces.

use glam::DVec3;

use crate::math::dim::{Space, Triangle};
use crate::mesh::align::align;
use crate::mesh::normalisation::Normalisation;
use crate::mesh::pair::Pair;
use crate::mesh::tetrise::{Tetrisation, signed_volume};
use crate::record::trajectory::Frame;

use super::options::SimulateOptions;
use super::{Setup, SimulateDim};

impl SimulateDim for Space {
    type Extra = Tetrisation;

    fn align(pair: &Pair<DVec3>) -> Pair<DVec3> {
        align(pair)
    }

    fn setup(
        pair: &Pair<DVec3>,
        norm: &Normalisation<DVec3>,
        options: &SimulateOptions,
    ) -> Setup<Space> {
        let faces = pair.triangles();
        let n = pair.vertex_count();
        let tetrisation = Tetrisation::new(faces, n, options.tets);
        let target = norm.forward(pair.target());
        let target_extended = tetrisation.extend(&target, faces);
        let x = tetrisation.extend(&norm.forward(pair.source()), faces);
        let start = tetrisation.extend(pair.source(), faces);
        Setup {
            target,
            target_extended,
            x,
            start,
            n,
            extra: tetrisation,
        }
    }

    fn mesh<'a>(
        setup: &'a Setup<Space>,
        faces: &'a [Triangle],
    ) -> (&'a [Triangle], &'a Tetrisation) {
        (faces, &setup.extra)
    }

    fn params(options: &SimulateOptions) -> serde_json::Value {
        serde_json::to_value(options).unwrap_or_default()
    }

    fn outline(_triangles: &[Triangle]) -> Vec<[usize; 2]> {
        Vec::new()
    }

    fn crossing_frames(_outline: &[[usize; 2]], _frames: &[Frame<DVec3>]) -> Option<usize> {
        None
    }
}

/// min over `frames` and tetrahedra of vₜ(frame) / vₜ(source), signed volumes of extended
/// poses (mesh vertices, then ghosts): negative when a tetrahedron inverts.
pub fn min_volume_ratio<'a>(
    source: &[DVec3],
    tets: &Tetrisation,
    frames: impl IntoIterator<Item = &'a [DVec3]>,
) -> f64 {
    let base: Vec<f64> = tets
        .tets()
        .iter()
        .map(|&t| signed_volume(source, t))
        .collect();
    frames
        .into_iter()
        .flat_map(|v| {
            tets.tets()
                .iter()
                .zip(&base)
                .map(move |(&t, v0)| signed_volume(v, t) / v0)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::bent_tube;
    use crate::math::geometry::{centroid, rms_radius};
    use crate::mesh::tetrise::TetMode;

    #[test]
    fn volume_ratio_is_one_at_the_source_and_minus_one_mirrored() {
        let pair = bent_tube(4, 5, 90.0).expect("tube");
        let tets = Tetrisation::new(pair.triangles(), pair.vertex_count(), TetMode::Face);
        let source = tets.extend(pair.source(), pair.triangles());
        assert!((min_volume_ratio(&source, &tets, [source.as_slice()]) - 1.0).abs() < 1e-12);
        let mirrored: Vec<DVec3> = source
            .iter()
            .map(|p| *p * DVec3::new(1.0, 1.0, -1.0))
            .collect();
        let r = min_volume_ratio(&source, &tets, [source.as_slice(), mirrored.as_slice()]);
        assert!((r + 1.0).abs() < 1e-12);
    }

    #[test]
    fn normalisation_round_trips_and_has_unit_radius() {
        let pair = bent_tube(4, 5, 90.0).expect("tube");
        let norm = Normalisation::of(pair.target());
        let q = norm.forward(pair.target());
        assert!((rms_radius(&q) - 1.0).abs() < 1e-12);
        assert!(centroid(&q).length() < 1e-12);
        let back = norm.inverse(&q);
        assert!(
            back.iter()
                .zip(pair.target())
                .all(|(a, b)| (*a - *b).length() < 1e-12)
        );
    }
}
