//! Reading an input file (a study file, a user grade table) safely: only a regular file is read,
//! and never more than its size limit.
//!
//! A FIFO with no writer, `/dev/stdin`, a terminal or a socket would block `open` or `read` until
//! someone else acts, and a device such as `/dev/zero` never ends. So the file is opened with
//! `O_NONBLOCK` (opening a FIFO for reading then returns at once instead of waiting for a
//! writer; on a regular file the flag changes nothing) and the *opened* file's type is checked
//! (`fstat`, so a path swapped between a check and the open cannot slip through) before a byte
//! is read. A symbolic link to a regular file is followed and read like the file.
//!
//! The text must be UTF-8; errors of size and encoding name the line where the limit is crossed
//! or the first invalid byte sits ([`line_at_byte`]).

use std::io::Read;
use std::path::Path;
use thiserror::Error;

/// Why an input file was not read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum InputFileError {
    /// `open` or `read` failed (missing file, no permission…).
    #[error("cannot read: {0}")]
    Io(String),
    /// Not a regular file (a FIFO, a device, a socket, a folder).
    #[error("cannot read: it is {kind}, not a regular file (geartol reads input from regular files only; a FIFO or a device such as /dev/stdin could block or never end)")]
    NotRegular {
        /// What the path is instead (e.g. `a FIFO`, `a folder`).
        kind: &'static str,
    },
    /// Larger than the limit; `line` is the line holding the first byte past it.
    #[error("the file is larger than {limit} bytes, geartol's limit for {what} (the limit falls on its line {line})")]
    TooLarge {
        /// The size limit, in bytes.
        limit: u64,
        /// The file's role, e.g. `a study file` or `a grade table`.
        what: &'static str,
        /// The line holding the first byte past the limit (1-based).
        line: usize,
    },
    /// Not UTF-8; `line` holds the first invalid byte.
    #[error("cannot read: not UTF-8 text (line {line}): {detail}")]
    NotUtf8 {
        /// The line holding the first invalid byte (1-based).
        line: usize,
        /// The decoder's message.
        detail: String,
    },
}

impl InputFileError {
    /// The error without its leading "cannot read: " (for a message that names the file first).
    pub fn reason(&self) -> String {
        let text = self.to_string();
        match text.strip_prefix("cannot read: ") {
            Some(r) => r.to_string(),
            None => text,
        }
    }

    /// The line the error points at, if it has one.
    pub fn line(&self) -> Option<usize> {
        match self {
            InputFileError::TooLarge { line, .. } | InputFileError::NotUtf8 { line, .. } => {
                Some(*line)
            }
            _ => None,
        }
    }
}

/// The 1-based line of byte offset `at` in `bytes`.
pub fn line_at_byte(bytes: &[u8], at: usize) -> usize {
    bytes[..at.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// What a file type is, in words.
pub fn kind_of(ft: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO";
        }
        if ft.is_char_device() || ft.is_block_device() {
            return "a device";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    if ft.is_dir() {
        "a folder"
    } else if ft.is_symlink() {
        "a symbolic link"
    } else if ft.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// Opens `path` for reading without blocking on a FIFO.
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    options.open(path)
}

/// The text of the regular file `path`, at most `limit` bytes (`what` names the file's role in
/// the size message, e.g. "a study file").
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputFileError> {
    let io = |e: std::io::Error| InputFileError::Io(e.to_string());
    let file = open_nonblocking(path).map_err(io)?;
    let ft = file.metadata().map_err(io)?.file_type();
    if !ft.is_file() {
        return Err(InputFileError::NotRegular { kind: kind_of(ft) });
    }
    // Read at most one byte past the limit, whatever the file grows to meanwhile.
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(InputFileError::TooLarge {
            limit,
            what,
            line: line_at_byte(&bytes, limit as usize),
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        let line = line_at_byte(e.as_bytes(), e.utf8_error().valid_up_to());
        InputFileError::NotUtf8 {
            line,
            detail: e.utf8_error().to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_of_byte_offsets() {
        let b = b"a\nbc\n\nd";
        assert_eq!(line_at_byte(b, 0), 1);
        assert_eq!(line_at_byte(b, 2), 2);
        assert_eq!(line_at_byte(b, 6), 4);
        assert_eq!(line_at_byte(b, 100), 4);
    }
}
