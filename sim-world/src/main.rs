//! `sim-world`: the world. Parses the command line and hands over.

fn main() {
    std::process::exit(sim_world::main_with_args(std::env::args_os()));
}
