//! Zenoh's flags ([`coverage_cli::ZenohArgs`]) turned into a session's
//! configuration.

use coverage_cli::{Transport, ZenohArgs};

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// The links a reliable endpoint stands for under `transport`: itself
/// alone over `tcp`; over `udp`, a `tcp/` endpoint with a `udp/` one at the
/// same address, and a `tls/` or `quic/` one becomes QUIC with datagrams
/// beside its streams (`quic/...?mixed_rel=auto`: datagrams where the
/// other end offers them too), authenticated as TLS is. Others are left as
/// they are.
pub fn links_of(endpoint: &str, transport: Transport) -> Vec<String> {
    if transport == Transport::Tcp {
        return vec![endpoint.to_owned()];
    }
    // `<proto>/<address>[?<metadata>][#<config>]`
    let (locator, config) = match endpoint.split_once('#') {
        Some((l, c)) => (l, Some(c)),
        None => (endpoint, None),
    };
    let with_config = |l: String| match config {
        Some(c) => format!("{l}#{c}"),
        None => l,
    };
    if let Some(rest) = locator.strip_prefix("tcp/") {
        let address = rest.split_once('?').map_or(rest, |(a, _)| a);
        vec![endpoint.to_owned(), format!("udp/{address}")]
    } else if let Some(rest) = locator
        .strip_prefix("tls/")
        .or_else(|| locator.strip_prefix("quic/"))
    {
        let quic = match rest.split_once('?') {
            Some((_, meta)) if meta.contains("mixed_rel=") => format!("quic/{rest}"),
            Some((a, meta)) => format!("quic/{a}?{meta};mixed_rel=auto"),
            None => format!("quic/{rest}?mixed_rel=auto"),
        };
        vec![with_config(quic)]
    } else {
        vec![endpoint.to_owned()]
    }
}

/// The JSON of the endpoints to connect to: each reliable endpoint with
/// its best-effort link, as one group (`allOf`) so that a client opens
/// both links to its one router.
fn connect_json(endpoints: &[String], transport: Transport) -> String {
    let groups: Vec<String> = endpoints
        .iter()
        .map(|e| match links_of(e, transport).as_slice() {
            [one] => format!("{one:?}"),
            many => format!(
                "{{\"strategy\":\"allOf\",\"locators\":{}}}",
                json_list(many)
            ),
        })
        .collect();
    format!("[{}]", groups.join(","))
}

/// Whether `endpoint` is a link over TCP (`tcp/` or `tls/`), which its
/// host's kernel closes when the process dies.
fn over_tcp(endpoint: &str) -> bool {
    endpoint.starts_with("tcp/") || endpoint.starts_with("tls/")
}

/// The JSON of the endpoints to listen on: each with its best-effort link,
/// and a `tls/` one as given too (its QUIC link replaces it for the
/// sessions of a tick, but a robot's presence session, [`presence_config`],
/// still connects over TLS).
fn listen_json(endpoints: &[String], transport: Transport) -> String {
    let mut all: Vec<String> = Vec::new();
    for e in endpoints {
        let links = links_of(e, transport);
        if over_tcp(e) && !links.contains(e) {
            all.push(e.clone());
        }
        all.extend(links);
    }
    json_list(&all)
}

/// Whether `config` opens or accepts a best-effort link (`udp/`, or QUIC
/// with datagrams): then the per-tick messages that make a robot's tick
/// late when lost go in copies ([`coverage_wire::copies`]).
pub fn has_best_effort_link(config: &zenoh::Config) -> bool {
    ["connect/endpoints", "listen/endpoints"].iter().any(|key| {
        config.get_json(key).is_ok_and(|j| {
            j.contains("udp/") || j.contains("mixed_rel=1") || j.contains("mixed_rel=auto")
        })
    })
}

/// The configuration of a robot's presence session, if it needs one: with
/// `--transport udp`, a second client session over the TCP links alone
/// (`tcp/` and `tls/` endpoints of `--connect`, or the loopback router's),
/// on which the robot declares its liveliness token.
///
/// A Zenoh session lasts while any of its links does. A killed process's
/// TCP link is closed by its kernel at once, so over TCP alone its router
/// drops its token within milliseconds; but its UDP link has nobody to
/// close it, and keeps the session, token and all, until the lease runs
/// out (10 s). The presence session has no UDP link, so a killed robot's
/// token goes as fast as over TCP, and the world sees the robot gone as
/// soon (BENCHMARKS.md, "Lossy networks"). None where it cannot help: for
/// a peer (its links are its own to make), over QUIC alone (UDP too), or
/// with a configuration file's own endpoints (they are its own).
///
/// # Errors
/// As [`zenoh_config`].
pub fn presence_config(args: &ZenohArgs) -> Result<Option<zenoh::Config>, String> {
    let client = args.mode.as_deref().is_none_or(|m| m == "client");
    if args.transport != Transport::Udp || !client {
        return Ok(None);
    }
    let from_file = args.config.is_some() || std::env::var_os("ZENOH_CONFIG").is_some();
    let connect: Vec<String> = match (args.connect.is_empty(), from_file) {
        (false, _) => args
            .connect
            .iter()
            .filter(|e| over_tcp(e))
            .cloned()
            .collect(),
        (true, false) => vec![coverage_cli::LOOPBACK_ROUTER.to_owned()],
        (true, true) => Vec::new(),
    };
    if connect.is_empty() {
        return Ok(None);
    }
    let reliable = ZenohArgs {
        transport: Transport::Tcp,
        connect,
        listen: Vec::new(),
        ..args.clone()
    };
    zenoh_config(&reliable, "client").map(Some)
}

/// How long one attempt to open or accept a link waits with
/// `--transport udp`: a handshake over a lossy UDP link is tried again
/// rather than waited for.
pub const UDP_HANDSHAKE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(2);
/// The first wait before trying again to connect, with `--transport udp`.
pub const UDP_RETRY_FIRST: std::time::Duration = std::time::Duration::from_millis(250);
/// The longest wait before trying again, with `--transport udp`.
pub const UDP_RETRY_MOST: std::time::Duration = std::time::Duration::from_secs(2);

/// Links a transport to one remote may have: the reliable one and the
/// best-effort one beside it.
const LINKS_PER_TRANSPORT: usize = 2;

/// The session configuration of `args`, with `default_mode` unless
/// `--mode` says otherwise. A client keeps trying to reach its router
/// instead of failing when the router is not up yet.
///
/// Without a configuration file (`--config` or `ZENOH_CONFIG`), the
/// defaults stay on the host: a router listens on
/// [`coverage_cli::LOOPBACK_ROUTER`], a peer on a free loopback port, a
/// client connects to the loopback router, and nobody scouts by multicast
/// unless `--multicast-scouting` says so. A configuration file keeps its
/// own listeners and scouting; flags given override it.
///
/// `--transport udp` gives every `tcp/` endpoint set here a `udp/` one at
/// the same address ([`links_of`]); the endpoints of a configuration file
/// are its own.
///
/// # Errors
/// A message naming the file or flag that Zenoh rejected.
pub fn zenoh_config(args: &ZenohArgs, default_mode: &str) -> Result<zenoh::Config, String> {
    let from_file = args.config.is_some() || std::env::var_os("ZENOH_CONFIG").is_some();
    let mut config = if let Some(path) = &args.config {
        zenoh::Config::from_file(path).map_err(|e| format!("{}: {e}", path.display()))?
    } else if from_file {
        zenoh::Config::from_env().map_err(|e| format!("ZENOH_CONFIG: {e}"))?
    } else {
        zenoh::Config::default()
    };
    let set = |c: &mut zenoh::Config, key: &str, value: String| {
        c.insert_json5(key, &value)
            .map_err(|e| format!("zenoh config {key} = {value}: {e}"))
    };
    let mode = args.mode.clone().unwrap_or_else(|| default_mode.to_owned());
    if args.mode.is_some() || args.config.is_none() {
        set(&mut config, "mode", format!("{mode:?}"))?;
    }
    let loopback = |endpoint: &str| vec![endpoint.to_owned()];
    let connect = match (args.connect.is_empty(), from_file, mode.as_str()) {
        (false, _, _) => Some(args.connect.clone()),
        (true, false, "client") => Some(loopback(coverage_cli::LOOPBACK_ROUTER)),
        _ => None,
    };
    if let Some(endpoints) = connect {
        let json = connect_json(&endpoints, args.transport);
        set(&mut config, "connect/endpoints", json)?;
    }
    let listen = match (args.listen.is_empty(), from_file, mode.as_str()) {
        (false, _, _) => Some(args.listen.clone()),
        (true, false, "router") => Some(loopback(coverage_cli::LOOPBACK_ROUTER)),
        (true, false, "peer") => Some(loopback("tcp/127.0.0.1:0")),
        _ => None,
    };
    if let Some(endpoints) = listen {
        let json = listen_json(&endpoints, args.transport);
        set(&mut config, "listen/endpoints", json)?;
    }
    if args.transport == Transport::Udp {
        set(
            &mut config,
            "transport/unicast/max_links",
            LINKS_PER_TRANSPORT.to_string(),
        )?;
        // Zenoh's handshake on a UDP link is not resent: one of its four
        // messages lost, the attempt waits out the open timeout (10 s by
        // default) before the next. At 20% loss three attempts in five
        // fail, and robots took a minute to join; short attempts, retried
        // soon, join in a few seconds (BENCHMARKS.md, "Lossy networks").
        let ms = UDP_HANDSHAKE_TIMEOUT.as_millis().to_string();
        set(&mut config, "transport/unicast/open_timeout", ms.clone())?;
        set(&mut config, "transport/unicast/accept_timeout", ms)?;
        let retry = format!(
            "{{period_init_ms:{},period_max_ms:{},period_increase_factor:2}}",
            UDP_RETRY_FIRST.as_millis(),
            UDP_RETRY_MOST.as_millis()
        );
        set(&mut config, "connect/retry", retry)?;
    }
    if args.multicast_scouting {
        set(&mut config, "scouting/multicast/enabled", "true".into())?;
    } else if args.no_multicast_scouting || !from_file {
        set(&mut config, "scouting/multicast/enabled", "false".into())?;
    }
    if mode == "client" {
        set(&mut config, "connect/timeout_ms", "-1".into())?;
        set(&mut config, "connect/exit_on_failure", "false".into())?;
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn udp_puts_a_best_effort_link_beside_each_reliable_one() {
        let udp = Transport::Udp;
        assert_eq!(
            links_of("tcp/1.2.3.4:7447", Transport::Tcp),
            ["tcp/1.2.3.4:7447"]
        );
        assert_eq!(
            links_of("tcp/1.2.3.4:7447", udp),
            ["tcp/1.2.3.4:7447", "udp/1.2.3.4:7447"]
        );
        assert_eq!(
            links_of("tcp/[::]:7447#iface=eth0", udp),
            ["tcp/[::]:7447#iface=eth0", "udp/[::]:7447"]
        );
        assert_eq!(links_of("tls/h:1", udp), ["quic/h:1?mixed_rel=auto"]);
        assert_eq!(
            links_of("quic/h:1?prio=1-7", udp),
            ["quic/h:1?prio=1-7;mixed_rel=auto"]
        );
        assert_eq!(
            links_of("quic/h:1?mixed_rel=0", udp),
            ["quic/h:1?mixed_rel=0"]
        );
        assert_eq!(
            links_of("unixsock-stream/x.sock", udp),
            ["unixsock-stream/x.sock"]
        );
    }

    #[test]
    fn a_client_opens_both_links_to_its_one_router() {
        let json = connect_json(&["tcp/a:1".to_owned()], Transport::Udp);
        assert_eq!(
            json,
            r#"[{"strategy":"allOf","locators":["tcp/a:1","udp/a:1"]}]"#
        );
        let args = ZenohArgs {
            transport: Transport::Udp,
            ..ZenohArgs::connecting("tcp/127.0.0.1:9")
        };
        let config = zenoh_config(&args, "client").expect("a valid configuration");
        let links = config.get_json("transport/unicast/max_links").unwrap();
        assert_eq!(links, "2");
        assert!(has_best_effort_link(&config));
        let tcp = zenoh_config(&ZenohArgs::connecting("tcp/127.0.0.1:9"), "client").unwrap();
        assert!(!has_best_effort_link(&tcp));
    }

    #[test]
    fn a_router_over_udp_still_accepts_the_reliable_links_alone() {
        let udp = Transport::Udp;
        let json = listen_json(&["tls/h:1".to_owned(), "tcp/h:2".to_owned()], udp);
        assert_eq!(
            json,
            r#"["tls/h:1","quic/h:1?mixed_rel=auto","tcp/h:2","udp/h:2"]"#
        );
    }

    #[test]
    fn only_a_robot_over_udp_has_a_presence_session_and_it_has_no_udp_link() {
        let tcp = ZenohArgs::connecting("tcp/127.0.0.1:9");
        assert!(presence_config(&tcp).unwrap().is_none());
        let udp = ZenohArgs {
            transport: Transport::Udp,
            ..tcp
        };
        let presence = presence_config(&udp).unwrap().expect("a presence session");
        assert!(!has_best_effort_link(&presence));
        let connect = presence.get_json("connect/endpoints").unwrap();
        assert_eq!(connect, r#"["tcp/127.0.0.1:9"]"#);
        assert_eq!(presence.get_json("mode").unwrap(), r#""client""#);
        let peer = ZenohArgs {
            mode: Some("peer".into()),
            ..udp.clone()
        };
        assert!(presence_config(&peer).unwrap().is_none());
        let quic = ZenohArgs {
            connect: vec!["quic/h:1".into()],
            ..udp
        };
        assert!(presence_config(&quic).unwrap().is_none());
        assert_eq!(
            listen_json(&["quic/h:1".to_owned()], Transport::Udp),
            r#"["quic/h:1?mixed_rel=auto"]"#
        );
    }
}
