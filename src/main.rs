//! `swarm`: the user's front door. Parses the command line and hands over.

fn main() {
    // First, while this is the only thread: it may set an environment variable.
    coverage_zenoh::default_zenoh_threads();
    std::process::exit(swarm::main_with_args(std::env::args_os()));
}
