//! `springsph`: see `springsph --help` and the `springsph` library crate.

fn main() -> std::process::ExitCode {
    springsph::main()
}
