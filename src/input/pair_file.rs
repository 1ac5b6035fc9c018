//! The pair file (conventions §5): JSON text ↔ a validated [`Pair`] of the plane or of space,
//! with its optional per-triangle fill colours (`"colours"`, [`crate::record::colours`]).
//!
//! The model and its checks live in [`crate::mesh::pair`] and read no files; this module is the
//! file format on top of them: the serde form (`PairFile`, unknown keys refused, an object
//! and nothing else), the dimension sniffing ([`dimension_of`]) and bounded reading through
//! [`crate::input::read`]. Parse errors are [`PairError::Json`] and [`PairError::NotObject`];
//! everything after parsing is the model's own validation ([`Pair::from_raw`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::input::read::{MAX_INPUT_BYTES, read_input};
use crate::math::point::Point;
use crate::mesh::colour::Colour;
use crate::mesh::pair::{Pair, PairError};

/// The on-disk pair format of conventions §5 (before validation); unknown keys are refused.
#[derive(Serialize, Deserialize)]
#[serde(bound(deserialize = "P: Point"), deny_unknown_fields)]
struct PairFile<P> {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    source: Vec<P>,
    target: Vec<P>,
    triangles: Vec<[i64; 3]>,
    /// Per triangle, its fill colour in the source and in the target (optional).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::record::colours::per_triangle"
    )]
    colours: Option<Vec<[Colour; 2]>>,
}

/// The number of coordinates of the first source point of a pair file's JSON text (2 or 3),
/// or `None` when the text is not a pair file with a first point; for choosing the point type
/// of [`parse`] before parsing.
pub fn dimension_of(text: &str) -> Option<usize> {
    #[derive(Deserialize)]
    struct Head {
        source: Vec<serde_json::Value>,
    }
    let head: Head = serde_json::from_str(text).ok()?;
    head.source.first()?.as_array().map(Vec::len)
}

/// Refuses JSON text that is not an object: serde reads a struct from an array too, and a
/// pair file has one documented form.
fn json_object(text: &str) -> Result<(), PairError> {
    let found = match text
        .trim_start_matches([' ', '\t', '\n', '\r'])
        .chars()
        .next()
    {
        Some('{') | None => return Ok(()),
        Some('[') => "an array",
        Some('"') => "a string",
        Some('t' | 'f') => "a boolean",
        Some('n') => "null",
        Some('-' | '0'..='9') => "a number",
        // Not JSON at all: the parser names the defect and its place.
        Some(_) => return Ok(()),
    };
    Err(PairError::NotObject { found })
}

/// Parses and validates a pair from the JSON text of a pair file (`P` = `DVec2` or `DVec3`).
pub fn parse<P: Point>(text: &str) -> Result<Pair<P>, PairError> {
    json_object(text)?;
    let file: PairFile<P> =
        serde_json::from_str(text).map_err(|e| PairError::Json(e.to_string()))?;
    Pair::from_raw(file.name, file.source, file.target, &file.triangles)?.with_colours(file.colours)
}

/// Reads and validates a pair file; errors name the file.
pub fn load<P: Point>(path: &Path) -> Result<Pair<P>> {
    let text = read_input(path, MAX_INPUT_BYTES)?;
    parse(&text).map_err(|defect| Error::Input {
        path: path.to_owned(),
        defect,
    })
}

/// The pair as pair-file JSON (compact; [`parse`] reads it back to an equal pair).
pub fn to_json<P: Point>(pair: &Pair<P>) -> String {
    let file = PairFile {
        name: pair.name().map(str::to_owned),
        source: pair.source().to_vec(),
        target: pair.target().to_vec(),
        triangles: pair
            .triangles()
            .iter()
            .map(|t| t.map(|i| i as i64))
            .collect(),
        colours: pair.colours().map(<[_]>::to_vec),
    };
    // Serialising plain numbers and strings cannot fail.
    serde_json::to_string(&file).unwrap_or_default()
}

/// The pair file as methods of [`Pair`], for callers that start from the model: defined here,
/// in the input layer, because reading and writing files is input's business.
impl<P: Point> Pair<P> {
    /// Parses a pair file's text: [`parse`].
    pub fn from_json(text: &str) -> Result<Pair<P>, PairError> {
        parse(text)
    }

    /// Reads and validates a pair file: [`load`].
    pub fn load(path: &Path) -> Result<Pair<P>> {
        load(path)
    }

    /// The pair as a pair file's text: [`to_json`].
    pub fn to_json(&self) -> String {
        to_json(self)
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec2, DVec3};

    use super::*;
    use crate::mesh::pair::Side;

    const SQUARE: &str = r#"{"name": "sq",
        "source": [[0,0],[1,0],[1,1],[0,1]],
        "target": [[0,0],[2,0],[2,1],[0,1]],
        "triangles": [[0,1,2],[0,2,3]]}"#;

    fn defect(text: &str) -> PairError {
        parse::<DVec2>(text).expect_err("should be refused")
    }

    #[test]
    fn parses_and_round_trips() {
        let p = parse::<DVec2>(SQUARE).expect("valid");
        assert_eq!(p.name(), Some("sq"));
        assert_eq!(p.vertex_count(), 4);
        assert_eq!(p.target()[1], DVec2::new(2.0, 0.0));
        assert_eq!(parse(&to_json(&p)).expect("round trip"), p);
    }

    #[test]
    fn colours_round_trip_and_a_file_without_them_is_written_unchanged() {
        // A pair file as written before colours existed: read, written back byte for byte.
        let old = r#"{"name":"sq","source":[[0.0,0.0],[1.0,0.0],[1.0,1.0],[0.0,1.0]],"target":[[0.0,0.0],[2.0,0.0],[2.0,1.0],[0.0,1.0]],"triangles":[[0,1,2],[0,2,3]]}"#;
        let p = parse::<DVec2>(old).expect("valid");
        assert_eq!(p.colours(), None);
        assert_eq!(to_json(&p), old);
        // With colours: one [source, target] pair per triangle, alpha only when not opaque.
        let text = old.replace(
            "]]}",
            r##"]],"colours":[["#ff0000","#0000FF80"],["#00ff00","#00ff00"]]}"##,
        );
        let p = parse::<DVec2>(&text).expect("valid");
        let (red, green) = (Colour::rgb(255, 0, 0), Colour::rgb(0, 255, 0));
        let blue = Colour {
            a: 0x80,
            ..Colour::rgb(0, 0, 255)
        };
        assert_eq!(p.colours(), Some(&[[red, blue], [green, green]][..]));
        let written = to_json(&p);
        assert!(
            written.ends_with(r##""colours":[["#ff0000","#0000ff80"],["#00ff00","#00ff00"]]}"##),
            "{written}"
        );
        assert_eq!(parse(&written).expect("round trip"), p);
        // One entry per triangle, and hex text only.
        let short = old.replace("]]}", r##"]],"colours":[["#ff0000","#0000ff"]]}"##);
        assert_eq!(
            defect(&short),
            PairError::ColourCount {
                colours: 1,
                triangles: 2
            }
        );
        let named = text.replace(r##""#00ff00","#00ff00""##, r##""#00ff00","green""##);
        let message = defect(&named).to_string();
        assert!(
            message.contains("colour 'green' of triangle 1 is not #rrggbb or #rrggbbaa"),
            "{message}"
        );
        // Alignment keeps them.
        let moved = p
            .with_source(p.source().iter().map(|v| *v + DVec2::X).collect())
            .expect("valid");
        assert_eq!(moved.colours(), p.colours());
    }

    #[test]
    fn a_mesh_in_space_is_the_same_format_with_three_coordinates() {
        let text = r#"{"source": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]],
            "target": [[0,0,0],[2,0,0],[0,2,0],[0,0,2]],
            "triangles": [[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}"#;
        assert_eq!(dimension_of(text), Some(3));
        assert_eq!(dimension_of(SQUARE), Some(2));
        let p = parse::<DVec3>(text).expect("a tetrahedron's surface");
        assert_eq!(p.target()[3], DVec3::new(0.0, 0.0, 2.0));
        assert_eq!(parse(&to_json(&p)).expect("round trip"), p);
        assert!(matches!(parse::<DVec2>(text), Err(PairError::Json(_))));
        // Collinear points make a degenerate face in space too.
        let flat = r#"{"source": [[0,0,0],[1,1,1],[2,2,2]], "target": [[0,0,0],[1,0,0],[0,1,0]],
            "triangles": [[0,1,2]]}"#;
        assert_eq!(
            parse::<DVec3>(flat),
            Err(PairError::Degenerate {
                side: Side::Source,
                triangle: 0
            })
        );
    }

    #[test]
    fn unknown_keys_and_other_forms_are_refused() {
        let typo = SQUARE.replace("\"triangles\"", "\"triangles\": [[0,1,2]], \"tirangles\"");
        let message = defect(&typo).to_string();
        assert!(
            message.contains("unknown field `tirangles`")
                && message.contains("`name`, `source`, `target`, `triangles`"),
            "{message}"
        );
        // serde reads a struct from an array of its fields: the array form is refused.
        let array = r#" [ "sq", [[0,0],[1,0],[1,1],[0,1]], [[0,0],[2,0],[2,1],[0,1]],
            [[0,1,2],[0,2,3]] ]"#;
        assert_eq!(defect(array), PairError::NotObject { found: "an array" });
        assert!(
            defect(array)
                .to_string()
                .contains("a pair file is a JSON object")
        );
        assert_eq!(defect("42"), PairError::NotObject { found: "a number" });
        assert_eq!(defect("\n null"), PairError::NotObject { found: "null" });
        assert!(matches!(defect(""), PairError::Json(_)));
        assert!(matches!(
            parse::<DVec3>(&array.replace("[0,0]", "[0,0,0]")),
            Err(PairError::NotObject { .. })
        ));
    }
}
