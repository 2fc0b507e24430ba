//! The `polytube` program: argument parsing ([`commands`], one module per subcommand)
//! and the terminal's progress bar ([`progress`]); everything else is in the libraries
//! (`polytube-core`, `-analysis`, `-io`, `-runs`, `-viz`, `-reproduce`).

pub mod commands;
pub mod progress;
pub mod signals;
