//! One module per subcommand.

pub mod compare;
pub mod snapshot;
pub mod sweep;
