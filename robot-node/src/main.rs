//! `robot-node`: one robot. Parses the command line and hands over.

fn main() {
    std::process::exit(robot_node::main_with_args(std::env::args_os()));
}
