//! Output safety: every file hx writes goes to a temporary file beside its destination and is renamed into
//! place only when complete, so a crash or an error never leaves a half-written output. The temporary files
//! in progress are registered, so the binary's SIGINT/SIGTERM handler can remove them
//! ([`remove_pending_temp_files`]). Input safety: every input is read through [`read_input`], capped in size.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files created by [`temp_file_in`] that may still be in progress.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary output file still in progress (a file already renamed into place or removed is
/// gone from its temporary path, so removing it again does nothing). For the binary's signal handler.
pub fn remove_pending_temp_files() {
    for p in pending().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

fn forget_pending(p: &Path) {
    pending().retain(|q| q != p);
}

/// Writes `path` atomically: `fill` writes the content into a temporary file in the same folder, which is
/// flushed, synced and renamed over `path` only if `fill` succeeds. On error the temporary file is removed
/// and `path` is left as it was.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut tmp = temp_file_in(&dir, ".tmp")?;
    let tmp_path = tmp.path().to_path_buf();
    let r = (|| {
        {
            let mut w = std::io::BufWriter::new(tmp.as_file_mut());
            fill(&mut w)?;
            w.flush().map_err(|e| Error::io(path, e))?;
        }
        tmp.as_file().sync_all().map_err(|e| Error::io(path, e))?;
        tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
        Ok(())
    })();
    forget_pending(&tmp_path);
    r
}

/// A temporary file `.hx-*SUFFIX` in `dir`, to be renamed into place when complete. Its mode is 0644 like a
/// file the user writes (tempfile's default, 0600, would make outputs and shipped demos private).
pub(crate) fn temp_file_in(dir: &Path, suffix: &str) -> Result<tempfile::NamedTempFile> {
    let mut b = tempfile::Builder::new();
    b.prefix(".hx-").suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let f = b.tempfile_in(dir).map_err(|e| Error::io(dir, e))?;
    pending().push(f.path().to_path_buf());
    Ok(f)
}

/// Writes bytes atomically (see [`write_atomic`]).
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, e)))
}

/// Serialises `value` as pretty JSON (with a trailing newline) and writes it atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| Error::Json {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    text.push('\n');
    write_bytes_atomic(path, text.as_bytes())
}

/// What kind of input a file is: each kind has its own size cap (docs/formats.md, "Input size caps").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A JSON file (models, tasks, problems, objects, hand configs, contact models): 16 MiB.
    Json,
    /// An MCAP log (hx logs, rosbag2): 256 MiB; the first 8 bytes must be the MCAP magic.
    Mcap,
    /// A URDF (XML): 16 MiB.
    Urdf,
}

impl InputKind {
    /// The largest file of this kind hx reads, bytes.
    pub fn cap(self) -> u64 {
        match self {
            InputKind::Json | InputKind::Urdf => 16 << 20,
            InputKind::Mcap => 256 << 20,
        }
    }

    fn name(self) -> &'static str {
        match self {
            InputKind::Json => "a JSON or text input",
            InputKind::Mcap => "an MCAP file",
            InputKind::Urdf => "a URDF file",
        }
    }
}

/// Reads a whole input file of `kind`, refusing one larger than [`InputKind::cap`] before reading it (and,
/// for a device or pipe whose size is unknown, after reading at most the cap plus one byte). An MCAP file
/// must start with the MCAP magic, checked before the rest is read. Errors name the file.
pub fn read_input(path: &Path, kind: InputKind) -> Result<Vec<u8>> {
    use std::io::Read;
    let cap = kind.cap();
    let too_large = || Error::TooLarge {
        path: path.to_path_buf(),
        kind: kind.name(),
        cap_mib: cap >> 20,
    };
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
        ));
    }
    if meta.is_file() && meta.len() > cap {
        return Err(too_large());
    }
    let mut limited = file.take(cap + 1);
    let hint = if meta.is_file() {
        meta.len().min(cap)
    } else {
        0
    };
    // `hint` is at most the cap (256 MiB), so it fits usize.
    let mut bytes = Vec::with_capacity(hint as usize);
    if kind == InputKind::Mcap {
        let mut head = [0u8; 8];
        let mut got = 0;
        while got < head.len() {
            match limited.read(&mut head[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::io(path, e)),
            }
        }
        if &head[..got] != b"\x89MCAP0\r\n" {
            let other = read_input(path, InputKind::Json)
                .ok()
                .and_then(|b| crate::kind::identify_bytes(&b));
            if let Some(k) = other.filter(|k| *k != crate::kind::FileKind::Log) {
                return Err(Error::mcap(
                    path,
                    format!("this is {}, not an MCAP log", k.described()),
                ));
            }
            return Err(Error::mcap(
                path,
                "not a readable MCAP file (truncated or corrupted?): at byte 0: no MCAP magic at the start",
            ));
        }
        bytes.extend_from_slice(&head);
    }
    limited
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > cap {
        return Err(too_large());
    }
    Ok(bytes)
}

/// Reads a whole text or JSON file, naming it on error (capped as [`InputKind::Json`]; see [`read_input`]).
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    read_input(path, InputKind::Json)
}

/// Reads and parses a JSON file (at most [`InputKind::Json`]'s cap), naming the file (and serde's
/// line/column) on error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    read_json_inner(path, None)
}

/// [`read_json`] of a file expected to be of `kind`: a file of another hx kind is named as such ("this is
/// a contact model, not a DMP model") instead of by its first mismatching field.
pub fn read_json_of<T: serde::de::DeserializeOwned>(
    path: &Path,
    kind: crate::kind::FileKind,
) -> Result<T> {
    read_json_inner(path, Some(kind))
}

fn read_json_inner<T: serde::de::DeserializeOwned>(
    path: &Path,
    expected: Option<crate::kind::FileKind>,
) -> Result<T> {
    let bytes = read_input(path, InputKind::Json)?;
    if let Some(message) = expected.and_then(|k| crate::kind::mismatch(&bytes, k)) {
        return Err(Error::Json {
            path: path.to_path_buf(),
            message,
        });
    }
    serde_json::from_slice(&bytes).map_err(|e| Error::Json {
        path: path.to_path_buf(),
        message: crate::error::escape(&e.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_fill_leaves_old_content_and_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        write_bytes_atomic(&p, b"old").unwrap();
        let r = write_atomic(&p, |w| {
            w.write_all(b"half").unwrap();
            Err(Error::failed("boom"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary file left behind");
    }

    #[test]
    fn inputs_are_capped_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.json");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(InputKind::Json.cap() + 1).unwrap();
        let e = read_input(&p, InputKind::Json).unwrap_err();
        assert!(e.to_string().contains("too large"), "{e}");
        assert_eq!(e.exit_code(), 2);
        #[cfg(unix)]
        {
            let e = read_input(Path::new("/dev/zero"), InputKind::Json).unwrap_err();
            assert!(e.to_string().contains("at most 16 MiB"), "{e}");
            let e = read_input(Path::new("/dev/zero"), InputKind::Mcap).unwrap_err();
            assert!(e.to_string().contains("no MCAP magic"), "{e}");
        }
        let e = read_input(dir.path(), InputKind::Json).unwrap_err();
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn writes_into_new_folder() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a/b/c.txt");
        write_bytes_atomic(&p, b"x").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"x");
    }
}
