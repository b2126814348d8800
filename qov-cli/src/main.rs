//! The `qov` command line: list, show, ss and check models (see `qov --help`).
#![forbid(unsafe_code)]

mod cli;

/// mimalloc as the allocator: a sweep builds and drops many small per-run objects on every core,
/// and glibc's malloc spent about a tenth of a two-thread sweep in its arenas and page faults.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::main()
}
