//! The `pontoon` executable: the command line of `src/cli/`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
