//! The shapes file (docs/formats.md, "The shapes file"): N shapes with one triangle list, for
//! keyframe sequences and blends; and N OBJ poses with the same faces read as one set.
//!
//! The model and its checks are [`crate::mesh::shapes`]; this module is the file format on top
//! (serde form with unknown keys refused, the dimension from the first vertex's coordinate
//! count, bounded reading through [`crate::input::read`]). Every error names the file.

use std::path::{Path, PathBuf};

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::input::obj::{ObjError, ObjTemplate, read_obj_poses};
use crate::input::read::{MAX_INPUT_BYTES, read_input};
use crate::math::point::Point;
use crate::mesh::shapes::{AnyShapes, Shapes};

/// One shape of a shapes file.
#[derive(Serialize, Deserialize)]
#[serde(bound(deserialize = "P: Point"), deny_unknown_fields)]
struct ShapeEntry<P> {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    vertices: Vec<P>,
}

/// The on-disk shapes file (before validation).
#[derive(Serialize, Deserialize)]
#[serde(bound(deserialize = "P: Point"), deny_unknown_fields)]
struct ShapesFile<P> {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    triangles: Vec<[i64; 3]>,
    shapes: Vec<ShapeEntry<P>>,
}

/// The coordinate count of the first vertex of the first shape, if the text has one.
fn dimension_of(text: &str) -> Option<usize> {
    let value: serde_json::Value = serde_json::from_str(text).ok()?;
    value
        .get("shapes")?
        .get(0)?
        .get("vertices")?
        .get(0)?
        .as_array()
        .map(Vec::len)
}

/// Parses and validates a shapes file's text in one dimension; the error is the message.
fn parse_in<P: Point>(text: &str) -> std::result::Result<Shapes<P>, String> {
    if !text.trim_start().starts_with('{') {
        return Err("not a valid shapes file: a shapes file is a JSON object {\"triangles\": ..., \"shapes\": [{\"vertices\": ...}, ...]}".to_owned());
    }
    let file: ShapesFile<P> =
        serde_json::from_str(text).map_err(|e| format!("not a valid shapes file: {e}"))?;
    let shapes = file
        .shapes
        .into_iter()
        .map(|s| (s.name, s.vertices))
        .collect();
    Shapes::from_raw(file.name, &file.triangles, shapes).map_err(|e| e.to_string())
}

/// Parses and validates a shapes file's text, 2D or 3D by the first vertex's coordinate count.
pub fn parse(text: &str) -> std::result::Result<AnyShapes, String> {
    match dimension_of(text) {
        Some(3) => parse_in::<DVec3>(text).map(AnyShapes::Space),
        Some(2) | None => parse_in::<DVec2>(text).map(AnyShapes::Plane),
        Some(n) => Err(format!(
            "not a valid shapes file: vertices have {n} coordinates (2 or 3 expected)"
        )),
    }
}

/// Reads and validates a shapes file; errors name the file and the defect.
pub fn load(path: &Path) -> Result<AnyShapes> {
    let text = read_input(path, MAX_INPUT_BYTES)?;
    parse(&text).map_err(|message| Error::BadFile {
        path: path.to_owned(),
        message,
    })
}

/// The shapes as a shapes file's text (compact; [`parse`] reads it back to equal shapes).
pub fn to_json<P: Point>(shapes: &Shapes<P>) -> String {
    let file = ShapesFile {
        name: shapes.name().map(str::to_owned),
        triangles: shapes
            .triangles()
            .iter()
            .map(|t| t.map(|i| i as i64))
            .collect(),
        shapes: (0..shapes.len())
            .map(|k| ShapeEntry {
                name: shapes.shape_name(k).map(str::to_owned),
                vertices: shapes.shape(k).to_vec(),
            })
            .collect(),
    };
    serde_json::to_string(&file).unwrap_or_default()
}

/// Reads N OBJ poses with the same faces as one set of shapes (in the plane when every file is
/// flat, z = 0, else in space), each shape named after its file's stem; errors name the file.
pub fn load_obj_poses(paths: &[PathBuf], name: Option<String>) -> Result<AnyShapes> {
    let bad = |path: &Path, message: String| Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let mut texts = Vec::with_capacity(paths.len());
    let mut flat = true;
    for path in paths {
        let text = read_input(path, MAX_INPUT_BYTES)?;
        let template = ObjTemplate::parse(&text).map_err(|e| bad(path, e.to_string()))?;
        flat &= template.is_flat();
        texts.push(text);
    }
    fn gather<P: Point>(
        paths: &[PathBuf],
        texts: &[String],
        name: Option<String>,
    ) -> Result<Shapes<P>> {
        let bad = |path: &Path, message: String| Error::BadFile {
            path: path.to_owned(),
            message,
        };
        let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
        let (positions, triangles) = read_obj_poses::<P>(&texts).map_err(|(k, e)| {
            let message = match e {
                ObjError::DifferentFaces { .. } | ObjError::FaceCountMismatch { .. } => format!(
                    "its faces differ from those of {} (the poses of a set must share their faces): {e}",
                    paths[0].display()
                ),
                e => e.to_string(),
            };
            bad(&paths[k], message)
        })?;
        let poses: Vec<(Option<String>, Vec<P>)> = paths
            .iter()
            .zip(positions)
            .map(|(path, points)| (crate::input::read::file_stem(path), points))
            .collect();
        Shapes::new(name, &triangles, poses).map_err(|e| {
            let shape = match &e {
                crate::mesh::shapes::ShapesError::CountMismatch { shape, .. }
                | crate::mesh::shapes::ShapesError::Shape { shape, .. } => *shape,
                crate::mesh::shapes::ShapesError::TooFew { .. } => 0,
            };
            bad(
                paths.get(shape).map_or(Path::new(""), PathBuf::as_path),
                e.to_string(),
            )
        })
    }
    if flat {
        gather(paths, &texts, name).map(AnyShapes::Plane)
    } else {
        gather(paths, &texts, name).map(AnyShapes::Space)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const THREE: &str = r#"{"name": "sq", "triangles": [[0,1,2],[0,2,3]],
        "shapes": [{"name": "a", "vertices": [[0,0],[1,0],[1,1],[0,1]]},
                   {"vertices": [[0,0],[2,0],[2,1],[0,1]]},
                   {"name": "c", "vertices": [[0,0],[1,0],[1,2],[0,2]]}]}"#;

    #[test]
    fn parses_round_trips_and_names_defects() {
        let AnyShapes::Plane(shapes) = parse(THREE).expect("valid") else {
            panic!("plane expected")
        };
        assert_eq!(shapes.len(), 3);
        assert_eq!(shapes.shape_name(0), Some("a"));
        assert_eq!(shapes.shape(2)[2], DVec2::new(1.0, 2.0));
        assert_eq!(parse(&to_json(&shapes)), Ok(AnyShapes::Plane(shapes)));
        let cases = [
            (
                THREE.replace("[1,2],[0,2]", "[1,2]"),
                "shape 2 ('c') has 3 vertices but shape 0 has 4",
            ),
            (
                THREE.replace("[[0,1,2],", "[[0,1,7],"),
                "shape 0 ('a'): triangle 0 has index 7",
            ),
            (
                THREE.replace("[2,1],[0,1]", "[0,0],[0,1]"),
                "shape 1 (unnamed): triangle 0 is degenerate",
            ),
            (
                THREE.replace("\"name\": \"sq\",", "\"nme\": 1,"),
                "unknown field `nme`",
            ),
            ("[1]".to_owned(), "a shapes file is a JSON object"),
            (
                r#"{"triangles": [[0,1,2]], "shapes": [{"vertices": [[0,0],[1,0],[0,1]]}]}"#
                    .to_owned(),
                "1 shape(s) given",
            ),
            (
                r#"{"triangles": [[0,1,2]], "shapes": [{"vertices": [[0,0,0,0]]}]}"#.to_owned(),
                "4 coordinates",
            ),
        ];
        for (text, expected) in cases {
            let e = parse(&text).expect_err(expected);
            assert!(e.contains(expected), "{e} should say {expected}");
        }
    }
}
