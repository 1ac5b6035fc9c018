//! The built-in examples: one registry ([`ALL`]) of every example, in the plane and in space,
//! each with its name, its dimension, a one-line description and its builder.
//!
//! The builders live in `plane` (bars, disks, a figure, a square: triangle meshes whose target
//! is the source through a known smooth map) and `space` (a tube, a box, an arm: two poses of
//! a closed or open surface mesh). Adding an example is one builder function in one of them and
//! one entry here; `morph examples`, `--example NAME` and the tests that run every example
//! follow from the list.

pub(crate) mod plane;
pub(crate) mod space;

use crate::mesh::pair::{AnyPair, Pair, Pair3};
use crate::mesh::shapes::{AnyShapes, Shapes};

pub use plane::bent_bar;
pub use space::{
    ARM_AXIS_Y, ARM_ELBOW, ARM_ELBOW_LENGTH, BOX_CELLS, BOX_LENGTH, TUBE_LENGTH, TUBE_RADIUS,
    TUBE_RINGS, TUBE_SIDES, bent_tube, raised_arm, tube_faces, twisted_box, voxel_surface,
};

/// How an example is built: a plane pair before validation, or a pair in space.
#[derive(Clone, Copy, Debug)]
enum Builder {
    /// The shapes of a plane example, validated by [`plane::validated`].
    Plane(fn() -> plane::Shapes),
    /// A validated pair in space.
    Space(fn() -> Result<Pair3, crate::mesh::pair::PairError>),
}

/// A built-in example: its name (as `--example` takes it), a one-line description and how to
/// build it, in the plane or in space.
#[derive(Clone, Copy, Debug)]
pub struct Example {
    /// The name [`find`] accepts; also the built pair's name.
    pub name: &'static str,
    /// What the example shows, in one line.
    pub description: &'static str,
    /// Its builder, which also says its dimension.
    builder: Builder,
}

impl Example {
    /// 2 for an example in the plane, 3 for one in space.
    pub fn dimension(&self) -> usize {
        match self.builder {
            Builder::Plane(_) => 2,
            Builder::Space(_) => 3,
        }
    }

    /// The example's pair, built afresh (identical on every call).
    pub fn build(&self) -> AnyPair {
        match self.builder {
            Builder::Plane(shapes) => AnyPair::Plane(plane::validated(self.name, shapes())),
            Builder::Space(pair) => AnyPair::Space(
                pair().expect("the built-in 3D examples are valid (checked by space's tests)"),
            ),
        }
    }

    /// The pair when the example is in the plane.
    pub fn pair2(&self) -> Option<Pair> {
        match self.build() {
            AnyPair::Plane(pair) => Some(pair),
            AnyPair::Space(_) => None,
        }
    }

    /// The pair when the example is in space.
    pub fn pair3(&self) -> Option<Pair3> {
        match self.builder {
            Builder::Space(_) => match self.build() {
                AnyPair::Space(pair) => Some(pair),
                AnyPair::Plane(_) => None,
            },
            Builder::Plane(_) => None,
        }
    }
}

/// Every built-in example, the plane ones first, each group simplest first.
pub const ALL: &[Example] = &[
    Example {
        name: "bar-bend-90",
        description: "a 10×2 bar (20×4 cells) bent into a quarter circle, centre line keeping its length",
        builder: Builder::Plane(plane::bar_bend_90),
    },
    Example {
        name: "bar-bend-180",
        description: "the bar bent into a half circle (a U), centre line keeping its length",
        builder: Builder::Plane(plane::bar_bend_180),
    },
    Example {
        name: "bar-bend-300",
        description: "the bar bent 300°, nearly closing into a ring of inner radius ≈ 0.91",
        builder: Builder::Plane(plane::bar_bend_300),
    },
    Example {
        name: "disk-twist",
        description: "a ring-meshed unit disk twisted by 90°·r about its centre (area-preserving)",
        builder: Builder::Plane(plane::disk_twist),
    },
    Example {
        name: "disk-squash",
        description: "the unit disk squashed into an ellipse: x × 1.6, y × 0.55, turned by 10°",
        builder: Builder::Plane(plane::disk_squash),
    },
    Example {
        name: "figure-arm",
        description: "a gingerbread figure raising its right arm by 100° at the shoulder",
        builder: Builder::Plane(plane::figure_arm),
    },
    Example {
        name: "square-rotate-150",
        description: "a 2×2 square turned rigidly by 150° (no deformation: a sanity check)",
        builder: Builder::Plane(plane::square_rotate_150),
    },
    Example {
        name: "tube-bend-90",
        description: "an open tube (length 4, radius 0.3; 24×12 quads) bent by 90°, its axis keeping its length",
        builder: Builder::Space(space::tube_bend_90),
    },
    Example {
        name: "tube-bend-270",
        description: "the tube bent by 270° into three quarters of a ring",
        builder: Builder::Space(space::tube_bend_270),
    },
    Example {
        name: "box-twist-90",
        description: "a closed box (4 × 1 × 1; 16×4×4 cells) twisted by 90° about its long axis, linearly along its length",
        builder: Builder::Space(space::box_twist_90),
    },
    Example {
        name: "arm-raise-90",
        description: "a closed block with an arm (0.5 × 0.5, 2.5 long) that bends up by 90° at an elbow; the block and upper arm stay put",
        builder: Builder::Space(space::arm_raise_90),
    },
];

/// A built-in key set: several poses of one mesh, for keyframe sequences (`morph interpolate
/// --keys`) and blends (`morph blend`), as `--keys NAME` / `--shapes NAME` take it.
#[derive(Clone, Copy, Debug)]
pub struct KeySet {
    /// The name [`key_set`] accepts; also the built set's name.
    pub name: &'static str,
    /// What the poses are, in one line.
    pub description: &'static str,
    /// The dimension, 2 or 3.
    pub dimension: usize,
    /// The poses' bend angles after the straight pose (degrees).
    degrees: &'static [f64],
}

impl KeySet {
    /// The key set's shapes, built afresh (identical on every call).
    pub fn build(&self) -> AnyShapes {
        let named = |k: usize| {
            Some(if k == 0 {
                "straight".to_owned()
            } else {
                format!("bend {}", self.degrees[k - 1])
            })
        };
        let message = "the built-in key sets are valid (checked by builtin's tests)";
        if self.dimension == 2 {
            let (triangles, poses) = plane::bar_poses(self.degrees);
            let poses = poses
                .into_iter()
                .enumerate()
                .map(|(k, p)| (named(k), p))
                .collect();
            AnyShapes::Plane(
                Shapes::new(Some(self.name.to_owned()), &triangles, poses).expect(message),
            )
        } else {
            let (triangles, poses) = space::tube_poses(self.degrees).expect(message);
            let poses = poses
                .into_iter()
                .enumerate()
                .map(|(k, p)| (named(k), p))
                .collect();
            AnyShapes::Space(
                Shapes::new(Some(self.name.to_owned()), &triangles, poses).expect(message),
            )
        }
    }
}

/// Every built-in key set.
pub const KEY_SETS: &[KeySet] = &[
    KeySet {
        name: "bar-keys",
        description: "the 10×2 bar straight, bent by 90°, then by 180° (a U): three keys",
        dimension: 2,
        degrees: &[90.0, 180.0],
    },
    KeySet {
        name: "bar-four",
        description: "the bar straight, bent 90° one way, 90° the other way, and 180°: four shapes",
        dimension: 2,
        degrees: &[90.0, -90.0, 180.0],
    },
    KeySet {
        name: "tube-keys",
        description: "the open tube straight, bent by 90° one way, then 90° the other way: three keys",
        dimension: 3,
        degrees: &[90.0, -90.0],
    },
];

/// The built-in key set called `name`, built.
pub fn key_set(name: &str) -> Option<AnyShapes> {
    KEY_SETS.iter().find(|k| k.name == name).map(KeySet::build)
}

/// The example called `name`, of either dimension.
pub fn find(name: &str) -> Option<&'static Example> {
    ALL.iter().find(|e| e.name == name)
}

/// The plane example called `name`, built; `None` for an unknown name or an example in space.
pub fn example(name: &str) -> Option<Pair> {
    find(name)?.pair2()
}

/// The built-in pair in space called `name`, if there is one (as [`example`] in the plane).
pub fn space_example(name: &str) -> Option<Pair3> {
    find(name)?.pair3()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_registry_lists_every_example_once_with_its_dimension() {
        let names: Vec<&str> = ALL.iter().map(|e| e.name).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "{names:?}");
        let planes = ALL.iter().take_while(|e| e.dimension() == 2).count();
        assert_eq!(planes, 7);
        assert!(ALL[planes..].iter().all(|e| e.dimension() == 3));
        assert!(ALL.iter().all(|e| !e.description.is_empty()));
        for e in ALL {
            let (two, three) = (e.pair2(), e.pair3());
            assert_eq!(
                (two.is_some(), three.is_some()),
                (e.dimension() == 2, e.dimension() == 3)
            );
            let name = two
                .as_ref()
                .map(|p| p.name())
                .or(three.as_ref().map(|p| p.name()));
            assert_eq!(
                name,
                Some(Some(e.name)),
                "the pair is named after its entry"
            );
        }
        assert!(find("no-such-example").is_none());
        assert!(find("").is_none());
        assert!(example("tube-bend-90").is_none());
    }
}
