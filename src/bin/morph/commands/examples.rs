//! `morph examples`: the built-in pairs listed, or written as pair files.

use std::path::Path;

use shapemorph::input::builtin;
use shapemorph::mesh::pair::AnyPair;
use shapemorph::write::outdir::OutDir;
use shapemorph::write::output::write_atomic;

use super::Outcome;
use crate::print::Voice;

/// Runs `morph examples [--write DIR]`.
pub fn run(write: Option<&Path>, voice: Voice) -> anyhow::Result<Outcome> {
    // (example, dimension, vertices, triangles, pair file text) for the 2D then the 3D ones.
    let mut all = Vec::new();
    for example in builtin::ALL {
        let built = match example.build() {
            AnyPair::Plane(pair) => (
                2,
                pair.vertex_count(),
                pair.triangles().len(),
                pair.to_json(),
            ),
            AnyPair::Space(pair) => (
                3,
                pair.vertex_count(),
                pair.triangles().len(),
                pair.to_json(),
            ),
        };
        let (dimension, vertices, triangles, json) = built;
        all.push((example, dimension, (vertices, triangles), json));
    }
    let claimed = write.map(OutDir::claim).transpose()?;
    let mut names = Vec::new();
    let mut wrote = Vec::new();
    let mut listed = Vec::new();
    for (example, dimension, (vertices, triangles), json) in all {
        listed.push(serde_json::json!({
            "name": example.name,
            "dimension": dimension,
            "vertices": vertices,
            "triangles": triangles,
            "description": example.description,
        }));
        match write {
            None => voice.say(format_args!(
                "{:<18} {dimension}D {vertices:>5} vertices {triangles:>5} triangles  {}",
                example.name, example.description
            )),
            Some(dir) => {
                let name = format!("{}.json", example.name);
                let staging = claimed.as_ref().map_or(dir, |c| c.staging());
                write_atomic(&staging.join(&name), json.as_bytes())?;
                wrote.push(dir.join(&name));
                names.push(name);
            }
        }
    }
    if let Some(claimed) = claimed {
        let owned: Vec<&str> = names.iter().map(String::as_str).collect();
        claimed.commit(&owned)?;
        for path in &wrote {
            voice.say(format_args!("wrote {}", path.display()));
        }
    }
    voice.report(&listed)?;
    Ok(Outcome::Done)
}
