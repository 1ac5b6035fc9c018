//! Option field names said as flags. The library knows no command line: its messages name an
//! option by its field in the option structs (`Error::Option { option: "max_iters", .. }`, and
//! `` `weights.area` `` inside a reason, see `shapemorph::Error`). Here each field becomes the
//! flag that sets it (`--max-iters`, `--w-area`), so that `morph`'s messages speak its own
//! language.
//!
//! The flag of a field is found in clap's own command tree, by argument id (the field of the
//! clap struct, which is the library's field name wherever the two agree); [`RENAMED`] lists
//! the few fields whose flag has another id, and `weights.<term>` is `--w-<term>`. A field
//! with no flag (an option the command line does not set) is left as the library wrote it.

use std::borrow::Cow;
use std::sync::OnceLock;

/// Library fields whose flag's argument id is not the field's own name: `(field, arg id)`.
pub const RENAMED: [(&str, &str); 13] = [
    // The weights as a whole ("every weight is 0") are said as the first weight's flag.
    ("weights", "w_shape"),
    ("constraint", "pin"),
    ("consistent_rotations", "no_consistency"),
    ("width", "size"),
    ("height", "size"),
    ("wireframe", "no_wireframe"),
    ("style.wireframe", "no_wireframe"),
    ("target_outline", "no_target_outline"),
    ("azimuth", "view"),
    ("elevation", "view"),
    ("projection", "perspective"),
    ("fov_degrees", "fov"),
    ("projection.fov_degrees", "fov"),
];

/// Every (argument id, spelling) of morph's commands, global flags included: `--long` for a
/// flag, the value name (`SHARD_DIR`) for a positional argument.
fn spellings() -> &'static [(String, String)] {
    static SPELLINGS: OnceLock<Vec<(String, String)>> = OnceLock::new();
    SPELLINGS.get_or_init(|| {
        fn walk(command: &clap::Command, into: &mut Vec<(String, String)>) {
            for arg in command.get_arguments() {
                let id = arg.get_id().as_str().to_owned();
                if let Some(long) = arg.get_long() {
                    into.push((id, format!("--{long}")));
                } else if let Some(name) = arg.get_value_names().and_then(|n| n.first()) {
                    into.push((id, name.to_string()));
                }
            }
            for sub in command.get_subcommands() {
                walk(sub, into);
            }
        }
        let mut root = crate::args::command();
        root.build();
        let mut all = Vec::new();
        walk(&root, &mut all);
        all
    })
}

/// The argument id that sets `field`.
fn arg_id(field: &str) -> Cow<'_, str> {
    if let Some(&(_, id)) = RENAMED.iter().find(|(f, _)| *f == field) {
        return Cow::Borrowed(id);
    }
    match field.strip_prefix("weights.") {
        Some(term) => Cow::Owned(format!("w_{term}")),
        None => Cow::Borrowed(field),
    }
}

/// The flag (`--max-iters`) that sets the option field `field` (`max_iters`), if morph has
/// one (or the value name of the positional argument, `SHARD_DIR` for `shards`); a field
/// already spelt as one of morph's flags or value names (`--step`) is itself.
pub fn flag(field: &str) -> Option<String> {
    if spellings().iter().any(|(_, s)| s == field) {
        return Some(field.to_owned());
    }
    let id = arg_id(field);
    spellings()
        .iter()
        .find(|(i, _)| *i == id)
        .map(|(_, spelt)| spelt.clone())
}

/// The flag of `field`, or the field itself when no flag sets it.
pub fn flag_or_field(field: &str) -> String {
    flag(field).unwrap_or_else(|| field.to_owned())
}

/// `text` with every backticked option field (`` `step` ``) said as its flag (`--step`);
/// anything else in backticks (`` `morph simulate` ``) is kept as it is.
pub fn render(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('`') {
        out.push_str(&rest[..open]);
        let after = &rest[open + 1..];
        match after.find('`') {
            Some(close) => {
                let inner = &after[..close];
                match flag(inner) {
                    Some(flag) => out.push_str(&flag),
                    None => {
                        out.push('`');
                        out.push_str(inner);
                        out.push('`');
                    }
                }
                rest = &after[close + 1..];
            }
            None => {
                out.push_str(&rest[open..]);
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use shapemorph::Error;

    /// What morph prints for a library error (without the `morph: ` prefix).
    fn said(error: Error) -> String {
        crate::print::message(&anyhow::Error::from(error))
    }

    #[test]
    fn fields_become_flags() {
        for (field, expected) in [
            ("step", "--step"),
            ("max_iters", "--max-iters"),
            ("log_every", "--log-every"),
            ("weights.area", "--w-area"),
            ("weights.volume", "--w-volume"),
            ("interp", "--interp"),
            ("size", "--size"),
            ("width", "--size"),
            ("strip_frames", "--strip-frames"),
            ("match_mode", "--match"),
            ("fit", "--fit"),
            ("constraint", "--pin"),
            ("fov_degrees", "--fov"),
            ("--step", "--step"),
            ("shards", "SHARD_DIR"),
            ("SHARD_DIR", "SHARD_DIR"),
        ] {
            assert_eq!(flag(field).as_deref(), Some(expected), "{field}");
        }
        assert_eq!(flag("corner_angle"), None);
        assert_eq!(flag("--no-such-flag"), None);
    }

    #[test]
    fn every_renamed_field_has_a_flag() {
        for (field, id) in RENAMED {
            assert!(flag(field).is_some(), "{field} → {id} is no flag of morph");
        }
        for term in ["shape", "edge", "area", "volume", "centroid"] {
            assert!(flag(&format!("weights.{term}")).is_some(), "{term}");
        }
    }

    #[test]
    fn backticked_fields_are_rendered_and_the_rest_kept() {
        assert_eq!(
            render("try a smaller `step`, e.g. 1.250e-2, or `stepper` adaptive"),
            "try a smaller --step, e.g. 1.250e-2, or --stepper adaptive"
        );
        assert_eq!(
            render("weights nearer 1 (`weights.shape`, `weights.area`)"),
            "weights nearer 1 (--w-shape, --w-area)"
        );
        assert_eq!(
            render("for `morph simulate`, not `corner_angle`; a lone ` stays"),
            "for `morph simulate`, not `corner_angle`; a lone ` stays"
        );
        assert_eq!(render("`--frames` and `size`"), "--frames and --size");
    }

    #[test]
    fn option_errors_of_the_library_name_flags() {
        let step = shapemorph::SimulateOptions {
            step: -1.0,
            ..Default::default()
        };
        assert_eq!(
            said(step.validate().expect_err("a negative step")),
            "invalid option --step: -1 is not a finite step > 0"
        );
        let iters = shapemorph::SimulateOptions {
            max_iters: usize::MAX,
            ..Default::default()
        };
        assert!(
            said(iters.validate().expect_err("too many iterations"))
                .starts_with("invalid option --max-iters: ")
        );
        let area = shapemorph::SimulateOptions {
            weights: shapemorph::Weights {
                area: -1.0,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(
            said(area.validate().expect_err("a negative weight"))
                .starts_with("invalid option --w-area: ")
        );
        let size = shapemorph::RenderOptions {
            width: 0,
            ..Default::default()
        };
        assert!(
            said(size.validate().expect_err("a zero width")).starts_with("invalid option --size: ")
        );
        let view = shapemorph::render::space::Camera::new(0.0, 100.0);
        assert!(
            said(view.validate().expect_err("elevation above 90"))
                .starts_with("invalid option --view: ")
        );
        let tolerance = shapemorph::input::prepare::PrepareOptions {
            tolerance: 1.0,
            ..Default::default()
        };
        assert!(
            said(tolerance.validate().expect_err("a coarse tolerance"))
                .starts_with("invalid option --tolerance: ")
        );
        let points = shapemorph::input::prepare::PrepareOptions {
            points: Some(1),
            ..Default::default()
        };
        assert!(
            said(points.validate().expect_err("one point"))
                .starts_with("invalid option --points: ")
        );
        assert_eq!(
            said(Error::option(
                "weights.area",
                "raise `weights.area` or lower `step`"
            )),
            "invalid option --w-area: raise --w-area or lower --step"
        );
        // An option the command line does not set keeps the library's name.
        assert_eq!(
            said(Error::option("corner_angle", "x")),
            "invalid option corner_angle: x"
        );
    }

    #[test]
    fn messages_about_options_name_flags_and_file_contents_stay() {
        use shapemorph::input::sample::ShapeError;
        let few = ShapeError::TooFewPoints {
            points: 4,
            ring: 0,
            needed: 6,
        };
        let error = Error::BadFile {
            path: "star.svg".into(),
            message: few.to_string(),
        };
        assert_eq!(
            said(error),
            "star.svg: --points 4 is too few: ring pair 0 has 6 corners and start points that \
             must be samples"
        );
        // A file's own field names (serde's messages about a JSON file) are not flags.
        let json = Error::BadFile {
            path: "run/trajectory.json".into(),
            message: "missing field `frames`".into(),
        };
        assert_eq!(said(json), "run/trajectory.json: missing field `frames`");
        let pair = Error::Input {
            path: "pair.json".into(),
            defect: shapemorph::PairError::Json(
                "unknown field `tirangles`, expected one of `name`, `source`, `target`".into(),
            ),
        };
        assert_eq!(
            said(pair),
            "pair.json: not a valid pair file: unknown field `tirangles`, expected one of \
             `name`, `source`, `target`"
        );
        // Other messages about files and pairs say fields as flags.
        let kinds = Error::BadFile {
            path: "a.png".into(),
            message: "`source` and `target` must both be .svg or both be .obj".into(),
        };
        assert_eq!(
            said(kinds),
            "a.png: --source and --target must both be .svg or both be .obj"
        );
    }

    /// The string literals that follow `marker` (after any white space, line breaks too) in
    /// the code of `text`: its lines that are not comments, up to its test module.
    fn literals_after(text: &str, marker: &str) -> Vec<String> {
        let code = text.split("#[cfg(test)]").next().unwrap_or_default();
        let code: Vec<&str> = code
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect();
        let code = code.join("\n");
        let mut found = Vec::new();
        let mut rest = code.as_str();
        while let Some(at) = rest.find(marker) {
            rest = rest[at + marker.len()..].trim_start();
            if let Some(body) = rest.strip_prefix('"')
                && let Some(end) = body.find('"')
            {
                found.push(body[..end].to_owned());
            }
        }
        found
    }

    /// Every `.rs` file of the library (not of this binary), with its text.
    fn library_sources() -> Vec<(std::path::PathBuf, String)> {
        fn walk(dir: &std::path::Path, into: &mut Vec<(std::path::PathBuf, String)>) {
            let mut entries: Vec<_> = std::fs::read_dir(dir)
                .expect("read src")
                .map(|e| e.expect("an entry").path())
                .collect();
            entries.sort();
            for path in entries {
                if path.is_dir() {
                    if path.file_name().is_some_and(|n| n != "bin") {
                        walk(&path, into);
                    }
                } else if path.extension().is_some_and(|e| e == "rs") {
                    let text = std::fs::read_to_string(&path).expect("read a source");
                    into.push((path, text));
                }
            }
        }
        let mut all = Vec::new();
        walk(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut all,
        );
        all
    }

    /// Option names the library uses that no flag sets: errors of a run that cannot start
    /// and of a missing built-in pair, and the sampler's corner angle.
    const NOT_FLAGS: [&str; 3] = ["simulate", "demo", "corner_angle"];

    #[test]
    fn every_option_the_library_names_is_a_flag() {
        let sources = library_sources();
        assert!(sources.len() > 20, "found the library's sources");
        let mut checked = 0;
        for (path, text) in &sources {
            // `Error::option("step", …)`, `Error::Option { option: "step", … }`, and the
            // sampler's `ShapeError::Option { flag: "points", … }`.
            let mut names = literals_after(text, "Error::option(");
            names.extend(literals_after(text, "option: "));
            names.extend(literals_after(text, "flag: "));
            for name in names {
                checked += 1;
                assert!(
                    flag(&name).is_some() || NOT_FLAGS.contains(&name.as_str()),
                    "{}: option {name:?} is no flag of morph (add it to fields::RENAMED)",
                    path.display()
                );
            }
        }
        assert!(checked > 20, "found the library's option names ({checked})");
    }

    /// Messages of the library that still spell a flag (`"--step"`) instead of a field.
    fn spelt_flags() -> Vec<String> {
        let mut found = Vec::new();
        for (path, text) in library_sources() {
            let code = text.split("#[cfg(test)]").next().unwrap_or_default();
            for (n, line) in code.lines().enumerate() {
                let code_part = line.split("//").next().unwrap_or_default();
                let mut quoted = code_part.split('"').skip(1).step_by(2);
                if quoted.any(|q| {
                    q.match_indices("--").any(|(at, _)| {
                        q[at + 2..]
                            .chars()
                            .next()
                            .is_some_and(|c| c.is_ascii_lowercase())
                    })
                }) {
                    found.push(format!("{}:{}: {}", path.display(), n + 1, line.trim()));
                }
            }
        }
        found
    }

    #[test]
    fn the_library_spells_no_flags() {
        let found = spelt_flags();
        assert!(
            found.is_empty(),
            "messages that spell flags:\n{}",
            found.join("\n")
        );
    }

    #[test]
    fn every_backticked_field_in_a_message_is_a_flag() {
        // In the library's code (not comments or tests), a backticked lower-case word inside a
        // string is an option field by the convention, so it must have a flag.
        for (path, text) in library_sources() {
            let code = text.split("#[cfg(test)]").next().unwrap_or_default();
            for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
                let Some(first) = line.find('"') else {
                    continue;
                };
                let mut parts = line[first..].split('`');
                parts.next();
                while let (Some(inner), Some(_)) = (parts.next(), parts.next()) {
                    let field_like = inner.chars().next().is_some_and(|c| c.is_ascii_lowercase())
                        && inner.chars().all(|c| {
                            c.is_ascii_lowercase() || c.is_ascii_digit() || "_.".contains(c)
                        });
                    if field_like {
                        assert!(
                            flag(inner).is_some() || NOT_FLAGS.contains(&inner),
                            "{}: `{inner}` in {line:?} is no flag of morph",
                            path.display()
                        );
                    }
                }
            }
        }
    }
}
