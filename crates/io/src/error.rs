//! The binary's error classes: bad input (exit status 2) and everything else (1).
//!
//! Anything a user typed or fed in that is wrong — a config key, a value out of range, a
//! missing or malformed file, a bad flag — becomes an [`InputError`], which `main` reports
//! on one line with exit status 2. Runtime failures (a run that blew up, a full disk) exit
//! with 1. Nothing a user feeds in may panic.

use std::fmt;

/// Bad input: one line saying what and where.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError(pub String);

impl InputError {
    /// An input error with this message.
    pub fn new(msg: impl Into<String>) -> InputError {
        InputError(msg.into())
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

impl From<crate::config::ConfigError> for InputError {
    fn from(e: crate::config::ConfigError) -> InputError {
        InputError(e.to_string())
    }
}

impl From<crate::xyz::XyzError> for InputError {
    fn from(e: crate::xyz::XyzError) -> InputError {
        InputError(e.to_string())
    }
}

/// A run stopped on request (a signal, or a caller setting the stop flag) after saving its
/// state, so that it can be resumed: exit status 128 + the signal number (130 for SIGINT,
/// 143 for SIGTERM, 129 for SIGHUP), as a shell reports a process the signal ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Interrupted {
    /// The signal number (or another reason code ≥ 1).
    pub signal: i32,
    /// Where the run stopped and how to continue it.
    pub message: String,
}

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Interrupted {}

/// The [`Interrupted`] cause of an error, if any.
pub fn interrupted(e: &anyhow::Error) -> Option<&Interrupted> {
    e.chain().find_map(|c| c.downcast_ref::<Interrupted>())
}

/// The exit status for an error: 128 + the signal for an [`Interrupted`] run, 2 if any
/// cause is an [`InputError`], else 1.
pub fn exit_status(e: &anyhow::Error) -> u8 {
    if let Some(i) = interrupted(e) {
        return u8::try_from(128 + i.signal.clamp(1, 127)).unwrap_or(1);
    }
    if e.chain().any(|c| c.downcast_ref::<InputError>().is_some()) {
        2
    } else {
        1
    }
}

/// Flattens an error chain to one line.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for c in e.chain() {
        let s = c.to_string().replace('\n', " ");
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}
