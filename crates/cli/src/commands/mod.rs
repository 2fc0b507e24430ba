//! The subcommands of the binary, one module each.

pub mod analyze;
pub mod bench;
pub mod run;
pub mod theory;
pub mod tools;
