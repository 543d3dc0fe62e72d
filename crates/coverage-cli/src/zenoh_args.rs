//! The flags of Zenoh's own examples, as every process of the swarm takes
//! them. Only the flags live here; `coverage-zenoh` turns them into a
//! session's configuration.

use std::ffi::OsString;
use std::path::PathBuf;

/// The flags of Zenoh's own examples, shared by `sim-world`, `robot-node`
/// and `swarm router`.
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct ZenohArgs {
    /// A Zenoh configuration file (JSON5). Default: the file named by
    /// `ZENOH_CONFIG`, else Zenoh's defaults.
    #[arg(long = "config", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// `peer`, `client` or `router` (default: router for sim-world, client
    /// for robot-node).
    #[arg(long, value_parser = ["peer", "client", "router"])]
    pub mode: Option<String>,
    /// Endpoints to connect to (repeatable). Without a configuration file,
    /// a client connects to `tcp/127.0.0.1:7447` ([`LOOPBACK_ROUTER`]).
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoints to listen on (repeatable), e.g. `tcp/0.0.0.0:7447` to be
    /// reached from other hosts. Without a configuration file, a router
    /// listens on `tcp/127.0.0.1:7447` and a peer on a free loopback port:
    /// nothing is reachable from another host unless asked for.
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Scout for peers and routers by multicast (off unless asked for, or
    /// turned on by a configuration file).
    #[arg(long, conflicts_with = "no_multicast_scouting")]
    pub multicast_scouting: bool,
    /// No multicast scouting: the default since it became opt-in; kept so
    /// that command lines that say it still parse.
    #[arg(long)]
    pub no_multicast_scouting: bool,
    /// How the messages of a tick travel: `udp` adds, beside each `tcp/`
    /// endpoint, a UDP one at the same address and port, on which a
    /// real-time run's per-tick messages go best effort (a loss costs one
    /// message, never a retransmission's wait); `tcp` puts everything on
    /// TCP. Over `tls/` and `quic/` endpoints `udp` opens QUIC with
    /// datagrams beside its streams, authenticated as TLS is. Lockstep runs send everything reliably on
    /// either (PROTOCOL.md, "Two paths"). Both ends must say the same.
    #[arg(long, value_enum, default_value_t = Transport::DEFAULT)]
    pub transport: Transport,
}

/// How the messages of a tick travel (`--transport`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Transport {
    /// Everything on the reliable links (TCP, or TLS).
    #[default]
    Tcp,
    /// A real-time run's per-tick messages on a best-effort link beside the
    /// reliable one (UDP beside TCP; QUIC datagrams beside its streams).
    Udp,
}

impl Transport {
    /// The transport a flag left unsaid stands for.
    pub const DEFAULT: Transport = Transport::Tcp;

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Transport::Tcp => "tcp",
            Transport::Udp => "udp",
        }
    }
}

/// Where a client connects, and a router listens, when neither flags nor a
/// configuration file say: the host's own loopback.
pub const LOOPBACK_ROUTER: &str = "tcp/127.0.0.1:7447";

impl ZenohArgs {
    /// Flags that connect to `endpoint` (a launcher's children), with no
    /// multicast scouting.
    pub fn connecting(endpoint: &str) -> Self {
        Self {
            connect: vec![endpoint.to_owned()],
            no_multicast_scouting: true,
            ..Self::default()
        }
    }

    /// Flags that listen on `endpoint` (a launcher's router), with no
    /// multicast scouting.
    pub fn listening(endpoint: &str) -> Self {
        Self {
            listen: vec![endpoint.to_owned()],
            no_multicast_scouting: true,
            ..Self::default()
        }
    }

    /// The command line that parses back into these flags.
    pub fn to_args(&self) -> Vec<OsString> {
        let mut out = crate::ArgList::default();
        out.opt("--config", self.config.as_ref());
        out.opt("--mode", self.mode.as_ref());
        out.each("--connect", &self.connect);
        out.each("--listen", &self.listen);
        out.flag("--multicast-scouting", self.multicast_scouting);
        out.flag("--no-multicast-scouting", self.no_multicast_scouting);
        if self.transport != Transport::DEFAULT {
            out.opt("--transport", Some(&self.transport.name()));
        }
        out.into_vec()
    }
}
