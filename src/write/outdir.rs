//! One run owns its output folder ([`OutDir`]), and every file of the run appears there at the
//! end, in one short burst of renames, or not at all.
//!
//! Why: an output folder may be shared (a team's `out/`), reused by a later run, or written
//! by a run that is killed. Before, two runs on one folder mixed their files, a killed run left
//! a new trajectory beside an old GIF, and temporary names were predictable, so a symlink
//! planted at one redirected a write. The design:
//!
//! 1. **Claim.** [`OutDir::claim`] creates the folder if needed (a path that exists but is not
//!    a folder is refused), opens `DIR/.morph.lock` with `O_NOFOLLOW` and takes an exclusive
//!    advisory lock on it (`flock`, released when the run ends, or by the OS when it is
//!    killed). A busy folder is refused at once (exit 2), and so is a folder where the lock
//!    cannot be created (read-only), before any work. Staging folders left by killed runs
//!    (`DIR/.morph-staging-*`, real folders only) are removed, and a fresh one is made with an
//!    unpredictable name and mode 0700.
//! 2. **Stage.** Every file of the run is written under [`OutDir::staging`], with the same
//!    layout it will have in the folder (`frames/`, demo's `shape-only/`, ...).
//! 3. **Commit.** [`OutDir::commit`] writes the marker file `DIR/INCOMPLETE`, then removes from
//!    the folder every top-level name the tool writes ([`TOOL_NAMES`], plus the caller's
//!    `owned` names) that this run did not stage, so a folder never mixes two runs' files; then
//!    renames each staged entry into place. A staged folder (`frames/`, a demo row) replaces a
//!    symlink or file of its name (the link itself is removed, never followed); into an
//!    existing real folder it is merged: the tool's names there (`frame_<digits>.png|svg|obj` and
//!    [`TOOL_NAMES`]) not staged are deleted, looked at with `symlink_metadata` so nothing is
//!    reached through a link, foreign names are left alone, and the staged entries are renamed
//!    in (sub-folders merged the same way). Last the marker and the staging folder go.
//!
//! A run that fails or is killed before the commit leaves the previous complete output (and
//! a hidden staging folder that the next claim removes; a run that fails in-process removes it
//! itself, and the folders its claim created if they hold nothing else, so a refused run
//! leaves no new folder); one killed during the renames leaves `INCOMPLETE`, which the next
//! complete run removes. `.morph.lock` stays in the folder (removing a lock file that others may hold open
//! is racy). The renames stay within the folder's file system, so each file appears whole.
//!
//! [`safe_name`] turns a pair's `name` (from an input file, so untrusted) into a folder name
//! that cannot leave `out/`.

use std::fs::{self, File, OpenOptions};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The lock file every run holds in its folder.
pub const LOCK: &str = ".morph.lock";

/// The marker left in a folder while a run's files are being renamed into it.
pub const MARKER: &str = "INCOMPLETE";

/// The prefix of a run's staging folder inside its output folder.
pub const STAGING_PREFIX: &str = ".morph-staging-";

/// Every top-level name any command writes into an output folder: a commit removes those its
/// run did not write, so a folder holds exactly one run's files.
pub const TOOL_NAMES: &[&str] = &[
    "trajectory.json",
    "energy.csv",
    "energy.png",
    "frames",
    "morph.gif",
    "strip.png",
    "strip.gif",
    "morph.svg",
    "paths.json",
    "morph.html",
    "compare.png",
    "compare.gif",
    "compare.svg",
    "compare.html",
    "legend.txt",
    "sweep.json",
    "sweep.csv",
    "sweep.md",
    "sweep.png",
    "pair.json",
    "prepare.png",
    "figure1.png",
    "figure1.gif",
    "shape-only",
    "all-terms",
    MARKER,
];

/// The longest name [`safe_name`] returns, in characters.
pub const MAX_NAME_CHARS: usize = 64;

/// An output folder claimed by this run: locked, with a private staging folder inside.
#[derive(Debug)]
pub struct OutDir {
    path: PathBuf,
    staging_path: PathBuf,
    /// `None` once committed.
    staging: Option<tempfile::TempDir>,
    /// The folders the claim created, deepest first: removed again (if empty) by a run that
    /// ends without a commit, so a refused run leaves no folder behind.
    created: Vec<PathBuf>,
    /// Held (locked) until the value is dropped; closed after `Drop::drop` has run.
    _lock: File,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_owned(),
        source,
    }
}

/// The bad-input error for an output folder.
fn bad_folder(path: &Path, message: impl Into<String>) -> Error {
    Error::BadFile {
        path: path.to_owned(),
        message: message.into(),
    }
}

impl OutDir {
    /// Claims `path` for this run: creates it, locks it, clears old staging, starts a new one.
    pub fn claim(path: &Path) -> Result<OutDir> {
        let mut created = Vec::new();
        match fs::metadata(path) {
            Ok(meta) if !meta.is_dir() => {
                return Err(bad_folder(
                    path,
                    "the output path exists and is not a folder",
                ));
            }
            Ok(_) => {}
            Err(_) => {
                created = path
                    .ancestors()
                    .take_while(|a| !a.as_os_str().is_empty() && fs::symlink_metadata(a).is_err())
                    .map(Path::to_owned)
                    .collect();
                fs::create_dir_all(path).map_err(|e| {
                    bad_folder(path, format!("cannot create the output folder: {e}"))
                })?
            }
        }
        let lock_path = path.join(LOCK);
        let lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o666)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&lock_path)
            .map_err(|e| {
                bad_folder(
                    path,
                    format!("cannot write into the output folder ({LOCK}: {e})"),
                )
            })?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                return Err(bad_folder(
                    path,
                    "another morph run is writing into this folder",
                ));
            }
            Err(fs::TryLockError::Error(e)) => {
                return Err(bad_folder(path, format!("cannot lock {LOCK}: {e}")));
            }
        }
        remove_stale_staging(path)?;
        let staging = tempfile::Builder::new()
            .prefix(STAGING_PREFIX)
            .tempdir_in(path)
            .map_err(|e| bad_folder(path, format!("cannot write into the output folder: {e}")))?;
        Ok(OutDir {
            path: path.to_owned(),
            staging_path: staging.path().to_owned(),
            staging: Some(staging),
            created,
            _lock: lock,
        })
    }

    /// The output folder itself.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The private folder every file of the run is written into before [`OutDir::commit`].
    pub fn staging(&self) -> &Path {
        &self.staging_path
    }

    /// Where a file staged at `staged` lands after the commit (paths outside staging unchanged).
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(self.staging()) {
            Ok(rel) => self.path.join(rel),
            Err(_) => staged.to_owned(),
        }
    }

    /// Moves the staged files into the folder (see the module docs); `owned` adds names to
    /// [`TOOL_NAMES`] that this run's kind owns. Returns the top-level paths placed, sorted.
    pub fn commit(mut self, owned: &[&str]) -> Result<Vec<PathBuf>> {
        let staging = self.staging_path.clone();
        let staged = names_in(&staging)?;
        let marker = self.path.join(MARKER);
        // Through a temporary file and a rename: a symlink planted at the name is replaced.
        crate::write::output::write_atomic(
            &marker,
            b"A morph run was interrupted while replacing this folder's files, so they may \
              come from two runs. Run it again.\n",
        )?;
        let is_owned = |name: &str| TOOL_NAMES.contains(&name) || owned.contains(&name);
        for name in names_in(&self.path)? {
            if name != MARKER && is_owned(&name) && !staged.contains(&name) {
                remove_tool_entry(&self.path.join(&name))?;
            }
        }
        let mut placed = Vec::new();
        for name in &staged {
            let dest = self.path.join(name);
            place(&staging.join(name), &dest)?;
            placed.push(dest);
        }
        fs::remove_file(&marker).map_err(io_error(&marker))?;
        self.created.clear();
        if let Some(dir) = self.staging.take() {
            dir.close().map_err(io_error(&staging))?;
        }
        Ok(placed)
    }
}

impl Drop for OutDir {
    /// Without a commit: removes the staging folder, and the folders the claim created if
    /// nothing else is in them (the lock file is unlinked while still held, then the folder
    /// removed, so a run that opened the old lock finds no folder to write into).
    fn drop(&mut self) {
        drop(self.staging.take());
        let Some(first) = self.created.first() else {
            return;
        };
        let only_lock = names_in(first).is_ok_and(|names| names == [LOCK]);
        if only_lock && fs::remove_file(first.join(LOCK)).is_ok() {
            for dir in &self.created {
                if fs::remove_dir(dir).is_err() {
                    break;
                }
            }
        }
    }
}

/// The entry names of a folder, sorted (only names that are valid UTF-8 matter to the tool;
/// others are never touched).
fn names_in(dir: &Path) -> Result<Vec<String>> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .map_err(io_error(dir))?
        .filter_map(|entry| entry.ok())
        .filter_map(|entry| entry.file_name().into_string().ok())
        .collect();
    names.sort();
    Ok(names)
}

/// True for `frame_<digits>.png`, `frame_<digits>.svg` and `frame_<digits>.obj`.
pub fn is_frame_name(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|s| {
            s.strip_suffix(".png")
                .or_else(|| s.strip_suffix(".svg"))
                .or_else(|| s.strip_suffix(".obj"))
        })
        .is_some_and(|digits| !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
}

/// True for a name the tool writes inside a folder it merges into.
fn is_tool_name(name: &str) -> bool {
    is_frame_name(name) || TOOL_NAMES.contains(&name)
}

/// Removes a name the tool owns: a file or symlink itself, or in a real folder the tool's names
/// (then the folder, if nothing foreign is left).
fn remove_tool_entry(path: &Path) -> Result<()> {
    let meta = fs::symlink_metadata(path).map_err(io_error(path))?;
    if !meta.is_dir() {
        return fs::remove_file(path).map_err(io_error(path));
    }
    for name in names_in(path)? {
        if is_tool_name(&name) {
            remove_tool_entry(&path.join(name))?;
        }
    }
    // Anything foreign keeps the folder.
    let _ = fs::remove_dir(path);
    Ok(())
}

/// Moves the staged entry `from` to `dest` (see the module docs).
fn place(from: &Path, dest: &Path) -> Result<()> {
    let staged_dir = fs::symlink_metadata(from).map_err(io_error(from))?.is_dir();
    let existing = match fs::symlink_metadata(dest) {
        Ok(meta) => Some(meta),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(io_error(dest)(e)),
    };
    match existing {
        Some(meta) if meta.is_dir() => {
            if !staged_dir {
                // A folder where the run writes a file: empty it of the tool's names only.
                remove_tool_entry(dest)?;
                if dest.exists() {
                    return Err(bad_folder(
                        dest,
                        "a folder holding other files is in the way of a file of the run",
                    ));
                }
            } else {
                for name in names_in(dest)? {
                    if is_tool_name(&name) && !from.join(&name).exists() {
                        remove_tool_entry(&dest.join(&name))?;
                    }
                }
                for name in names_in(from)? {
                    place(&from.join(&name), &dest.join(&name))?;
                }
                return Ok(());
            }
        }
        Some(_) if staged_dir => {
            // A symlink or file where the run puts a folder: remove the entry, never follow it.
            fs::remove_file(dest).map_err(io_error(dest))?;
        }
        _ => {}
    }
    fs::rename(from, dest).map_err(io_error(dest))
}

/// True for `.NAME.tmp-<pid>`, the temporary names of earlier versions, for a tool name NAME.
fn is_legacy_temp(name: &str) -> bool {
    name.strip_prefix('.')
        .and_then(|s| s.rsplit_once(".tmp-"))
        .is_some_and(|(base, pid)| {
            is_tool_name(base) && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
        })
}

/// Removes `DIR/.morph-staging-*` folders left by killed runs (real folders only; a symlink
/// of that name is removed itself), and the temporary files earlier versions left at
/// `.NAME.tmp-<pid>` in the folder and in a real `frames/` (unlinked, never followed).
fn remove_stale_staging(dir: &Path) -> Result<()> {
    let frames = dir.join("frames");
    if fs::symlink_metadata(&frames).is_ok_and(|m| m.is_dir()) {
        for name in names_in(&frames)?.into_iter().filter(|n| is_legacy_temp(n)) {
            let path = frames.join(name);
            if fs::symlink_metadata(&path).is_ok_and(|m| !m.is_dir()) {
                fs::remove_file(&path).map_err(io_error(&path))?;
            }
        }
    }
    for name in names_in(dir)? {
        if is_legacy_temp(&name) {
            let path = dir.join(&name);
            if fs::symlink_metadata(&path).is_ok_and(|m| !m.is_dir()) {
                fs::remove_file(&path).map_err(io_error(&path))?;
            }
            continue;
        }
        if !name.starts_with(STAGING_PREFIX) {
            continue;
        }
        let path = dir.join(&name);
        let Ok(meta) = fs::symlink_metadata(&path) else {
            continue;
        };
        let removed = if meta.is_dir() {
            fs::remove_dir_all(&path)
        } else {
            fs::remove_file(&path)
        };
        removed.map_err(io_error(&path))?;
    }
    Ok(())
}

/// A folder name made from an untrusted pair name: no path separators, `..`, leading dots,
/// control characters or NUL, at most [`MAX_NAME_CHARS`] characters; `pair` when nothing is
/// left.
pub fn safe_name(name: &str) -> String {
    let kept: String = name
        .chars()
        .filter(|c| !c.is_control() && *c != '/' && *c != '\\')
        .collect();
    let mut out = kept.replace("..", "");
    while out.starts_with('.') {
        out.remove(0);
    }
    let out: String = out.trim().chars().take(MAX_NAME_CHARS).collect();
    if out.is_empty() { "pair".into() } else { out }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    fn temp() -> tempfile::TempDir {
        tempfile::tempdir().expect("a temp folder")
    }

    #[test]
    fn safe_names_stay_one_component() {
        assert_eq!(safe_name("bar-bend-180"), "bar-bend-180");
        assert_eq!(safe_name("../../escape"), "escape");
        assert_eq!(safe_name("/abs"), "abs");
        assert_eq!(safe_name("a\nb\0c"), "abc");
        assert_eq!(safe_name(".hidden"), "hidden");
        assert_eq!(safe_name(".../..."), "pair");
        assert_eq!(safe_name(""), "pair");
        assert_eq!(safe_name("..."), "pair");
        let long = "é".repeat(200);
        assert_eq!(safe_name(&long).chars().count(), MAX_NAME_CHARS);
        for hostile in [
            "../../x",
            "/etc/passwd",
            "a/../../b",
            "..\\..\\c",
            "\u{7f}..",
        ] {
            let s = safe_name(hostile);
            assert!(
                !s.contains('/') && !s.contains("..") && !s.starts_with('.'),
                "{s}"
            );
            assert_eq!(Path::new(&s).components().count(), 1, "{s}");
        }
    }

    #[test]
    fn frame_names_are_recognised() {
        assert!(is_frame_name("frame_00000.png"));
        assert!(is_frame_name("frame_7.obj"));
        assert!(is_frame_name("frame_00012.svg"));
        for no in [
            "frame_.png",
            "frame_1.gif",
            "frame_1a.png",
            "notes.txt",
            "frame_1.png~",
        ] {
            assert!(!is_frame_name(no), "{no}");
        }
    }

    #[test]
    fn old_temporary_names_are_cleared_without_following_links() {
        assert!(is_legacy_temp(".morph.gif.tmp-123"));
        assert!(is_legacy_temp(".frame_00003.png.tmp-9"));
        assert!(!is_legacy_temp(".notes.txt.tmp-1"));
        assert!(!is_legacy_temp(".morph.gif.tmp-"));
        let root = temp();
        let dir = root.path().join("run");
        fs::create_dir_all(dir.join("frames")).expect("mkdir");
        let victim = root.path().join("victim");
        fs::write(&victim, "precious").expect("write");
        fs::write(dir.join(".trajectory.json.tmp-77"), "half").expect("write");
        fs::write(dir.join("frames/.frame_00001.png.tmp-77"), "half").expect("write");
        symlink(&victim, dir.join(".morph.gif.tmp-78")).expect("symlink");
        fs::write(dir.join(".mine.tmp-1"), "foreign").expect("write");
        let _out = OutDir::claim(&dir).expect("claimed");
        let left: Vec<String> = names_in(&dir)
            .expect("names")
            .into_iter()
            .filter(|n| !n.starts_with(STAGING_PREFIX))
            .collect();
        assert_eq!(left, [".mine.tmp-1", LOCK, "frames"]);
        assert!(names_in(&dir.join("frames")).expect("names").is_empty());
        assert_eq!(fs::read(&victim).expect("victim"), b"precious");
    }

    #[test]
    fn a_second_claim_is_refused_until_the_first_ends() {
        let root = temp();
        let dir = root.path().join("run");
        let first = OutDir::claim(&dir).expect("claimed");
        let err = OutDir::claim(&dir).expect_err("busy");
        assert!(err.is_bad_input());
        assert!(err.to_string().contains("another morph run"), "{err}");
        drop(first);
        let again = OutDir::claim(&dir).expect("free again");
        // dropping without a commit removes the staging folder
        let staging = again.staging().to_owned();
        assert!(staging.is_dir());
        drop(again);
        assert!(!staging.exists());
    }

    #[test]
    fn a_run_that_never_commits_leaves_no_new_folder() {
        let root = temp();
        let dir = root.path().join("a/b/run");
        drop(OutDir::claim(&dir).expect("claimed"));
        assert!(!root.path().join("a").exists());
        // a folder that existed stays, with its lock file
        fs::create_dir(root.path().join("kept")).expect("mkdir");
        drop(OutDir::claim(&root.path().join("kept")).expect("claimed"));
        assert_eq!(names_in(&root.path().join("kept")).expect("names"), [LOCK]);
    }

    #[test]
    fn a_file_is_not_a_folder() {
        let root = temp();
        let file = root.path().join("f");
        fs::write(&file, "x").expect("write");
        let err = OutDir::claim(&file).expect_err("not a folder");
        assert!(
            err.is_bad_input() && err.to_string().contains("not a folder"),
            "{err}"
        );
    }

    #[test]
    fn commit_replaces_the_tools_files_and_keeps_foreign_ones() {
        let root = temp();
        let dir = root.path().join("run");
        fs::create_dir_all(dir.join("frames")).expect("mkdir");
        for name in [
            "energy.csv",
            "notes.txt",
            "frames/frame_00009.png",
            "frames/keep.txt",
        ] {
            fs::write(dir.join(name), "old").expect("write");
        }
        // stale staging of a killed run, and a planted symlink of that prefix
        fs::create_dir(dir.join(".morph-staging-old")).expect("mkdir");
        let victim = root.path().join("victim");
        fs::create_dir(&victim).expect("mkdir");
        fs::write(victim.join("precious"), "v").expect("write");
        symlink(&victim, dir.join(".morph-staging-link")).expect("symlink");

        let out = OutDir::claim(&dir).expect("claimed");
        assert!(!dir.join(".morph-staging-old").exists());
        assert!(fs::symlink_metadata(dir.join(".morph-staging-link")).is_err());
        assert_eq!(fs::read(victim.join("precious")).expect("victim"), b"v");
        fs::create_dir(out.staging().join("frames")).expect("mkdir");
        fs::write(out.staging().join("trajectory.json"), "new").expect("write");
        fs::write(out.staging().join("frames/frame_00000.png"), "new").expect("write");
        let placed = out.commit(&[]).expect("committed");
        assert_eq!(placed, [dir.join("frames"), dir.join("trajectory.json")]);
        let mut names = names_in(&dir).expect("names");
        names.retain(|n| n != LOCK);
        assert_eq!(names, ["frames", "notes.txt", "trajectory.json"]);
        assert_eq!(
            names_in(&dir.join("frames")).expect("names"),
            ["frame_00000.png", "keep.txt"]
        );
    }

    #[test]
    fn a_planted_marker_or_lock_link_is_not_followed() {
        let root = temp();
        let dir = root.path().join("run");
        fs::create_dir(&dir).expect("mkdir");
        let victim = root.path().join("victim");
        fs::write(&victim, "precious").expect("write");
        symlink(&victim, dir.join(MARKER)).expect("symlink");
        let out = OutDir::claim(&dir).expect("claimed");
        fs::write(out.staging().join("trajectory.json"), "new").expect("write");
        out.commit(&[]).expect("committed");
        assert_eq!(fs::read(&victim).expect("victim"), b"precious");
        assert!(fs::symlink_metadata(dir.join(MARKER)).is_err());
        // a lock file that is a link refuses the folder
        let other = root.path().join("other");
        fs::create_dir(&other).expect("mkdir");
        symlink(&victim, other.join(LOCK)).expect("symlink");
        let err = OutDir::claim(&other).expect_err("refused");
        assert!(
            err.is_bad_input() && err.to_string().contains(LOCK),
            "{err}"
        );
        assert_eq!(fs::read(&victim).expect("victim"), b"precious");
    }

    #[test]
    fn a_symlinked_frames_folder_is_replaced_not_followed() {
        let root = temp();
        let dir = root.path().join("run");
        fs::create_dir(&dir).expect("mkdir");
        let victim = root.path().join("victim");
        fs::create_dir(&victim).expect("mkdir");
        fs::write(victim.join("frame_00000.png"), "victim").expect("write");
        symlink(&victim, dir.join("frames")).expect("symlink");
        let out = OutDir::claim(&dir).expect("claimed");
        fs::create_dir(out.staging().join("frames")).expect("mkdir");
        fs::write(out.staging().join("frames/frame_00000.png"), "new").expect("write");
        out.commit(&[]).expect("committed");
        assert!(
            fs::symlink_metadata(dir.join("frames"))
                .expect("frames")
                .is_dir()
        );
        assert_eq!(
            fs::read(dir.join("frames/frame_00000.png")).expect("f"),
            b"new"
        );
        assert_eq!(
            fs::read(victim.join("frame_00000.png")).expect("v"),
            b"victim"
        );
    }
}
