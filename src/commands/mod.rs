//! One module per subcommand.

pub mod compare;
pub mod faultsim;
pub mod replay;
pub mod router;
pub mod run;
pub mod snapshot;
pub mod sweep;
