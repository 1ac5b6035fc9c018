//! Ending a simulation where the target is (conventions §4): the rigid motion between the last
//! frame and the target Q, spread over the frames.
//!
//! The energy is rotation- and translation-invariant, so a converged run ends on a rigidly
//! moved copy of Q rather than on Q as placed. [`Placement`] fits the best proper rigid motion
//! T of the last frame onto Q (Kabsch, [`Dim::fit_rigid`]) and moves frame f, at path fraction
//! s_f ∈ [0, 1], by the fraction T_s of it:
//!
//! T_s(p) = R^s (p − c) + c + s·(c_Q − c),
//!
//! with c the last frame's centroid (the simulator keeps the centroid nearly fixed) and R^s the
//! fraction s of the fitted rotation, taken the short way plus `turns` full turns
//! ([`Dim::rotation_power`]). When the run converged (`snap`), the residual is blended in too:
//! frame f becomes T_s(X_f) + s·(Q − T_1(X_last)), so the last frame is Q.
//!
//! Why this is allowed: every energy term is invariant under rotations and translations, so a
//! rigid motion keeps each frame's energy (and its inversions) valid; only the snap changes the
//! shape, by at most the run's converged Procrustes residual, which is why it is only for
//! converged runs (a run that did not converge keeps its own shape, placed rigidly).

use crate::error::{Error, Result};
use crate::math::dim::{Dim, RigidMotion};
use crate::math::point::Point;

/// The motion that takes a run's frames to the target: fitted once on the last frame, applied
/// to each frame at its own path fraction.
#[derive(Clone, Debug)]
pub struct Placement<D: Dim> {
    /// The fitted motion T of the last frame onto the target (rotation the short way).
    motion: RigidMotion<D>,
    /// Extra full turns added to the fitted rotation's angle.
    turns: i32,
    /// Q − T_1(X_last) on the target's points when snapping, empty otherwise.
    residual: Vec<D::Point>,
}

impl<D: Dim> Placement<D> {
    /// Fits the placement of a run whose last frame is `last` onto `target` (conventions §4).
    ///
    /// The fit uses the first `target.len()` points of `last`; any further points (3D ghosts
    /// after the mesh vertices) only follow the motion. `turns` adds full turns to the fitted
    /// rotation (negative: the other way); `snap` also blends in the residual so the last frame
    /// lands on `target` — for converged runs only. Errors ([`Error::Numerical`]: a caller's
    /// mistake or a diverged run, never the user's input) when `target` is empty, `last` has
    /// fewer points than it, or the fit is not finite (a non-finite last frame).
    pub fn fit(last: &[D::Point], target: &[D::Point], turns: i32, snap: bool) -> Result<Self> {
        let m = target.len();
        if m == 0 || last.len() < m {
            return Err(Error::Numerical(format!(
                "placement: a last frame of {} points cannot be fitted onto a target of {m}",
                last.len()
            )));
        }
        let motion = D::fit_rigid(&last[..m], target);
        let rotation_finite = (0..D::DIM).all(|j| {
            let mut e = D::Point::ZERO;
            e[j] = 1.0;
            (motion.rotation * e).is_finite()
        });
        if !(rotation_finite && motion.from.is_finite() && motion.to.is_finite()) {
            return Err(Error::Numerical(
                "placement: the last frame is not finite, so it cannot be placed".to_string(),
            ));
        }
        let mut placement = Placement {
            motion,
            turns,
            residual: Vec::new(),
        };
        if snap {
            let end = placement.motion_at(1.0);
            placement.residual = (0..m).map(|i| target[i] - end.apply(last[i])).collect();
        }
        Ok(placement)
    }

    /// T_s: the fraction `s` of the rotation (with the turns) about the last frame's centroid c,
    /// and the fraction `s` of the translation c → c_Q.
    pub fn motion_at(&self, s: f64) -> RigidMotion<D> {
        let from = self.motion.from;
        RigidMotion {
            rotation: D::rotation_power(self.motion.rotation, s, self.turns),
            from,
            to: from + (self.motion.to - from) * s,
        }
    }

    /// Moves one frame's points, at path fraction `s`, in place: T_s on every point, plus
    /// s·residual on the target's points when snapping.
    ///
    /// `s` = 0 leaves the points untouched, bit for bit. The last frame at `s` = 1 becomes
    /// T_1(X_last) + (Q − T_1(X_last)), Q to rounding ([`place`] writes Q itself there).
    pub fn apply(&self, points: &mut [D::Point], s: f64) {
        if s == 0.0 {
            return;
        }
        let motion = self.motion_at(s);
        for p in points.iter_mut() {
            *p = motion.apply(*p);
        }
        for (p, &r) in points.iter_mut().zip(&self.residual) {
            *p += r * s;
        }
    }
}

/// Places a run's frames on the target (conventions §4): fits [`Placement`] on the last frame
/// and moves frame f by it at `fractions[f]` (0 for the first frame, 1 for the last).
///
/// Frames may hold more points than `target` (3D ghosts after the mesh vertices): the fit uses
/// the first `target.len()` points of the last frame, the motion moves every point, the snap
/// only the first `target.len()`. With `snap` (converged runs only) and a last fraction of 1
/// the last frame's first `target.len()` points become `target` exactly. No frames: nothing to do. Errors
/// ([`Error::Numerical`]) when `fractions` and `frames` differ in length, a fraction is not
/// finite, a frame is shorter than the target, or as [`Placement::fit`] does; the frames are
/// then left as they were.
pub fn place<D: Dim, V: AsMut<[D::Point]> + Send>(
    frames: &mut [V],
    fractions: &[f64],
    target: &[D::Point],
    turns: i32,
    snap: bool,
) -> Result<()> {
    if frames.len() != fractions.len() {
        return Err(Error::Numerical(format!(
            "placement: {} frames but {} fractions",
            frames.len(),
            fractions.len()
        )));
    }
    if let Some(s) = fractions.iter().find(|s| !s.is_finite()) {
        return Err(Error::Numerical(format!(
            "placement: a frame's fraction is {s}"
        )));
    }
    let Some((last, rest)) = frames.split_last_mut() else {
        return Ok(());
    };
    if let Some(short) = rest
        .iter_mut()
        .map(|f| f.as_mut().len())
        .find(|&len| len < target.len())
    {
        return Err(Error::Numerical(format!(
            "placement: a frame of {short} points is shorter than the target's {}",
            target.len()
        )));
    }
    let placement = Placement::<D>::fit(last.as_mut(), target, turns, snap)?;
    // Each frame on its own (in parallel: no frame reads another).
    use rayon::prelude::*;
    rest.par_iter_mut()
        .zip(fractions)
        .for_each(|(frame, &s)| placement.apply(frame.as_mut(), s));
    let s_last = fractions[fractions.len() - 1];
    placement.apply(last.as_mut(), s_last);
    if snap && s_last == 1.0 {
        // What the blend gives to rounding, written exactly.
        last.as_mut()[..target.len()].copy_from_slice(target);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dim::{Plane, Space};
    use crate::math::geometry::centroid;
    use glam::{DMat2, DMat3, DVec2, DVec3};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// An irregular plane shape (no symmetry, so its fitted rotation is unique).
    fn shape2() -> Vec<DVec2> {
        (0..7)
            .map(|i| {
                let a = i as f64;
                DVec2::new(a.cos() * (1.0 + 0.3 * a), (1.7 * a).sin() + 0.1 * a)
            })
            .collect()
    }

    /// An irregular space shape.
    fn shape3() -> Vec<DVec3> {
        (0..8)
            .map(|i| {
                let a = i as f64;
                DVec3::new(
                    a.cos() * (1.0 + 0.2 * a),
                    (1.3 * a).sin(),
                    0.4 * a - (0.7 * a).cos(),
                )
            })
            .collect()
    }

    /// The points turned by `r` about `about`, then moved by `shift`.
    fn turned<P: Point, M: Copy + std::ops::Mul<P, Output = P>>(
        points: &[P],
        r: M,
        about: P,
        shift: P,
    ) -> Vec<P> {
        points
            .iter()
            .map(|&p| r * (p - about) + about + shift)
            .collect()
    }

    /// The largest distance between matching points.
    fn gap<P: Point>(a: &[P], b: &[P]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (&x, &y)| m.max((x - y).length_squared().sqrt()))
    }

    /// The largest change of a pairwise distance between two point sets.
    fn distortion<P: Point>(a: &[P], b: &[P]) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..a.len() {
            for j in 0..a.len() {
                let da = (a[i] - a[j]).length_squared().sqrt();
                let db = (b[i] - b[j]).length_squared().sqrt();
                worst = worst.max((da - db).abs());
            }
        }
        worst
    }

    fn fractions(f: usize) -> Vec<f64> {
        (0..f).map(|k| k as f64 / (f - 1) as f64).collect()
    }

    /// A pure rotation by 100° (all frames the rotated copy P) becomes a rigid turn back onto
    /// Q: frame f is Q turned by (1 − s_f)·100° about the centroid moving from c_P to c_Q.
    #[test]
    fn a_pure_rotation_becomes_a_rigid_turn() {
        let q = shape2();
        let cq = centroid(&q);
        let shift = DVec2::new(3.0, -2.0);
        let p = turned(&q, DMat2::from_angle(100.0 * DEG), cq, shift);
        let cp = cq + shift;
        let s = fractions(6);
        let mut frames = vec![p.clone(); 6];
        place::<Plane, _>(&mut frames, &s, &q, 0, true).expect("placed");
        for (f, frame) in frames.iter().enumerate() {
            let centre = cp + (cq - cp) * s[f];
            let want = turned(
                &q,
                DMat2::from_angle((1.0 - s[f]) * 100.0 * DEG),
                cq,
                centre - cq,
            );
            assert!(
                gap(frame, &want) < 1e-12,
                "frame {f}: {}",
                gap(frame, &want)
            );
            assert!(
                distortion(frame, &q) < 1e-12,
                "frame {f} is not congruent to Q"
            );
        }
        assert!(gap(&frames[5], &q) <= 1e-12 * 5.0);
        assert_eq!(frames[0], p, "the first frame (s = 0) is untouched");
    }

    /// A 270° rotation is undone the short way: the frames turn by +90° in all, not −270°.
    #[test]
    fn the_rotation_goes_the_short_way() {
        let q = shape2();
        let cq = centroid(&q);
        let p = turned(&q, DMat2::from_angle(270.0 * DEG), cq, DVec2::ZERO);
        let s = fractions(5);
        let mut frames = vec![p.clone(); 5];
        place::<Plane, _>(&mut frames, &s, &q, 0, true).expect("placed");
        for (f, frame) in frames.iter().enumerate() {
            let want = turned(&p, DMat2::from_angle(s[f] * 90.0 * DEG), cq, DVec2::ZERO);
            assert!(gap(frame, &want) < 1e-12, "frame {f}");
        }
        // Halfway: +45° from P, not −135°.
        let half = Plane::fit_rigid(&p, &frames[2]).angle();
        assert!((half - 45.0 * DEG).abs() < 1e-12, "{}", half / DEG);
        assert!(gap(&frames[4], &q) < 1e-12);
    }

    /// One extra turn adds 360° to the fitted −100°: the frames turn by s·260°, and still end
    /// on Q; minus one turn goes −460°.
    #[test]
    fn turns_add_full_turns() {
        let q = shape2();
        let cq = centroid(&q);
        let p = turned(&q, DMat2::from_angle(100.0 * DEG), cq, DVec2::ZERO);
        let s = fractions(9);
        for (turns, total) in [(1, 260.0), (-1, -460.0), (2, 620.0)] {
            let mut frames = vec![p.clone(); 9];
            place::<Plane, _>(&mut frames, &s, &q, turns, true).expect("placed");
            for (f, frame) in frames.iter().enumerate() {
                let want = turned(&p, DMat2::from_angle(s[f] * total * DEG), cq, DVec2::ZERO);
                assert!(gap(frame, &want) < 1e-12, "turns {turns} frame {f}");
                assert!(distortion(frame, &q) < 1e-12);
            }
            assert!(gap(&frames[8], &q) < 1e-12);
        }
    }

    /// In space the frames turn by the fraction of the angle about the fitted axis (plus the
    /// turns), and ghosts after the mesh points move rigidly with them.
    #[test]
    fn space_frames_turn_about_the_axis_and_carry_their_ghosts() {
        let q = shape3();
        let cq = centroid(&q);
        let axis = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        let (angle, shift) = (1.1, DVec3::new(0.5, -1.0, 2.0));
        let ghosts = [DVec3::new(5.0, 1.0, -2.0), DVec3::new(-3.0, 4.0, 0.5)];
        let mut q_ghosted = q.clone();
        q_ghosted.extend(ghosts);
        // P (with its ghosts) is Q turned by −angle about the axis and shifted.
        let p = turned(&q_ghosted, DMat3::from_axis_angle(axis, -angle), cq, shift);
        let cp = cq + shift;
        let s = fractions(7);
        for turns in [0, 1] {
            let total = angle + std::f64::consts::TAU * f64::from(turns);
            let mut frames = vec![p.clone(); 7];
            // Through references, as a caller holding frames of its own would.
            let mut views: Vec<&mut Vec<DVec3>> = frames.iter_mut().collect();
            place::<Space, _>(&mut views, &s, &q, turns, true).expect("placed");
            for (f, frame) in frames.iter().enumerate() {
                let r = DMat3::from_axis_angle(axis, s[f] * total);
                let want = turned(&p, r, cp, (cq - cp) * s[f]);
                assert!(gap(frame, &want) < 1e-12, "turns {turns} frame {f}");
                assert!(distortion(frame, &p) < 1e-12, "ghosts moved rigidly");
            }
            assert!(gap(&frames[6][..q.len()], &q) < 1e-12);
            assert!(gap(&frames[6][q.len()..], &ghosts) < 1e-12);
        }
    }

    /// Frames of a run that did not reach Q exactly (a perturbed rotated copy).
    fn noisy_frames(count: usize) -> (Vec<DVec2>, Vec<Vec<DVec2>>) {
        let q = shape2();
        let cq = centroid(&q);
        let frames = (0..count)
            .map(|f| {
                let p = turned(&q, DMat2::from_angle(40.0 * DEG), cq, DVec2::new(1.0, 0.5));
                p.iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        let k = (i * 7 + f * 3) as f64;
                        v + DVec2::new(k.sin(), (1.3 * k).cos()) * 0.05
                    })
                    .collect()
            })
            .collect();
        (q, frames)
    }

    /// Without the snap the last frame is a rigid copy of itself at its best fit onto Q, not Q;
    /// with it the last frame is Q and every frame adds s·(Q − that rigid copy).
    #[test]
    fn snap_blends_the_residual_in_and_off_keeps_the_shape() {
        let (q, original) = noisy_frames(5);
        let s = fractions(5);
        let mut rigid = original.clone();
        place::<Plane, _>(&mut rigid, &s, &q, 0, false).expect("placed");
        let last = &rigid[4];
        assert!(
            distortion(last, &original[4]) < 1e-12,
            "a rigid copy of X_last"
        );
        assert!(gap(last, &q) > 0.01, "not Q");
        // It sits at its best fit: centred on Q's centroid, no rotation left to fit.
        assert!((centroid(last) - centroid(&q)).length() < 1e-12);
        assert!(Plane::fit_rigid(last, &q).angle().abs() < 1e-12);
        let d = Plane::procrustes_distance(&original[4], &q);
        let rms = (last
            .iter()
            .zip(&q)
            .map(|(a, b)| (*a - *b).length_squared())
            .sum::<f64>()
            / q.len() as f64)
            .sqrt();
        assert!((rms - d).abs() < 1e-12);
        for (f, frame) in rigid.iter().enumerate() {
            assert!(
                distortion(frame, &original[f]) < 1e-12,
                "frame {f} is rigid"
            );
        }

        let mut snapped = original.clone();
        place::<Plane, _>(&mut snapped, &s, &q, 0, true).expect("placed");
        assert_eq!(snapped[4], q, "the last frame is Q");
        for f in 0..4 {
            for i in 0..q.len() {
                let want = rigid[f][i] + (q[i] - rigid[4][i]) * s[f];
                assert!(
                    (snapped[f][i] - want).length() < 1e-12,
                    "frame {f} point {i}"
                );
            }
        }
        assert_eq!(snapped[0], original[0]);
    }

    /// Fractions all 0 change nothing, bit for bit, snap or not.
    #[test]
    fn zero_fractions_change_nothing() {
        let (q, original) = noisy_frames(4);
        for snap in [false, true] {
            let mut frames = original.clone();
            place::<Plane, _>(&mut frames, &[0.0; 4], &q, 1, snap).expect("placed");
            assert_eq!(frames, original);
        }
    }

    /// Inconsistent calls and a non-finite last frame are refused and change nothing.
    #[test]
    fn bad_calls_are_refused_untouched() {
        let (q, original) = noisy_frames(3);
        let s = fractions(3);
        let mut frames = original.clone();
        assert!(place::<Plane, _>(&mut frames, &s[..2], &q, 0, true).is_err());
        assert!(place::<Plane, _>(&mut frames, &[0.0, f64::NAN, 1.0], &q, 0, true).is_err());
        assert!(place::<Plane, _>(&mut frames, &s, &q[..0], 0, true).is_err());
        let mut longer = q.clone();
        longer.push(DVec2::ONE);
        assert!(place::<Plane, _>(&mut frames, &s, &longer, 0, true).is_err());
        assert_eq!(frames, original);
        frames[2][1] = DVec2::new(f64::INFINITY, 0.0);
        let before = frames.clone();
        let e = place::<Plane, _>(&mut frames, &s, &q, 0, false).expect_err("not finite");
        assert!(!e.is_bad_input(), "{e}");
        assert_eq!(frames[..2], before[..2]);
        let mut none: Vec<Vec<DVec2>> = Vec::new();
        assert!(place::<Plane, _>(&mut none, &[], &q, 0, true).is_ok());
    }
}
