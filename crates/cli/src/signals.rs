//! The binary's signal handlers: SIGINT (Ctrl-C), SIGTERM (a batch scheduler's time
//! limit) and SIGHUP set the process's stop flag ([`polytube_runs::rundir::stop_flag`], a
//! [`polytube_core::observe::StopFlag`]) to the signal's number; every run then
//! checkpoints the step it reached and the program exits with 128 + the signal (130, 143,
//! 129). A second signal of the same kind while the first is handled ends the program at
//! once (its runs resume from their last checkpoint). A signal that the process inherited
//! as ignored (`nohup` ignores SIGHUP, a shell's background job SIGINT) stays ignored: its
//! handler is not installed.
//!
//! SIGXFSZ (a write past the file size limit, `ulimit -f`) is caught and ignored, so that
//! the write fails instead of killing the program: the error then names the file, and a
//! run keeps its last checkpoint.

use anyhow::{Context, Result};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Installs the handlers (once per process; later calls do nothing).
pub fn install() -> Result<()> {
    static DONE: std::sync::OnceLock<()> = std::sync::OnceLock::new();
    if DONE.get().is_some() {
        return Ok(());
    }
    let flag = polytube_runs::rundir::stop_flag().handle();
    let ignored = inherited_ignored();
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        if ignored.contains(&sig) {
            continue;
        }
        // A second signal while the flag is up ends the process (the default action).
        let armed = Arc::new(AtomicBool::new(false));
        signal_hook::flag::register_conditional_default(sig, Arc::clone(&armed))
            .context("cannot install a signal handler")?;
        signal_hook::flag::register(sig, armed).context("cannot install a signal handler")?;
        signal_hook::flag::register_usize(sig, Arc::clone(&flag), sig as usize)
            .context("cannot install a signal handler")?;
    }
    let _ = DONE.set(());
    Ok(())
}

/// The signals the process was started with set to "ignore", from the `SigIgn` mask of
/// `/proc/self/status` (bit k − 1 for signal k); none where that cannot be read.
fn inherited_ignored() -> Vec<i32> {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let mask = status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .unwrap_or(0);
    [SIGINT, SIGTERM, SIGHUP]
        .into_iter()
        .filter(|&s| (1..=64).contains(&s) && mask & (1u64 << (s - 1)) != 0)
        .collect()
}

/// Catches SIGXFSZ, whose default action ends the program without a word: a write past
/// the file size limit then fails with EFBIG ("File too large"), which the writer reports
/// naming its file.
pub fn catch_file_size_limit() -> Result<()> {
    signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)))
        .context("cannot install a signal handler")?;
    Ok(())
}

/// The name of a signal number, for messages.
pub fn name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "interrupted (SIGINT)",
        SIGTERM => "terminated (SIGTERM)",
        SIGHUP => "hung up (SIGHUP)",
        _ => "stopped",
    }
}
