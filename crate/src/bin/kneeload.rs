//! The `kneeload` program: the command line of [`cli`] (crate/src/bin/cli.rs), native only. On
//! wasm32 it is an empty program, so that building every target for wasm32 (as `wasm-pack test`
//! does) compiles.

#[cfg(not(target_arch = "wasm32"))]
#[path = "cli.rs"]
mod cli;

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {}
