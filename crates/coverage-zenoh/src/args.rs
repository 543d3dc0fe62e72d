use std::path::PathBuf;

/// The flags of Zenoh's own examples, shared by `sim-world` and `robot-node`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ZenohArgs {
    /// A Zenoh configuration file (JSON5). Default: the file named by
    /// `ZENOH_CONFIG`, else Zenoh's defaults.
    #[arg(long = "config", value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// `peer`, `client` or `router` (default: router for sim-world, client
    /// for robot-node).
    #[arg(long, value_parser = ["peer", "client", "router"])]
    pub mode: Option<String>,
    /// Endpoints to connect to, e.g. `tcp/127.0.0.1:7447` (repeatable).
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoints to listen on, e.g. `tcp/0.0.0.0:7447` (repeatable).
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Disable multicast scouting (use explicit endpoints; needed in Docker).
    #[arg(long)]
    pub no_multicast_scouting: bool,
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

impl ZenohArgs {
    /// The session configuration, with `default_mode` unless `--mode` says
    /// otherwise. A client keeps trying to reach its router instead of
    /// failing when the router is not up yet.
    ///
    /// # Errors
    /// A message naming the file or flag that Zenoh rejected.
    pub fn to_config(&self, default_mode: &str) -> Result<zenoh::Config, String> {
        let mut config = if let Some(path) = &self.config {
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
        let mode = self.mode.clone().unwrap_or_else(|| default_mode.to_owned());
        if self.mode.is_some() || self.config.is_none() {
            set(&mut config, "mode", format!("{mode:?}"))?;
        }
        if !self.connect.is_empty() {
            set(&mut config, "connect/endpoints", json_list(&self.connect))?;
        }
        if !self.listen.is_empty() {
            set(&mut config, "listen/endpoints", json_list(&self.listen))?;
        }
        if self.no_multicast_scouting {
            set(&mut config, "scouting/multicast/enabled", "false".into())?;
        }
        if mode == "client" {
            set(&mut config, "connect/timeout_ms", "-1".into())?;
            set(&mut config, "connect/exit_on_failure", "false".into())?;
        }
        Ok(config)
    }
}
