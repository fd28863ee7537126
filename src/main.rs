//! The `coopnav` binary: a thin shell over the library (see `coopnav --help`).

fn main() {
    std::process::exit(coopnav::cli::main());
}
