//! Run files: a command's flags kept in a TOML file, read with `--config run.toml` and written
//! back from a finished run by `morph config trajectory.json`.
//!
//! A run file maps each flag's long name without the dashes (`step`, `w-area`; `w_area` is
//! accepted too) to its value: a number, a string, `true`/`false` for switches, or an array for
//! flags that take a list. An optional `command = "simulate"` says which command it is for.
//! Reading turns the file into command-line words placed before the user's own, so flags given
//! on the command line override the file; a switch set in the file cannot be switched off on
//! the command line (it has no `--no-…` form), so leave it out of the file instead.
//!
//! Every run records the flags in effect (given, from a run file, or defaulted) as their exact
//! command-line text in `trajectory.json` under `params.flags`; [`write()`] turns that record
//! into TOML whose values parse back to the same text, so the run repeats to the byte.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use shapemorph::{Error, Result};

use crate::args::command;

/// What a run file needs to know of one flag of the command it configures.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Flag {
    /// The long name without the leading dashes, e.g. `w-area`.
    pub long: String,
    /// False for a switch (`--align`), true for a flag with a value (`--step 0.1`).
    pub takes_value: bool,
    /// The separator of a flag that takes a list in one word (`--methods a,b`), if any.
    pub delimiter: Option<char>,
}

/// One flag of a run file, as the command-line words it stands for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Setting {
    /// The flag's long name.
    pub long: String,
    /// The words: `["--step", "0.1"]`, `["--align"]`, or none for a switch set to false.
    pub words: Vec<String>,
}

/// Reads the run file at `path` for `command`, whose flags are `flags`; errors name the file
/// and the key at fault (an unknown key, a value of the wrong kind, another command's file).
pub fn read(path: &Path, command: &str, flags: &[Flag]) -> Result<Vec<Setting>> {
    let text =
        shapemorph::input::read::read_text(path, shapemorph::input::read::MAX_RUN_FILE_BYTES)
            .map_err(|e| Error::BadFile {
                path: path.to_owned(),
                message: format!("run file: {e}"),
            })?;
    parse(&text, command, flags).map_err(|message| Error::BadFile {
        path: path.to_owned(),
        message,
    })
}

/// Parses run-file text for `command` (see [`read`]); the error says what is wrong.
pub fn parse(
    text: &str,
    command: &str,
    flags: &[Flag],
) -> std::result::Result<Vec<Setting>, String> {
    let table: toml::Table =
        toml::from_str(text).map_err(|e| format!("not a valid TOML run file: {e}"))?;
    let mut settings = Vec::new();
    for (key, value) in &table {
        if key == "command" {
            match value.as_str() {
                Some(c) if c == command => continue,
                Some(c) => {
                    return Err(format!(
                        "the run file is for `morph {c}`, not `morph {command}`"
                    ));
                }
                None => return Err("key 'command' must be a string, e.g. \"simulate\"".into()),
            }
        }
        let long = key.replace('_', "-");
        let Some(flag) = flags.iter().find(|f| f.long == long) else {
            let mut known: Vec<&str> = flags.iter().map(|f| f.long.as_str()).collect();
            known.sort_unstable();
            return Err(format!(
                "unknown key '{key}' for `morph {command}` (its keys are: {})",
                known.join(", ")
            ));
        };
        settings.push(Setting {
            long: long.clone(),
            words: words(flag, value).map_err(|why| format!("key '{key}': {why}"))?,
        });
    }
    Ok(settings)
}

/// The command-line words for one flag's TOML value.
fn words(flag: &Flag, value: &toml::Value) -> std::result::Result<Vec<String>, String> {
    let dashed = format!("--{}", flag.long);
    if !flag.takes_value {
        return match value.as_bool() {
            Some(true) => Ok(vec![dashed]),
            Some(false) => Ok(Vec::new()),
            None => Err("a switch takes true or false".into()),
        };
    }
    let text = match value {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err("an empty list".into());
            }
            let parts = items
                .iter()
                .map(scalar)
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let separator = flag.delimiter.unwrap_or(',');
            parts.join(&separator.to_string())
        }
        other => scalar(other)?,
    };
    Ok(vec![dashed, text])
}

/// A scalar TOML value as command-line text (floats in Rust's shortest round-trip form).
fn scalar(value: &toml::Value) -> std::result::Result<String, String> {
    match value {
        toml::Value::String(s) => Ok(s.clone()),
        toml::Value::Integer(i) => Ok(i.to_string()),
        toml::Value::Float(f) => Ok(f.to_string()),
        toml::Value::Boolean(b) => Ok(b.to_string()),
        toml::Value::Datetime(_) => Err("a date is not a flag value".into()),
        toml::Value::Array(_) => Err("a list inside a list".into()),
        toml::Value::Table(_) => Err("a table is not a flag value".into()),
    }
}

/// True for a name made only of ASCII letters, digits, `-` and `_` (a flag's long name, one
/// word of a command), which TOML writes bare and a comment line can hold.
fn is_plain(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

/// A run file for `command` from the flag record of a run (`params.flags`: each long name to
/// its command-line text, or a list of texts), with `command` first. Text that reads as a
/// number or a boolean and prints back the same is written as one; anything else as a string.
///
/// Every key and value goes through the TOML writer, which quotes and escapes it, so the text
/// parsed back has exactly the key `command` and the recorded flags. A record that cannot be a
/// run's is refused, naming the defect: a command that is not one or two plain words, a flag
/// name that is not plain (letters, digits, `-`, `_`), or a flag named `command`.
pub fn write(
    command: &str,
    flags: &serde_json::Map<String, serde_json::Value>,
) -> std::result::Result<String, String> {
    let words: Vec<&str> = command.split(' ').collect();
    if words.len() > 2 || !words.iter().all(|w| is_plain(w)) {
        return Err(format!(
            "the command {command:?} is not a morph command (one or two words of letters, digits and '-')"
        ));
    }
    let mut table = toml::Table::new();
    for (long, value) in flags {
        if !is_plain(long) || long == "command" {
            return Err(format!("the flag name {long:?} is not a flag of morph"));
        }
        let typed = match value {
            serde_json::Value::Array(items) => toml::Value::Array(
                items
                    .iter()
                    .map(|v| match v.as_str() {
                        Some(s) => typed(s),
                        None => typed(&v.to_string()),
                    })
                    .collect(),
            ),
            serde_json::Value::String(s) => typed(s),
            other => typed(&other.to_string()),
        };
        table.insert(long.clone(), typed);
    }
    let mut head = toml::Table::new();
    head.insert("command".into(), toml::Value::String(command.into()));
    // Tables of plain scalars and arrays always serialise.
    let head = toml::to_string(&head).unwrap_or_default();
    let body = toml::to_string(&table).unwrap_or_default();
    Ok(format!(
        "# morph {command} run file: `morph {command} --config FILE` repeats the run\n{head}{body}"
    ))
}

/// `text` as the TOML value that prints back as the same text.
fn typed(text: &str) -> toml::Value {
    if let Ok(i) = text.parse::<i64>()
        && i.to_string() == text
    {
        return toml::Value::Integer(i);
    }
    if let Ok(f) = text.parse::<f64>()
        && f.is_finite()
        && f.to_string() == text
    {
        return toml::Value::Float(f);
    }
    match text {
        "true" => toml::Value::Boolean(true),
        "false" => toml::Value::Boolean(false),
        _ => toml::Value::String(text.into()),
    }
}

/// The value of `--config` among the words, if given.
pub fn config_path(words: &[OsString]) -> Option<PathBuf> {
    let mut it = words.iter().skip(1).map(|w| w.to_string_lossy());
    while let Some(word) = it.next() {
        if word == "--" {
            return None;
        }
        if word == "--config" {
            return it.next().map(|p| PathBuf::from(p.as_ref()));
        }
        if let Some(path) = word.strip_prefix("--config=") {
            return Some(PathBuf::from(path));
        }
    }
    None
}

/// The words with a run file's flags inserted after the (sub)command's name, and the
/// command's name. Flags of the file that the command line gives, or that conflict with one it
/// gives (`--input` against the file's `example`), are dropped: the command line wins.
pub fn with_run_file(words: Vec<OsString>, path: &Path) -> anyhow::Result<Vec<OsString>> {
    let mut root = command();
    root.build();
    // Find the subcommand chain: the first word that is not a flag (or the value of
    // --config) names the command; a nested one (`sweep merge`) may follow.
    let (mut at, mut insert_at) = (1, 1);
    let mut current = &root;
    let mut name = String::new();
    while at < words.len() {
        let word = words[at].to_string_lossy();
        if word == "--config" {
            at += 2;
            continue;
        }
        if word.starts_with('-') {
            at += 1;
            continue;
        }
        match current.find_subcommand(word.as_ref()) {
            Some(sub) => {
                name = if name.is_empty() {
                    word.into_owned()
                } else {
                    format!("{name} {word}")
                };
                current = sub;
                at += 1;
                insert_at = at;
                if current.get_subcommands().next().is_none() {
                    break;
                }
            }
            None => break,
        }
    }
    let at = insert_at;
    if name.is_empty() {
        // No command: let clap say what is missing.
        return Ok(words);
    }
    let flags: Vec<Flag> = current
        .get_arguments()
        .filter(|a| !a.is_positional())
        .filter_map(|a| {
            let long = a.get_long()?;
            // A run file may hold any flag but the run file itself (and help and version).
            (!["config", "help", "version"].contains(&long)).then(|| Flag {
                long: long.to_owned(),
                takes_value: a.get_action().takes_values(),
                delimiter: a.get_value_delimiter(),
            })
        })
        .collect();
    let settings = read(path, &name, &flags)?;
    let given: Vec<String> = words[at..]
        .iter()
        .filter_map(|w| {
            let w = w.to_string_lossy();
            let flag = w.strip_prefix("--")?;
            Some(flag.split('=').next().unwrap_or(flag).to_owned())
        })
        .collect();
    let by_long = |long: &str| current.get_arguments().find(|a| a.get_long() == Some(long));
    // Conflicts are declared on one side of a pair only, so look both ways.
    let conflict = |a: &clap::Arg, b: &clap::Arg| {
        current
            .get_arg_conflicts_with(a)
            .iter()
            .any(|c| c.get_id() == b.get_id())
            || current
                .get_arg_conflicts_with(b)
                .iter()
                .any(|c| c.get_id() == a.get_id())
    };
    let overridden = |long: &str| {
        given.iter().any(|g| g == long)
            || by_long(long).is_some_and(|arg| {
                given
                    .iter()
                    .filter_map(|g| by_long(g))
                    .any(|g| conflict(arg, g))
            })
    };
    let inserted: Vec<OsString> = settings
        .into_iter()
        .filter(|s| !overridden(&s.long))
        .flat_map(|s| s.words)
        .map(OsString::from)
        .collect();
    let mut out = words[..at].to_vec();
    out.extend(inserted);
    out.extend_from_slice(&words[at..]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flags() -> Vec<Flag> {
        let flag = |long: &str, takes_value, delimiter| Flag {
            long: long.into(),
            takes_value,
            delimiter,
        };
        vec![
            flag("step", true, None),
            flag("w-area", true, None),
            flag("align", false, None),
            flag("example", true, None),
            flag("methods", true, Some(',')),
            flag("max-iters", true, None),
        ]
    }

    fn words_of(text: &str) -> Vec<String> {
        parse(text, "simulate", &flags())
            .expect("valid")
            .into_iter()
            .flat_map(|s| s.words)
            .collect()
    }

    #[test]
    fn values_become_command_line_words() {
        assert_eq!(
            words_of("step = 0.1\nw_area = 2\nalign = true\nexample = \"bar-bend-90\""),
            [
                "--align",
                "--example",
                "bar-bend-90",
                "--step",
                "0.1",
                "--w-area",
                "2"
            ]
        );
        assert_eq!(words_of("align = false"), Vec::<String>::new());
        assert_eq!(
            words_of("methods = [\"polar\", \"exp\"]"),
            ["--methods", "polar,exp"]
        );
        assert_eq!(
            words_of("command = \"simulate\"\nmax-iters = 10"),
            ["--max-iters", "10"]
        );
    }

    #[test]
    fn defects_are_named() {
        let err = |text: &str| parse(text, "simulate", &flags()).expect_err("refused");
        assert!(err("step = ").contains("not a valid TOML"));
        let unknown = err("stepp = 0.1");
        assert!(unknown.contains("unknown key 'stepp'") && unknown.contains("step, w-area"));
        assert!(err("align = 1").contains("key 'align'"));
        assert!(err("step = { a = 1 }").contains("table"));
        assert!(err("methods = []").contains("empty list"));
        assert!(err("command = \"interpolate\"").contains("morph interpolate"));
    }

    #[test]
    fn a_written_record_reads_back_to_the_same_text() {
        let record = serde_json::json!({
            "step": "0.05", "tol": "0.001", "w-area": "1", "max-iters": "007",
            "align": "true", "example": "bar-bend-90", "methods": ["polar", "exp"],
            "size": "512x512", "small": "1e-3"
        });
        let serde_json::Value::Object(record) = record else {
            unreachable!()
        };
        let text = write("simulate", &record).expect("a valid record");
        let table: toml::Table = toml::from_str(&text).expect("valid TOML");
        assert_eq!(table["command"].as_str(), Some("simulate"));
        for (key, value) in &record {
            let back = match &table[key] {
                toml::Value::Array(items) => serde_json::Value::Array(
                    items
                        .iter()
                        .map(|v| serde_json::Value::String(scalar(v).expect("scalar")))
                        .collect(),
                ),
                v => serde_json::Value::String(scalar(v).expect("scalar")),
            };
            assert_eq!(&back, value, "key {key}");
        }
        // Numbers are written as numbers where that is exact.
        assert!(table["step"].is_float() && table["w-area"].is_integer());
        assert!(table["max-iters"].is_str() && table["small"].is_str());
        assert_eq!(table["align"].as_bool(), Some(true));
    }

    /// The keys of TOML `text`.
    fn keys(text: &str) -> Vec<String> {
        let table: toml::Table = toml::from_str(text).expect("valid TOML");
        table.keys().cloned().collect()
    }

    #[test]
    fn hostile_values_cannot_add_keys() {
        let hostile = [
            "a\nstep = 1",
            "\"\nw-area = 9\n#",
            "'''\n[table]\nx = 1",
            "\"\"\"\n[table]\n\"\"\"",
            "]\n[x]",
            "\\\"; align = true",
            "\u{0}\u{7f}\u{2028}",
            "x\r\nmax-iters = 1",
        ];
        for value in hostile {
            let record = serde_json::json!({
                "example": value, "methods": [value, "polar"], "size": {"w": value}
            });
            let serde_json::Value::Object(record) = record else {
                unreachable!()
            };
            let text = write("simulate", &record).expect("plain names");
            assert_eq!(
                keys(&text),
                ["command", "example", "methods", "size"],
                "{text}"
            );
            let table: toml::Table = toml::from_str(&text).expect("valid TOML");
            assert_eq!(table["example"].as_str(), Some(value));
            assert_eq!(table["methods"][0].as_str(), Some(value));
        }
    }

    #[test]
    fn hostile_commands_and_names_are_refused() {
        let empty = serde_json::Map::new();
        for command in [
            "simulate\nstep = 1",
            "simulate\"",
            "simulate]",
            "",
            "a b c",
            "simulate ",
            "sim#ulate",
        ] {
            let e = write(command, &empty).expect_err("refused");
            assert!(e.contains("not a morph command"), "{e}");
        }
        assert!(write("sweep merge", &empty).is_ok());
        for name in ["step\nw-area", "a]", "a b", "command", "", "a=b", "\"x\""] {
            let mut record = serde_json::Map::new();
            record.insert(name.into(), serde_json::Value::String("1".into()));
            let e = write("simulate", &record).expect_err("refused");
            assert!(e.contains("is not a flag of morph"), "{name:?}: {e}");
        }
    }

    /// A valid run file, the seed of the fuzzing below.
    const RUN_FILE: &str = "command = \"simulate\"\nstep = 0.05\nw_area = 2\nalign = true\nexample = \"bar-bend-90\"\nmethods = [\"polar\", \"exp\"]\nmax-iters = 100\n";

    /// `seed` with a few edits: (position, byte) replacements, then a cut at `keep` bytes.
    fn mutate(seed: &[u8], edits: &[(usize, u8)], keep: usize) -> Vec<u8> {
        let mut bytes = seed.to_vec();
        for &(at, byte) in edits {
            let len = bytes.len().max(1);
            if let Some(b) = bytes.get_mut(at % len) {
                *b = byte;
            }
        }
        bytes.truncate(keep);
        bytes
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

        /// Hostile run files (random bytes, printable text, or a valid file with bytes
        /// replaced and cut) give settings or an error, never a panic, and every setting is at
        /// most the flag and one value.
        #[test]
        fn run_files_never_panic(
            random in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..512),
            printable in "[ -~\n]{0,300}",
            edits in proptest::collection::vec((0..200usize, proptest::prelude::any::<u8>()), 1..6),
            keep in 0..200usize,
            which in 0..4u8,
        ) {
            let bytes = match which {
                0 => random,
                1 => printable.into_bytes(),
                _ => mutate(RUN_FILE.as_bytes(), &edits, keep),
            };
            if let Ok(settings) = parse(&String::from_utf8_lossy(&bytes), "simulate", &flags()) {
                for s in settings {
                    proptest::prop_assert!(s.words.len() <= 2);
                    let dashed = format!("--{}", s.long);
                    proptest::prop_assert!(
                        s.words.first().is_none_or(|w| *w == dashed),
                        "{:?}",
                        s.words
                    );
                }
            }
        }
    }
}
