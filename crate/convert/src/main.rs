//! `kneeload-convert`: regenerates KneeLoad's default database from OpenSim gait2392.
//!
//! ```text
//! kneeload-convert gait2392 <DIR> --out <FILE> [--force]
//! ```
//! For the repository's own file: `cargo run -p kneeload-convert -- gait2392
//! ../shared/data/gait2392 --out crate/data/gait2392-kneeload.json --force` (tests/gait2392.rs
//! fails when the committed file is not what this writes).

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "kneeload-convert", version, about = "Regenerate KneeLoad's default musculoskeletal database from its sources")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Derive the database from OpenSim gait2392 (a folder holding the .osim model, its marker
    /// set, Geometry/*.vtp and PROVENANCE.md, such as ../shared/data/gait2392).
    Gait2392 {
        /// The gait2392 folder.
        dir: PathBuf,
        /// The database file to write (written whole or not at all).
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing file.
        #[arg(long)]
        force: bool,
    },
}

fn main() -> ExitCode {
    let Cli { cmd: Cmd::Gait2392 { dir, out, force } } = Cli::parse();
    match kneeload_convert::write_default(&dir, &out, force) {
        Ok(()) => {
            println!("wrote {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
