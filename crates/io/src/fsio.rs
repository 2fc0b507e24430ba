//! Crash-safe file writing: whole files are written to a temporary sibling, synced and
//! renamed over the target, so that a kill at any moment leaves either the old file or
//! the new one, never a torn one. Appended files (trajectories, time series) are synced
//! before each checkpoint, which records their lengths; a resumed run truncates them back
//! to those lengths. No file is ever opened for writing through a symbolic link
//! ([`open_no_follow`]; a rename replaces a link, never its target).

use anyhow::{Context, Result};
use std::collections::HashMap;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock, Weak};

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename, fsync of the folder).
/// An error names `path` (the temporary, which is removed, only when renaming it failed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = tmp_path(path);
    let written = (|| -> Result<()> {
        let mut f = open_no_follow(OpenOptions::new().write(true).create_new(true), &tmp)
            .with_context(|| format!("cannot create `{}`", path.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .with_context(|| format!("cannot write `{}`", path.display()))?;
        fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename `{}` to `{}`", tmp.display(), path.display()))
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written?;
    sync_dir(path);
    Ok(())
}

/// A fresh temporary sibling for [`write_atomic`]: `.NAME.PID.COUNTER.tmp` beside `path`,
/// unique to this process and call, so that processes (and threads) writing the same file
/// at once never share a temporary and the last rename wins whole.
pub fn tmp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}.{k}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Whether `name` is a temporary file of [`write_atomic`] for the file `target`
/// (`.TARGET.PID.COUNTER.tmp`), or the `TARGET.tmp` of earlier versions.
pub fn is_tmp_of(name: &str, target: &str) -> bool {
    if name == format!("{target}.tmp") {
        return true;
    }
    let Some(rest) = name
        .strip_prefix('.')
        .and_then(|r| r.strip_prefix(target))
        .and_then(|r| r.strip_prefix('.'))
        .and_then(|r| r.strip_suffix(".tmp"))
    else {
        return false;
    };
    let mut parts = rest.split('.');
    let digits =
        |p: Option<&str>| p.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()));
    digits(parts.next()) && digits(parts.next()) && parts.next().is_none()
}

/// Opens `path` with `options` without following a symbolic link in its place: a link
/// there is an error naming it (an [`crate::error::InputError`]), so that a write never
/// lands in the file the link points to.
pub fn open_no_follow(options: &mut OpenOptions, path: &Path) -> Result<File> {
    match options.custom_flags(libc::O_NOFOLLOW).open(path) {
        Ok(f) => Ok(f),
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
            Err(crate::error::InputError::new(format!(
                "`{}` is a symbolic link, which polytube never writes through: remove it or choose another directory",
                path.display()
            ))
            .into())
        }
        Err(e) => Err(e).with_context(|| format!("cannot open `{}`", path.display())),
    }
}

/// Creates (or truncates) `path` for writing, without following a symbolic link there
/// ([`open_no_follow`]).
pub fn create_no_follow(path: &Path) -> Result<File> {
    open_no_follow(
        OpenOptions::new().write(true).create(true).truncate(true),
        path,
    )
}

/// The name of the lock file of a directory held by a polytube process.
pub const LOCK_FILE: &str = ".polytube.lock";

/// An advisory lock on a directory: `DIR/.polytube.lock`, holding the pid of the process,
/// locked with the operating system's file lock (flock) for as long as any clone of the
/// guard lives, and removed when the last clone is dropped (a taker that locked the file
/// just before its removal sees that the path no longer names its file and takes the
/// lock again). The operating system releases the lock when the process ends, however it
/// ends (kill -9 included); the file a killed process leaves behind is harmless: the next
/// taker locks it. Taking the lock of a directory this process already holds returns
/// the same lock, so nested callers (a run inside a reproduction) do not lock themselves
/// out.
#[derive(Clone, Debug)]
pub struct DirLock {
    _inner: Arc<LockInner>,
}

#[derive(Debug)]
struct LockInner {
    key: PathBuf,
    _file: File,
}

impl Drop for LockInner {
    fn drop(&mut self) {
        let mut held = held_locks().lock().unwrap_or_else(|p| p.into_inner());
        if held.get(&self.key).is_some_and(|w| w.strong_count() == 0) {
            held.remove(&self.key);
        }
        // Still holding the lock: remove the file if the path names it.
        let path = self.key.join(LOCK_FILE);
        if same_file(&self._file, &path) {
            let _ = fs::remove_file(&path);
        }
    }
}

/// Whether `path` names the open file `file` (the same device and inode), not following
/// a symbolic link.
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::symlink_metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

fn held_locks() -> &'static Mutex<HashMap<PathBuf, Weak<LockInner>>> {
    static HELD: OnceLock<Mutex<HashMap<PathBuf, Weak<LockInner>>>> = OnceLock::new();
    HELD.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The pid written in a lock file, for messages ("pid N", or "another process").
fn holder(lock: &Path) -> String {
    match fs::read_to_string(lock)
        .ok()
        .and_then(|s| s.trim().parse::<u32>().ok())
    {
        Some(pid) => format!("polytube process {pid}"),
        None => "another polytube process".to_string(),
    }
}

impl DirLock {
    /// Locks the existing directory `dir`, or fails at once with a one-line error naming the
    /// pid of the process that holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        Self::take(dir, false)
    }

    /// Locks the existing directory `dir`, waiting for another process to release it (for
    /// short updates of files that many processes share, such as a sweep's index).
    pub fn acquire_wait(dir: &Path) -> Result<DirLock> {
        Self::take(dir, true)
    }

    fn take(dir: &Path, wait: bool) -> Result<DirLock> {
        let key =
            fs::canonicalize(dir).with_context(|| format!("cannot lock `{}`", dir.display()))?;
        let mut held = held_locks().lock().unwrap_or_else(|p| p.into_inner());
        if let Some(inner) = held.get(&key).and_then(Weak::upgrade) {
            return Ok(DirLock { _inner: inner });
        }
        let path = dir.join(LOCK_FILE);
        let mut file = loop {
            let file = open_no_follow(
                OpenOptions::new()
                    .create(true)
                    .truncate(false)
                    .read(true)
                    .write(true),
                &path,
            )
            .with_context(|| format!("cannot open the lock file `{}`", path.display()))?;
            if wait {
                drop(held);
                file.lock()
                    .with_context(|| format!("cannot lock `{}`", path.display()))?;
                held = held_locks().lock().unwrap_or_else(|p| p.into_inner());
            } else {
                match file.try_lock() {
                    Ok(()) => {}
                    Err(std::fs::TryLockError::WouldBlock) => {
                        anyhow::bail!(crate::error::InputError::new(format!(
                            "`{}` is in use by {} (its lock `{}` is held): wait for it to finish, or choose another directory",
                            dir.display(),
                            holder(&path),
                            path.display()
                        )));
                    }
                    Err(std::fs::TryLockError::Error(e)) => {
                        return Err(e).with_context(|| format!("cannot lock `{}`", path.display()));
                    }
                }
            }
            // The holder before may have removed the file after this one opened it: then
            // the lock is on a file no longer at the path, and is taken again.
            if same_file(&file, &path) {
                break file;
            }
        };
        file.set_len(0)
            .and_then(|()| file.write_all(format!("{}\n", std::process::id()).as_bytes()))
            .with_context(|| format!("cannot write `{}`", path.display()))?;
        let inner = Arc::new(LockInner {
            key: key.clone(),
            _file: file,
        });
        held.insert(key, Arc::downgrade(&inner));
        Ok(DirLock { _inner: inner })
    }
}

/// Creates the directory `dir` as a claim: succeeds only for the one process (or thread)
/// that created it; `Ok(false)` when it existed already. Its parent is created as needed.
pub fn claim_dir(dir: &Path) -> Result<bool> {
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent)
            .with_context(|| format!("cannot create `{}`", parent.display()))?;
    }
    match fs::create_dir(dir) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e).with_context(|| format!("cannot create `{}`", dir.display())),
    }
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
    let f = open_no_follow(
        OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true),
        path,
    )?;
    let have = f
        .metadata()
        .with_context(|| format!("cannot read `{}`", path.display()))?
        .len();
    if have < len {
        anyhow::bail!(
            "`{}` has {have} bytes but the checkpoint recorded {len}: the run directory was changed",
            path.display()
        );
    }
    let mut f = f;
    use std::io::Seek;
    f.set_len(len)
        .and_then(|()| f.seek(std::io::SeekFrom::End(0)).map(drop))
        .with_context(|| format!("cannot truncate `{}` to {len} bytes", path.display()))?;
    Ok(f)
}

/// The most bytes a configuration file, a sweep plan or an umbrella plan may have (4 MiB):
/// [`read_text_limited`] refuses a longer file before reading more of it.
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// Reads the text file `path`, refusing a file (or a device that never ends, such as
/// `/dev/zero`) longer than `limit` bytes after reading `limit + 1` of it: the error's
/// message names the limit ("larger than 4 MiB, the most this file may have").
pub fn read_text_limited(path: &Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    File::open(path)?
        .take(limit.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        let size = if limit.is_multiple_of(1 << 20) {
            format!("{} MiB", limit >> 20)
        } else {
            format!("{limit} bytes")
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {size}, the most this file may have"),
        ));
    }
    String::from_utf8(bytes)
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not UTF-8 text"))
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
        let left: Vec<_> = fs::read_dir(d.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "only a.txt is left");
    }

    #[test]
    fn temporaries_are_unique_and_recognised() {
        let p = Path::new("d/config.toml");
        let (a, b) = (tmp_path(p), tmp_path(p));
        assert_ne!(a, b);
        let name = a.file_name().unwrap().to_str().unwrap();
        assert!(is_tmp_of(name, "config.toml"), "{name}");
        assert!(is_tmp_of("config.toml.tmp", "config.toml"));
        assert!(!is_tmp_of("notes.tmp", "config.toml"));
        assert!(!is_tmp_of(".config.toml.x.1.tmp", "config.toml"));
    }

    #[test]
    fn many_threads_write_one_file_at_once() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("index.json");
        std::thread::scope(|s| {
            for t in 0..8 {
                let p = &p;
                s.spawn(move || {
                    for _ in 0..50 {
                        write_atomic(p, format!("{t}").as_bytes()).unwrap();
                    }
                });
            }
        });
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_lock_is_shared_within_a_process_and_released_on_drop() {
        let d = tempfile::tempdir().unwrap();
        let a = DirLock::acquire(d.path()).unwrap();
        let b = DirLock::acquire(d.path()).unwrap();
        let pid = fs::read_to_string(d.path().join(LOCK_FILE)).unwrap();
        assert_eq!(pid.trim(), std::process::id().to_string());
        // Another open file description conflicts, as another process would.
        let other = File::open(d.path().join(LOCK_FILE)).unwrap();
        assert!(other.try_lock().is_err());
        drop((a, b));
        other.try_lock().unwrap();
    }

    #[test]
    fn a_directory_is_claimed_once() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("runs").join("a");
        assert!(claim_dir(&p).unwrap());
        assert!(!claim_dir(&p).unwrap());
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
