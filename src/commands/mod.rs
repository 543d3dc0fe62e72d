//! One module per subcommand.

pub mod compare;
pub mod run;
pub mod snapshot;
pub mod sweep;
