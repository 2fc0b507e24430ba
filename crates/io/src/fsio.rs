//! Crash-safe file writing: whole files are written to a temporary sibling, synced and
//! renamed over the target, so that a kill at any moment leaves either the old file or
//! the new one, never a torn one. Appended files (trajectories, time series) are synced
//! before each checkpoint, which records their lengths; a resumed run truncates them back
//! to those lengths.

use anyhow::{Context, Result};
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename, fsync of the folder).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = tmp_path(path);
    {
        let mut f =
            File::create(&tmp).with_context(|| format!("cannot create `{}`", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("cannot write `{}`", tmp.display()))?;
        f.sync_all()
            .with_context(|| format!("cannot sync `{}`", tmp.display()))?;
    }
    fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename `{}` to `{}`", tmp.display(), path.display()))?;
    sync_dir(path);
    Ok(())
}

/// The temporary sibling used by [`write_atomic`]: `NAME.tmp` beside `path`.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Syncs the folder holding `path`, so that a rename in it is durable (best effort: not
/// every file system lets a folder be opened).
pub fn sync_dir(path: &Path) {
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

/// Opens `path` for appending after truncating it to `len` bytes (creating it if `len` is 0
/// and it does not exist). Errors if the file is shorter than `len`: then it was not the
/// file the checkpoint saw.
pub fn open_truncated(path: &Path, len: u64) -> Result<File> {
    let f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .with_context(|| format!("cannot open `{}`", path.display()))?;
    let have = f.metadata()?.len();
    if have < len {
        anyhow::bail!(
            "`{}` has {have} bytes but the checkpoint recorded {len}: the run directory was changed",
            path.display()
        );
    }
    f.set_len(len)?;
    let mut f = f;
    use std::io::Seek;
    f.seek(std::io::SeekFrom::End(0))?;
    Ok(f)
}

/// 64-bit FNV-1a hash, to detect a corrupted checkpoint.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert!(!tmp_path(&p).exists());
    }

    #[test]
    fn truncation_refuses_a_short_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("t.csv");
        fs::write(&p, b"0123456789").unwrap();
        drop(open_truncated(&p, 4).unwrap());
        assert_eq!(fs::read(&p).unwrap(), b"0123");
        assert!(open_truncated(&p, 10).is_err());
    }

    #[test]
    fn fnv_matches_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
    }
}
