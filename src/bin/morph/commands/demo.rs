//! `morph demo`: figure 1 of the report, the 180° bar with the shape term alone and with all
//! four terms, written to one folder.

use std::path::Path;

use shapemorph::workflow::demo::{DEMO_FILES, demo_into};
use shapemorph::write::outdir::OutDir;

use super::Outcome;
use crate::args::RenderArgs;
use crate::print::Voice;

/// Runs `morph demo --out OUT`.
pub fn run(out: &Path, render: &RenderArgs, voice: Voice) -> anyhow::Result<Outcome> {
    let claimed = OutDir::claim(out)?;
    let report = demo_into(claimed.staging(), &render.options())?;
    claimed.commit(&DEMO_FILES)?;
    let rows: Vec<_> = report
        .rows
        .iter()
        .map(|r| serde_json::json!({ "run": r.label, "terms": r.terms, "summary": r.summary }))
        .collect();
    voice.report(&serde_json::json!({ "rows": rows, "out": out }))?;
    voice.say(report.table().trim_end());
    voice.say(format_args!("wrote {}", out.display()));
    Ok(Outcome::Done)
}
