//! # KneeLoad
//!
//! Paediatric inverse-dynamics-based static optimisation (IDBSO) of the lower limbs: from a gait
//! lab's text exports to 84 muscle forces and the hip, knee and ankle joint contact forces of a
//! child, per frame, in multiples of body weight. The method is the one specified in the
//! project's model document (README, "The model"); every default is a named, documented
//! setting ([`settings::Settings`]).
//!
//! The layers, lowest first; data flow one way, upwards, and a module uses only the layers
//! below it (the order of the declarations below, held by tests/layering.rs):
//! - plain data: [`error`], [`geom`], [`anatomy`], [`kinetics`] (joint loads, ground
//!   reactions), then [`io`] (file formats) and [`settings`] (every setting of every stage);
//! - the stages: [`model`] (database, frames, scaling, paths, wrap, patella) -> [`input`]
//!   (description, name mapping, units, lab axes, checks) -> [`subject`] (segment tracking) ->
//!   [`dynamics`] (filters, inertia, plates, Newton–Euler) -> [`optimise`] (per-frame QP) ->
//!   [`loads`] (joint and patellofemoral contact forces);
//! - [`pipeline`], which runs the stages in order: [`pipeline::run`] is the one entry point the
//!   CLI, the bench and the web worker call;
//! - on its results: [`analysis`] (peaks, repetitions, gait cycles, sEMG, sensitivity,
//!   what-ifs), then the outputs [`report`] (CSV, summary), [`plots`] and [`figures`], and
//!   [`demo`] (the built-in child);
//! - the shells: natively `files`, `output`, `batch` and `bench` (the CLI in crate/src/bin is
//!   above them all), in the browser `wasm`.
//!
//! The converter that regenerates the default database from OpenSim gait2392 is a separate tool
//! of the workspace (crate/convert, `kneeload-convert`), built on this library's database types.

#![warn(missing_docs)]

// The modules in layer order, lowest first: each may use only those declared before it
// (tests/layering.rs fails on any other use). Plain data (errors, geometry, anatomy, loads,
// settings) at the bottom, then the pipeline's stages in the order data flow through them, then
// the analyses and outputs, then the native shells and the wasm bindings.
pub mod error;
pub mod geom;
pub mod anatomy;
pub mod kinetics;
pub mod io;
pub mod settings;
pub mod model;
pub mod input;
pub mod subject;
pub mod dynamics;
pub mod optimise;
pub mod loads;
pub mod pipeline;
pub mod analysis;
pub mod report;
pub mod plots;
pub mod figures;
pub mod demo;

#[cfg(not(target_arch = "wasm32"))]
pub mod files;
#[cfg(not(target_arch = "wasm32"))]
pub mod output;
#[cfg(not(target_arch = "wasm32"))]
pub mod batch;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::{Error, InputError, Result};
