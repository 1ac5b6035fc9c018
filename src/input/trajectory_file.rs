//! Reading a `trajectory.json` back (docs/formats.md, "trajectory.json"): the file a run
//! writes and `morph render` redraws from.
//!
//! The record itself ([`Trajectory`]) lives in [`crate::record::trajectory`] and reads no
//! files; this module reads one through [`crate::input::read`] and checks what rendering relies
//! on. Errors name the file.

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::input::read::{MAX_INPUT_BYTES, read_input};
use crate::math::point::Point;
use crate::record::trajectory::Trajectory;

/// Reads a `trajectory.json` back, checking what rendering relies on: every frame has a vertex
/// per target vertex, every triangle's indices are in range, every coordinate is finite, and
/// colours, when given, are one pair per triangle.
///
/// `P` says the dimension expected; [`dimension`] tells which one a file holds.
pub fn load<P: Point>(path: &Path) -> Result<Trajectory<P>> {
    let bad = |message: String| Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let text = read_input(path, MAX_INPUT_BYTES)?;
    let t: Trajectory<P> =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a trajectory file: {e}")))?;
    if t.frames.is_empty() {
        return Err(bad("the trajectory has no frames".into()));
    }
    let n = t.target.len();
    for f in &t.frames {
        if f.vertices.len() != n {
            return Err(bad(format!(
                "frame {} has {} vertices but the target has {n}",
                f.index,
                f.vertices.len()
            )));
        }
        if let Some(v) = f.vertices.iter().position(|p| !p.is_finite()) {
            return Err(bad(format!("frame {} vertex {v} is not finite", f.index)));
        }
    }
    if let Some((k, _)) = t
        .triangles
        .iter()
        .enumerate()
        .find(|(_, tri)| tri.iter().any(|&i| i >= n))
    {
        return Err(bad(format!(
            "triangle {k} has an index out of range 0..{n}"
        )));
    }
    if let Some(colours) = &t.colours
        && colours.len() != t.triangles.len()
    {
        return Err(bad(format!(
            "{} colour entries for {} triangles; give one [source, target] pair per triangle",
            colours.len(),
            t.triangles.len()
        )));
    }
    if let Some(keys) = &t.key_colours {
        if keys.colours.len() != t.triangles.len() {
            return Err(bad(format!(
                "key_colours: {} colour entries for {} triangles; give one list per triangle",
                keys.colours.len(),
                t.triangles.len()
            )));
        }
        if let Some(k) = keys
            .colours
            .iter()
            .position(|c| c.len() != keys.times.len())
        {
            return Err(bad(format!(
                "key_colours: triangle {k} has {} colours for {} key times",
                keys.colours[k].len(),
                keys.times.len()
            )));
        }
        if keys.times.is_empty()
            || keys.times.iter().any(|x| !x.is_finite())
            || keys.times.windows(2).any(|w| w[0] >= w[1])
        {
            return Err(bad(
                "key_colours: the times must be finite and strictly increasing".to_owned(),
            ));
        }
    }
    Ok(t)
}

/// The number of coordinates per vertex (2 or 3) of the trajectory file at `path`, read from its
/// target's first vertex; errors name the file.
pub fn dimension(path: &Path) -> Result<usize> {
    #[derive(Deserialize)]
    struct Head {
        target: Vec<Vec<f64>>,
    }
    let bad = |message: String| Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let text = read_input(path, MAX_INPUT_BYTES)?;
    let head: Head =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a trajectory file: {e}")))?;
    match head.target.first().map(Vec::len) {
        Some(d @ (2 | 3)) => Ok(d),
        Some(d) => Err(bad(format!("vertices have {d} coordinates, not 2 or 3"))),
        None => Err(bad("the trajectory's target has no vertices".into())),
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;

    #[test]
    fn colours_are_read_back_and_must_be_one_per_triangle() {
        let dir = tempfile::tempdir().expect("a folder");
        let run = crate::method::interpolate::example_run("bar-bend-90", 3);
        let red = crate::mesh::colour::Colour::rgb(255, 0, 0);
        let mut coloured = run.clone();
        coloured.colours = Some(vec![[red, red]; run.triangles.len()]);
        let path = dir.path().join("trajectory.json");
        std::fs::write(&path, coloured.to_json()).expect("write");
        assert_eq!(load::<DVec2>(&path).expect("reads"), coloured);
        coloured.colours = Some(vec![[red, red]; run.triangles.len() - 1]);
        std::fs::write(&path, coloured.to_json()).expect("write");
        let message = load::<DVec2>(&path).expect_err("refused").to_string();
        assert!(
            message.contains("trajectory.json")
                && message.contains(&format!(
                    "{} colour entries for {} triangles",
                    run.triangles.len() - 1,
                    run.triangles.len()
                )),
            "{message}"
        );
        // Without colours the file has no `colours` key.
        assert!(!run.to_json().contains("colours"));
    }
}
