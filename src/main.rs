//! The `rrtrace` binary: see `rrtrace --help`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main_exit_code()
}
