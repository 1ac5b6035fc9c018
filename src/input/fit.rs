//! Bringing two drawings to one size before they are matched: a 24-unit icon and a 512-unit icon
//! are the same icon at two scales, and a morph between them should not grow out of a corner.
//!
//! [`Fit`] chooses the box of each file that is mapped onto the other's: the `viewBox` (the
//! canvas the file is drawn on, as two icons show at one CSS size; the default for two SVG
//! files), the painted shape's bounding box, or nothing (coordinates as drawn). The target is
//! mapped onto the source by one uniform scale and a translation that puts its box's centre on
//! the source box's centre, the box fitting inside the source's (SVG's `xMidYMid meet`), so
//! the source keeps its coordinates and the frames are drawn in them. Boxes of one height (the
//! glyphs of one font, each as wide as its advance) or one width are scaled by that dimension,
//! so they keep their sizes.

use glam::DVec2;

use crate::math::geometry::Bounds;

/// Which box of each file is mapped onto the other's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Fit {
    /// Each file's canvas (`viewBox`, or `width` × `height`) onto the other's.
    #[default]
    #[cfg_attr(
        feature = "cli",
        value(
            name = "viewbox",
            help = "Each file's viewBox onto the other's (as two icons show at one size)"
        )
    )]
    #[serde(rename = "viewbox")]
    ViewBox,
    /// The painted shapes' bounding boxes onto each other.
    #[cfg_attr(
        feature = "cli",
        value(help = "The shapes' bounding boxes onto each other")
    )]
    Bbox,
    /// Coordinates as drawn.
    #[cfg_attr(feature = "cli", value(help = "Coordinates as drawn"))]
    None,
}

impl Fit {
    /// The option's name as the command line and the run files write it.
    pub fn name(&self) -> &'static str {
        match self {
            Fit::ViewBox => "viewbox",
            Fit::Bbox => "bbox",
            Fit::None => "none",
        }
    }
}

/// A uniform scale and a translation: `p ↦ scale · p + shift`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// The scale factor (positive).
    pub scale: f64,
    /// The translation, after scaling.
    pub shift: DVec2,
}

impl Similarity {
    /// The map that changes nothing.
    pub const IDENTITY: Similarity = Similarity {
        scale: 1.0,
        shift: DVec2::ZERO,
    };

    /// The mapped point.
    pub fn apply(&self, p: DVec2) -> DVec2 {
        self.scale * p + self.shift
    }

    /// The map taking box `from` onto box `onto`: the largest uniform scale that fits `from`
    /// inside `onto`, centres matched. Boxes without area in both directions are scaled by
    /// their larger extent; an empty or point box gives the identity.
    pub fn fitting(from: &Bounds, onto: &Bounds) -> Similarity {
        if from.is_empty() || onto.is_empty() {
            return Similarity::IDENTITY;
        }
        let (a, b) = (from.size(), onto.size());
        let ratio = |x: f64, y: f64| (x > 0.0 && y > 0.0).then(|| y / x);
        let scale = match (ratio(a.x, b.x), ratio(a.y, b.y)) {
            // Boxes of one height or one width (glyphs of one font: one height, their own
            // advances) are scaled by that dimension, so they keep their relative sizes.
            (Some(sx), Some(sy)) if a.y == b.y || a.x == b.x => {
                if a.y == b.y {
                    sy
                } else {
                    sx
                }
            }
            (Some(sx), Some(sy)) => sx.min(sy),
            (Some(s), None) | (None, Some(s)) => s,
            (None, None) => return Similarity::IDENTITY,
        };
        if !(scale.is_finite() && scale > 0.0) {
            return Similarity::IDENTITY;
        }
        if scale == 1.0 && from.center() == onto.center() {
            return Similarity::IDENTITY;
        }
        Similarity {
            scale,
            shift: onto.center() - scale * from.center(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds(x0: f64, y0: f64, x1: f64, y1: f64) -> Bounds {
        Bounds {
            min: DVec2::new(x0, y0),
            max: DVec2::new(x1, y1),
        }
    }

    #[test]
    fn a_box_is_fitted_inside_another_centred() {
        // A 512-unit square onto a 24-unit square: scale 24/512, corners onto corners.
        let s = Similarity::fitting(
            &bounds(0.0, -512.0, 512.0, 0.0),
            &bounds(0.0, -24.0, 24.0, 0.0),
        );
        assert_eq!(s.scale, 24.0 / 512.0);
        assert!((s.apply(DVec2::new(512.0, -512.0)) - DVec2::new(24.0, -24.0)).length() < 1e-12);
        assert!(s.apply(DVec2::ZERO).length() < 1e-12);
        // A wide box (4 × 1) onto a square (2 × 2): width limits, scale 1/2, centred vertically.
        let s = Similarity::fitting(&bounds(0.0, 0.0, 4.0, 1.0), &bounds(0.0, 0.0, 2.0, 2.0));
        assert_eq!(s.scale, 0.5);
        assert_eq!(s.apply(DVec2::new(0.0, 0.0)), DVec2::new(0.0, 0.75));
        assert_eq!(s.apply(DVec2::new(4.0, 1.0)), DVec2::new(2.0, 1.25));
        // Equal boxes: the identity, bit for bit.
        let b = bounds(1.0, 2.0, 3.0, 5.0);
        assert_eq!(Similarity::fitting(&b, &b), Similarity::IDENTITY);
        assert_eq!(
            Similarity::fitting(&Bounds::EMPTY, &b),
            Similarity::IDENTITY
        );
        // One height, another width (two glyphs of one font): no scale, centres matched.
        let s = Similarity::fitting(&bounds(0.0, 0.0, 6.0, 10.0), &bounds(0.0, 0.0, 5.0, 10.0));
        assert_eq!((s.scale, s.shift), (1.0, DVec2::new(-0.5, 0.0)));
        // A flat box (a horizontal segment) is scaled by its width.
        let s = Similarity::fitting(&bounds(0.0, 0.0, 2.0, 0.0), &bounds(0.0, 0.0, 4.0, 4.0));
        assert_eq!(s.scale, 2.0);
    }
}
