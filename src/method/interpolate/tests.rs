//! Unit tests of the shared interpolation and the plane's walk.

use crate::math::dim::Space;
use std::f64::consts::TAU;

use glam::{DMat2, DVec2};

use super::*;
use crate::math::map2::{sym_apply, sym_eigen};

#[test]
fn frame_counts_are_bounded() {
    use crate::record::frames::MAX_FRAMES;
    for frames in [0, 1, MAX_FRAMES + 1, (1 << 62) + 1, usize::MAX] {
        let options = InterpolateOptions {
            frames,
            ..InterpolateOptions::default()
        };
        let e = options.validate(3).expect_err("refused");
        assert!(e.to_string().contains("frames"), "{e}");
    }
    let most = InterpolateOptions {
        frames: MAX_FRAMES,
        ..InterpolateOptions::default()
    };
    assert!(most.validate(3).is_ok());
}

#[test]
fn consistent_angles_unwrap_along_neighbours() {
    // A strip of four triangles whose raw angles wrap around ±π.
    let tris = [[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]];
    let raw = [3.0, -3.1, 3.05, -3.0];
    let got = consistent_angles(&raw, &tris, 0);
    let want = [3.0, -3.1 + TAU, 3.05, -3.0 + TAU];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{got:?}");
    }
    let turned = consistent_angles(&raw, &tris, 2);
    assert!((turned[0] - (3.0 + 2.0 * TAU)).abs() < 1e-12);
}

#[test]
fn names_round_trip() {
    for i in [Interp::Linear, Interp::Polar, Interp::Exp] {
        assert_eq!(i.name().parse::<Interp>(), Ok(i));
    }
    for e in [ErrorKind::Frobenius, ErrorKind::Symmetric] {
        assert_eq!(e.name().parse::<ErrorKind>(), Ok(e));
    }
    assert!("cubic".parse::<Interp>().is_err());
}

#[test]
fn exp_of_s_power_is_the_matrix_power() {
    let s = DMat2::from_cols(DVec2::new(2.0, 0.3), DVec2::new(0.3, 0.8));
    let local: Local<Plane> = Local {
        g: [DVec2::ZERO; 3],
        weight: 1.0,
        a: s,
        rotation: 0.0,
        s,
        s_eigen: sym_eigen(s),
    };
    let power = |t| Interp::Exp.stretch_at(&local, t);
    let half = power(0.5);
    assert!(
        (half * half - s)
            .to_cols_array()
            .iter()
            .all(|e| e.abs() < 1e-12)
    );
    assert!(
        (power(1.0) - s)
            .to_cols_array()
            .iter()
            .all(|e| e.abs() < 1e-12)
    );
    let root = sym_apply(s, f64::sqrt);
    assert!(
        (root - half)
            .to_cols_array()
            .iter()
            .all(|e| e.abs() < 1e-12)
    );
}

/// The plane's parameters leave out the space-only `tets`, space's keep it, and both read
/// back (without `tets`, the default).
#[test]
fn params_name_tets_in_space_only() {
    use crate::mesh::tetrise::TetMode;
    let options = InterpolateOptions {
        tets: TetMode::Edge,
        ..InterpolateOptions::default()
    };
    let plane = Plane::params(&options);
    assert!(plane.get("tets").is_none());
    assert_eq!(plane["interp"], "polar");
    let back: InterpolateOptions = serde_json::from_value(plane).expect("reads back");
    assert_eq!(back.tets, TetMode::default());
    let space = Space::params(&options);
    assert_eq!(space["tets"], "edge");
    let back: InterpolateOptions = serde_json::from_value(space).expect("reads back");
    assert_eq!(back, options);
}

/// A pin outside the pair is refused naming the option field.
#[test]
fn a_missing_pinned_vertex_names_the_constraint() {
    let options = InterpolateOptions {
        constraint: Constraint::Pin(7),
        ..InterpolateOptions::default()
    };
    let e = options.validate(3).expect_err("refused");
    assert!(e.to_string().contains("constraint"), "{e}");
}
