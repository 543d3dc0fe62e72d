//! Zenoh for the coverage swarm: the flags every Zenoh program takes
//! ([`ZenohArgs`]: `--config`, `--mode`, `--connect`, `--listen`,
//! `--no-multicast-scouting`), turned into a [`zenoh::Config`], and
//! [`Traffic`], which encodes and decodes the wire messages while counting
//! bytes and rejected payloads.

mod args;
mod traffic;

pub use args::ZenohArgs;
pub use traffic::Traffic;
pub use zenoh;
