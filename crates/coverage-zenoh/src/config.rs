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
/// # Errors
/// A message naming the file or flag that Zenoh rejected.
pub fn zenoh_config(args: &ZenohArgs, default_mode: &str) -> Result<zenoh::Config, String> {
    let mut config = if let Some(path) = &args.config {
        zenoh::Config::from_file(path).map_err(|e| format!("{}: {e}", path.display()))?
    } else if std::env::var_os("ZENOH_CONFIG").is_some() {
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
    if !args.connect.is_empty() {
        set(&mut config, "connect/endpoints", json_list(&args.connect))?;
    }
    if !args.listen.is_empty() {
        set(&mut config, "listen/endpoints", json_list(&args.listen))?;
    }
    if args.no_multicast_scouting {
        set(&mut config, "scouting/multicast/enabled", "false".into())?;
    }
    if mode == "client" {
        set(&mut config, "connect/timeout_ms", "-1".into())?;
        set(&mut config, "connect/exit_on_failure", "false".into())?;
    }
    Ok(config)
}
