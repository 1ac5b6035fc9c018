//! Where a command's pair comes from: a pair or outline file, two SVG or OBJ files, or a
//! built-in example, loaded in the plane or in space, with the record of it kept in
//! `trajectory.json`.

use std::path::PathBuf;

use shapemorph::AnyPair;
use shapemorph::input::builtin;
use shapemorph::input::prepare::{self, Source};
use shapemorph::{Error, Pair, Trajectory};

use crate::args::{Flags, InputArgs};

/// The pair and where it came from; `P` is `DVec2` for plane shapes, `DVec3` for meshes.
pub struct Input<P = glam::DVec2> {
    pub pair: Pair<P>,
    /// The name for default output folders.
    pub name: String,
    /// Where the pair came from, as recorded in trajectory.json.
    pub record: serde_json::Value,
    /// The pair file, if it came from one.
    pub path: Option<PathBuf>,
    /// The source OBJ file, parsed, when the pair came from two OBJ files (for `--obj`).
    pub obj: Option<shapemorph::input::obj::ObjTemplate>,
    /// The canvas of the input SVG files (`Trajectory::view_box`), when the pair came from
    /// two SVG files.
    pub view_box: Option<[f64; 4]>,
}

/// An input of either dimension.
pub enum AnyInput {
    /// A pair of plane shapes.
    Plane(Input),
    /// A pair of meshes in space.
    Space(Input<glam::DVec3>),
}

impl AnyInput {
    /// The input's name, for default output folders.
    pub fn name(&self) -> &str {
        match self {
            AnyInput::Plane(i) => &i.name,
            AnyInput::Space(i) => &i.name,
        }
    }

    /// Loads the pair named by the arguments, in the plane or in space.
    pub fn load(input: &InputArgs) -> Result<AnyInput, Error> {
        if !input.keys.is_empty() {
            return Err(Error::option(
                "keys",
                "is read by `morph interpolate` and `morph simulate` only (`morph blend` takes --shapes)",
            ));
        }
        let mut obj = None;
        let mut view_box = None;
        let (pair, name, record, path) = if let (Some(a), Some(b)) = (&input.source, &input.target)
        {
            let pair;
            let files = Source::Files(a.clone(), b.clone());
            (pair, obj) = prepare::load_with_obj(&files, &input.prepare_options())?;
            view_box = prepare::view_box(&files, input.fit)?;
            let record = serde_json::json!({ "source": a, "target": b, "points": input.points, "vertices": input.vertices, "refine": input.refine, "fit": input.fit.name() });
            (pair, None, record, Some(a.clone()))
        } else if let Some(path) = &input.input {
            let pair = prepare::load_any(&Source::File(path.clone()), &input.prepare_options())?;
            let stem = shapemorph::input::read::file_stem(path).unwrap_or_else(|| "pair".into());
            (
                pair,
                Some(stem),
                serde_json::json!({ "file": path }),
                Some(path.clone()),
            )
        } else {
            let name = input.example.as_deref().unwrap_or_default();
            let pair = match builtin::find(name) {
                Some(example) => example.build(),
                None => {
                    let names: Vec<&str> = builtin::ALL.iter().map(|e| e.name).collect();
                    return Err(Error::option(
                        "example",
                        format!(
                            "no built-in pair '{name}' (there are: {})",
                            names.join(", ")
                        ),
                    ));
                }
            };
            (
                pair,
                Some(name.to_owned()),
                serde_json::json!({ "example": name }),
                None,
            )
        };
        Ok(match pair {
            AnyPair::Plane(pair) => AnyInput::Plane(Input {
                obj,
                view_box,
                ..Input::named(pair, name, record, path)
            }),
            AnyPair::Space(pair) => AnyInput::Space(Input {
                obj,
                ..Input::named(pair, name, record, path)
            }),
        })
    }
}

impl Input {
    /// Loads a pair in the plane; a mesh in space is refused, for the commands that are 2D only.
    pub fn load(input: &InputArgs) -> Result<Input, Error> {
        match AnyInput::load(input)? {
            AnyInput::Plane(input) => Ok(input),
            AnyInput::Space(_) => {
                let field = if input.example.is_some() {
                    "example"
                } else if input.source.is_some() {
                    "source"
                } else {
                    "input"
                };
                Err(Error::option(
                    field,
                    "this is a 3D pair (a mesh in space), and this command works on 2D pairs only",
                ))
            }
        }
    }
}

impl<P: shapemorph::Point> Input<P> {
    /// The input of `pair`: named by the pair's own name, else `fallback`, else "pair".
    pub fn named(
        pair: Pair<P>,
        fallback: Option<String>,
        record: serde_json::Value,
        path: Option<PathBuf>,
    ) -> Input<P> {
        let name = pair
            .name()
            .map(str::to_owned)
            .or(fallback)
            .unwrap_or_else(|| "pair".into());
        Input {
            pair,
            name,
            record,
            path,
            obj: None,
            view_box: None,
        }
    }

    /// A method's complaint about the pair, naming the pair file when there is one.
    pub fn blame(&self, error: Error) -> Error {
        match (error, &self.path) {
            (Error::Pair { defect, .. }, Some(path)) => Error::Input {
                path: path.clone(),
                defect,
            },
            (error, _) => error,
        }
    }

    /// Records the input and the flags in effect in a trajectory's params, and the input
    /// SVG files' canvas in its `view_box`.
    pub fn record_in(&self, trajectory: &mut Trajectory<P>, flags: &Flags) {
        trajectory.view_box = self.view_box;
        if let serde_json::Value::Object(map) = &mut trajectory.params {
            map.insert("input".into(), self.record.clone());
            map.insert("flags".into(), serde_json::Value::Object(flags.clone()));
        }
    }
}

/// The shapes `values` name (for `interpolate --keys` and `blend --shapes`, whose flag is
/// `field`): one shapes file or built-in key set, two or more OBJ poses with the same faces,
/// two or more SVG files or one or more outline files (meshed compatibly in all, see
/// `shapes_from_svgs`); with the name for default output folders.
pub fn load_shapes(
    values: &[String],
    field: &'static str,
    options: &shapemorph::input::prepare::PrepareOptions,
) -> Result<(shapemorph::mesh::shapes::AnyShapes, String), Error> {
    use shapemorph::input::shapes_file;
    use shapemorph::mesh::shapes::AnyShapes;
    let is_obj = |v: &String| {
        std::path::Path::new(v)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
    };
    let has_ext = |v: &String, ext: &str| {
        std::path::Path::new(v)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(ext))
    };
    // An outline file (docs/formats.md) is JSON with `source_outline`; a shapes file is not.
    let is_outline = |v: &String| {
        has_ext(v, "json")
            && shapemorph::input::read::read_input(
                std::path::Path::new(v),
                shapemorph::input::read::MAX_INPUT_BYTES,
            )
            .is_ok_and(|t| shapemorph::input::outline::is_outline_json(&t))
    };
    let stem = |v: &str| {
        shapemorph::input::read::file_stem(std::path::Path::new(v))
            .unwrap_or_else(|| "shapes".to_owned())
    };
    let shapes = match values {
        [one] if !std::path::Path::new(one).exists() && !is_obj(one) => builtin::key_set(one)
            .ok_or_else(|| {
                let names: Vec<&str> = builtin::KEY_SETS.iter().map(|k| k.name).collect();
                Error::option(
                    field,
                    format!(
                        "'{one}' is neither a file nor a built-in key set (there are: {})",
                        names.join(", ")
                    ),
                )
            })?,
        many if many.len() >= 2 && many.iter().all(|v| has_ext(v, "svg")) => {
            let paths: Vec<PathBuf> = many.iter().map(PathBuf::from).collect();
            AnyShapes::Plane(shapemorph::input::prepare::shapes_from_svgs(
                &paths, options,
            )?)
        }
        many if !many.is_empty() && many.iter().all(is_outline) => {
            let paths: Vec<PathBuf> = many.iter().map(PathBuf::from).collect();
            AnyShapes::Plane(shapemorph::input::prepare::shapes_from_outlines(
                &paths, options,
            )?)
        }
        [one] if !is_obj(one) => shapes_file::load(std::path::Path::new(one))?,
        many if many.len() >= 2 && many.iter().all(is_obj) => {
            let paths: Vec<PathBuf> = many.iter().map(PathBuf::from).collect();
            shapes_file::load_obj_poses(&paths, Some(stem(&many[0])))?
        }
        _ => {
            return Err(Error::option(
                field,
                "give one shapes file or built-in key set, two or more OBJ poses or SVG files, \
                 or outline files"
                    .to_owned(),
            ));
        }
    };
    let name = match &shapes {
        AnyShapes::Plane(s) => s.name().map(str::to_owned),
        AnyShapes::Space(s) => s.name().map(str::to_owned),
    }
    .unwrap_or_else(|| stem(&values[0]));
    Ok((shapes, name))
}
