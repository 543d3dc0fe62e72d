//! `swarm`: the user's front door. Parses the command line and hands over.

fn main() {
    std::process::exit(swarm::main_with_args(std::env::args_os()));
}
