//! Safe, bounded reading of input files.
//!
//! Every file the tool reads (pair files, outlines, SVG and OBJ shapes, trajectories, sweep
//! files, run files) goes through [`read_text`], which refuses what a plain
//! `read_to_string` would hang on or exhaust memory with:
//!
//! * the file is opened with `O_NONBLOCK`, so opening a FIFO returns at once instead of waiting
//!   for a writer, and `O_CLOEXEC`;
//! * the opened file is `fstat`ed and refused unless it is a regular file (a FIFO, a character
//!   or block device such as `/dev/zero`, a directory or a socket is named as such), before a
//!   single byte is read; a symbolic link to a regular file is followed and accepted;
//! * at most `limit + 1` bytes are read, and a file longer than `limit` is refused (checking
//!   the size read, not only the size `fstat` reports, so a file that grows is caught too);
//! * the text must be UTF-8.
//!
//! The limits are [`MAX_INPUT_BYTES`] for shape and result files and [`MAX_RUN_FILE_BYTES`]
//! for TOML run files.

use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// The most bytes read from a pair, outline, SVG, OBJ, trajectory or sweep file: 256 MiB.
pub const MAX_INPUT_BYTES: u64 = 256 * 1024 * 1024;

/// The most bytes read from a TOML run file (`--config`): 1 MiB.
pub const MAX_RUN_FILE_BYTES: u64 = 1024 * 1024;

/// What a path names when it is not a regular file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A named pipe.
    Fifo,
    /// A character device (`/dev/zero`, a terminal).
    CharDevice,
    /// A block device (a disk).
    BlockDevice,
    /// A directory.
    Directory,
    /// A Unix socket.
    Socket,
    /// Anything else that is not a regular file.
    Other,
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FileKind::Fifo => "a FIFO",
            FileKind::CharDevice => "a character device",
            FileKind::BlockDevice => "a block device",
            FileKind::Directory => "a directory",
            FileKind::Socket => "a socket",
            FileKind::Other => "a special file",
        })
    }
}

/// Why a file could not be read; the path is added by the caller's error.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Opening, inspecting or reading the file failed.
    #[error("cannot read the file: {0}")]
    Io(#[source] std::io::Error),
    /// The path names something other than a regular file.
    #[error("not a regular file ({0})")]
    NotRegular(FileKind),
    /// The file holds more bytes than the limit.
    #[error("larger than {}", human(*limit))]
    TooLarge {
        /// The limit in bytes.
        limit: u64,
    },
    /// The bytes are not UTF-8 text.
    #[error("not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 {
        /// The offset of the first invalid byte.
        offset: usize,
    },
}

/// `bytes` as "256 MiB", "1 MiB", "3 KiB" or "17 bytes".
fn human(bytes: u64) -> String {
    const KIB: u64 = 1024;
    const MIB: u64 = 1024 * 1024;
    if bytes >= MIB && bytes.is_multiple_of(MIB) {
        format!("{} MiB", bytes / MIB)
    } else if bytes >= KIB && bytes.is_multiple_of(KIB) {
        format!("{} KiB", bytes / KIB)
    } else {
        format!("{bytes} bytes")
    }
}

/// Opens `path` for reading without blocking and checks it is a regular file.
fn open_regular(path: &Path) -> Result<File, ReadError> {
    let file = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(path)
        .map_err(ReadError::Io)?;
    let kind = file.metadata().map_err(ReadError::Io)?.file_type();
    if kind.is_file() {
        return Ok(file);
    }
    Err(ReadError::NotRegular(if kind.is_fifo() {
        FileKind::Fifo
    } else if kind.is_char_device() {
        FileKind::CharDevice
    } else if kind.is_block_device() {
        FileKind::BlockDevice
    } else if kind.is_dir() {
        FileKind::Directory
    } else if kind.is_socket() {
        FileKind::Socket
    } else {
        FileKind::Other
    }))
}

/// A file's name without its extension, as the name of a shape or run (lossy UTF-8).
pub fn file_stem(path: &Path) -> Option<String> {
    path.file_stem().map(|s| s.to_string_lossy().into_owned())
}

/// The bytes of the regular file at `path`, at most `limit` of them (see the module docs).
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let file = open_regular(path)?;
    let size = file.metadata().map_err(ReadError::Io)?.len();
    if size > limit {
        return Err(ReadError::TooLarge { limit });
    }
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge { limit });
    }
    Ok(bytes)
}

/// The UTF-8 text of the regular file at `path`, at most `limit` bytes (see the module docs).
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadError> {
    String::from_utf8(read_bytes(path, limit)?).map_err(|e| ReadError::NotUtf8 {
        offset: e.utf8_error().valid_up_to(),
    })
}

/// [`read_text`] with its error as a [`crate::Error::BadFile`] naming `path` (exit status 2).
pub fn read_input(path: &Path, limit: u64) -> crate::Result<String> {
    read_text(path, limit).map_err(|e| crate::Error::BadFile {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CString;
    use std::io::Write;
    use std::os::unix::ffi::OsStrExt;
    use std::time::{Duration, Instant};

    #[allow(unsafe_code, reason = "a test fixture: the C call that makes a FIFO")]
    fn mkfifo(path: &Path) {
        let c = CString::new(path.as_os_str().as_bytes()).expect("no NUL");
        // SAFETY: `c` is a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
    }

    #[test]
    fn reads_a_regular_file_and_a_link_to_one() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("a.json");
        std::fs::write(&file, "{\"x\": 1}\n").expect("write");
        assert_eq!(read_text(&file, 100).expect("read"), "{\"x\": 1}\n");
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&file, &link).expect("symlink");
        assert_eq!(read_text(&link, 100).expect("read"), "{\"x\": 1}\n");
        // Exactly at the limit is fine, one byte over is not.
        assert!(read_text(&file, 9).is_ok());
        let err = read_text(&file, 8).expect_err("over");
        assert!(matches!(err, ReadError::TooLarge { limit: 8 }));
        assert_eq!(err.to_string(), "larger than 8 bytes");
    }

    #[test]
    fn refuses_special_files_at_once() {
        let dir = tempfile::tempdir().expect("temp dir");
        let fifo = dir.path().join("pipe");
        mkfifo(&fifo);
        let start = Instant::now();
        let err = read_text(&fifo, MAX_INPUT_BYTES).expect_err("a FIFO");
        assert!(start.elapsed() < Duration::from_secs(2));
        assert_eq!(err.to_string(), "not a regular file (a FIFO)");
        let err = read_text(Path::new("/dev/zero"), MAX_INPUT_BYTES).expect_err("a device");
        assert_eq!(err.to_string(), "not a regular file (a character device)");
        let err = read_text(dir.path(), MAX_INPUT_BYTES).expect_err("a directory");
        assert_eq!(err.to_string(), "not a regular file (a directory)");
        let err = read_text(&dir.path().join("missing"), 10).expect_err("missing");
        assert!(matches!(err, ReadError::Io(ref e) if e.kind() == std::io::ErrorKind::NotFound));
        // The OS error is printed once, after one prefix.
        assert_eq!(err.to_string().matches("No such file").count(), 1, "{err}");
    }

    #[test]
    fn refuses_a_sparse_file_over_the_limit_without_reading_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let big = dir.path().join("big.json");
        let file = File::create(&big).expect("create");
        file.set_len(MAX_INPUT_BYTES + 1).expect("set_len");
        let start = Instant::now();
        let err = read_text(&big, MAX_INPUT_BYTES).expect_err("too large");
        assert!(start.elapsed() < Duration::from_secs(1));
        assert_eq!(err.to_string(), "larger than 256 MiB");
        assert_eq!(
            ReadError::TooLarge {
                limit: MAX_RUN_FILE_BYTES
            }
            .to_string(),
            "larger than 1 MiB"
        );
    }

    #[test]
    fn refuses_invalid_utf8_with_its_offset() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("bad.svg");
        let mut file = File::create(&path).expect("create");
        file.write_all(b"<svg\xff>").expect("write");
        let err = read_text(&path, 100).expect_err("not UTF-8");
        assert!(matches!(err, ReadError::NotUtf8 { offset: 4 }));
        let err = read_input(&path, 100).expect_err("not UTF-8");
        assert!(err.is_bad_input());
        assert!(err.to_string().starts_with(&path.display().to_string()));
    }
}
