//! The operating-system pieces of the report-folder swap: `renameat2` on Linux, whether a
//! process is alive, the host name.

use std::io;
use std::path::Path;
use std::sync::OnceLock;

/// Atomically exchange `a` and `b` (both must exist). `Ok(false)`: not supported here (not
/// Linux, or a kernel/file system without `RENAME_EXCHANGE`); nothing was done.
pub(crate) fn exchange(a: &Path, b: &Path) -> io::Result<bool> {
    #[cfg(target_os = "linux")]
    {
        linux::renameat2(a, b, linux::RENAME_EXCHANGE)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (a, b);
        Ok(false)
    }
}

/// Rename `from` to `to`, failing with `AlreadyExists` if `to` exists (even as an empty folder).
/// `Ok(false)`: not supported here; nothing was done.
pub(crate) fn rename_noreplace(from: &Path, to: &Path) -> io::Result<bool> {
    #[cfg(target_os = "linux")]
    {
        linux::renameat2(from, to, linux::RENAME_NOREPLACE)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (from, to);
        Ok(false)
    }
}

/// Whether this process may create entries in the folder `dir` (`access(dir, W_OK | X_OK)`; on
/// systems without it, assumed yes and left to the write itself).
pub(crate) fn may_create_in(dir: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        match std::ffi::CString::new(dir.as_os_str().as_bytes()) {
            // SAFETY: a valid NUL-terminated path; access() only reads it.
            Ok(c) => unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) == 0 },
            Err(_) => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        true
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use std::ffi::CString;
    use std::io;
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;

    // include/uapi/linux/fs.h; stable kernel ABI.
    pub const RENAME_NOREPLACE: libc::c_uint = 1;
    pub const RENAME_EXCHANGE: libc::c_uint = 2;

    /// `renameat2(AT_FDCWD, from, AT_FDCWD, to, flags)` through the raw system call (any libc,
    /// any glibc version). `Ok(false)` if the kernel or the file system does not support it.
    pub fn renameat2(from: &Path, to: &Path, flags: libc::c_uint) -> io::Result<bool> {
        let from = CString::new(from.as_os_str().as_bytes())?;
        let to = CString::new(to.as_os_str().as_bytes())?;
        // SAFETY: both pointers are valid NUL-terminated strings for the duration of the call;
        // the system call reads them and touches no other memory of ours.
        let r = unsafe {
            libc::syscall(
                libc::SYS_renameat2,
                libc::AT_FDCWD,
                from.as_ptr(),
                libc::AT_FDCWD,
                to.as_ptr(),
                flags,
            )
        };
        if r == 0 {
            return Ok(true);
        }
        let e = io::Error::last_os_error();
        match e.raw_os_error() {
            // Old kernel; file system without the flag (e.g. some network or FUSE ones).
            Some(libc::ENOSYS) | Some(libc::EINVAL) | Some(libc::EOPNOTSUPP) => Ok(false),
            _ => Err(e),
        }
    }
}

/// Whether process `pid` of this host is alive: `Some(false)` only when it certainly is not
/// (`kill(pid, 0)` fails with `ESRCH`); `None` when it cannot be told.
pub(crate) fn process_alive(pid: u32) -> Option<bool> {
    #[cfg(unix)]
    {
        let Ok(p) = libc::pid_t::try_from(pid) else {
            return None;
        };
        if p <= 0 {
            return None;
        }
        // SAFETY: signal 0 sends nothing; it only asks whether `p` exists.
        let r = unsafe { libc::kill(p, 0) };
        if r == 0 {
            return Some(true);
        }
        match io::Error::last_os_error().raw_os_error() {
            Some(libc::ESRCH) => Some(false),
            // EPERM: it exists, owned by someone else.
            Some(libc::EPERM) => Some(true),
            _ => None,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        None
    }
}

/// This machine's name as it appears in temporary folder names: letters, digits, `-` and `_`
/// only (dots and anything else become `_`), at most 64 characters, `unknown` if none.
pub(crate) fn host_name() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .or_else(gethostname)
            .unwrap_or_default();
        sanitize_host(&raw)
    })
}

pub(crate) fn sanitize_host(raw: &str) -> String {
    let s: String = raw
        .chars()
        .take(64)
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "unknown".into()
    } else {
        s
    }
}

#[cfg(unix)]
fn gethostname() -> Option<String> {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for `buf.len()` bytes; gethostname writes at most that many.
    let r = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if r != 0 {
        return None;
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    let s = String::from_utf8_lossy(&buf[..end]).trim().to_string();
    (!s.is_empty()).then_some(s)
}

#[cfg(not(unix))]
fn gethostname() -> Option<String> {
    std::env::var("COMPUTERNAME").ok()
}
