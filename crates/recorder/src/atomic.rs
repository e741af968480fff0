//! All-or-nothing file output for the recorder (the stage after a run, before
//! the CLI). A crash or a full disk must never leave a truncated PNG or CSV
//! that looks like a finished result, so every file is written next to its
//! target under a temporary name, flushed to disk, and renamed into place.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::RecorderError;

/// Distinguishes temp files of concurrent writers inside one process; the
/// process id distinguishes separate processes.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: readers see either the old file or
/// the complete new one, never a partial write.
///
/// The temporary file lives in the target's directory because `rename` is only
/// atomic within one file system. On any failure the temporary file is
/// removed and the error names `path` (the file the caller asked for).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RecorderError> {
    let io_err = |source: io::Error| RecorderError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        io_err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "output path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };

    let (tmp_path, mut file) = create_temp(&dir, &file_name.to_string_lossy()).map_err(io_err)?;
    let result = (|| {
        file.write_all(bytes)?;
        // Without the fsync a crash after the rename could expose a file
        // whose name is final but whose data never reached the disk.
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp_path, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp_path);
        return Err(io_err(e));
    }
    sync_dir(&dir);
    Ok(())
}

/// Creates a fresh hidden temp file; `create_new` guarantees we never
/// clobber somebody else's file that happens to have the same name.
fn create_temp(dir: &Path, target_name: &str) -> io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let candidate = dir.join(format!(".{target_name}.{pid}.{n}.tmp"));
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&candidate)
        {
            Ok(f) => return Ok((candidate, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// Makes the rename itself durable. Best effort: some file systems refuse to
/// fsync a directory, and the data is already safely in place by now.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}
