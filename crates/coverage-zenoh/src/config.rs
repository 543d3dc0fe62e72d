//! Zenoh's flags ([`coverage_cli::ZenohArgs`]) turned into a session's
//! configuration.

use coverage_cli::ZenohArgs;

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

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
        set(&mut config, "connect/endpoints", json_list(&endpoints))?;
    }
    let listen = match (args.listen.is_empty(), from_file, mode.as_str()) {
        (false, _, _) => Some(args.listen.clone()),
        (true, false, "router") => Some(loopback(coverage_cli::LOOPBACK_ROUTER)),
        (true, false, "peer") => Some(loopback("tcp/127.0.0.1:0")),
        _ => None,
    };
    if let Some(endpoints) = listen {
        set(&mut config, "listen/endpoints", json_list(&endpoints))?;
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
