//! `morph config`: the run file (TOML) of a finished run, printed from its trajectory.json,
//! after checking that every recorded flag is one of the command's.

use std::path::Path;

use shapemorph::Error;

use super::Outcome;
use crate::args;
use crate::print::emit;
use crate::runfile;

/// Runs `morph config TRAJECTORY`.
pub fn run(path: &Path) -> anyhow::Result<Outcome> {
    let bad = |message: String| Error::BadFile {
        path: path.to_owned(),
        message,
    };
    let text = shapemorph::input::read::read_input(path, shapemorph::input::read::MAX_INPUT_BYTES)?;
    let trajectory: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a trajectory file: {e}")))?;
    let Some(command) = trajectory["command"].as_str() else {
        return Err(bad(
            "the trajectory records no command (a string such as \"simulate\")".into(),
        )
        .into());
    };
    // The command must be one of morph's (a nested one as "sweep merge"), and every recorded
    // flag one of its flags: a record that is not a run's is refused, never written out.
    let mut root = args::command();
    // Building propagates global flags to the subcommands, as when the run was parsed.
    root.build();
    let mut current = &root;
    for word in command.split(' ') {
        match current.find_subcommand(word) {
            Some(sub) if !word.is_empty() => current = sub,
            _ => {
                return Err(bad(format!(
                    "the trajectory's command {command:?} is not a morph command"
                ))
                .into());
            }
        }
    }
    let Some(serde_json::Value::Object(flags)) = trajectory["params"].get("flags") else {
        return Err(Error::BadFile {
            path: path.to_owned(),
            message: "the trajectory records no flags (it was written before run files existed, or not by morph)".into(),
        }
        .into());
    };
    if let Some(unknown) = flags.keys().find(|long| {
        long.as_str() == "config"
            || !current
                .get_arguments()
                .any(|a| !a.is_positional() && a.get_long() == Some(long.as_str()))
    }) {
        return Err(bad(format!(
            "the trajectory records a flag {unknown:?} that `morph {command}` does not have"
        ))
        .into());
    }
    let text = runfile::write(command, flags).map_err(bad)?;
    emit(format_args!("{}", text.trim_end_matches('\n')));
    Ok(Outcome::Done)
}
