//! `handctl`: the command line of [`handctl_host_sim::cli`].

fn main() -> std::process::ExitCode {
    handctl_host_sim::cli::main()
}
