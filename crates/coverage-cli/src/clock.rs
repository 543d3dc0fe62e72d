//! The two clocks a run can keep.

/// How the world keeps time: `--clock lockstep|realtime`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Clock {
    /// Tick k+1 starts once every live robot answered tick k: deterministic.
    #[default]
    Lockstep,
    /// A fixed-rate wall-clock loop at dt.
    Realtime,
}

impl Clock {
    /// The flag's value (`lockstep`, `realtime`), as `metrics.json`'s
    /// `mode` names it.
    pub fn name(self) -> &'static str {
        match self {
            Clock::Lockstep => "lockstep",
            Clock::Realtime => "realtime",
        }
    }
}

impl std::fmt::Display for Clock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
