//! The subcommands of the binary, one module each.

pub mod analyze;
pub mod bench;
pub mod reproduce;
pub mod run;
pub mod sweep;
pub mod theory;
pub mod tools;
pub mod umbrella;
pub mod visual;
