//! # KneeLoad
//!
//! Paediatric inverse-dynamics-based static optimisation (IDBSO) of the lower limbs: from a gait
//! lab's text exports to 84 muscle forces and the hip, knee and ankle joint contact forces of a
//! child, per frame, in multiples of body weight. The method is the one specified in the
//! project's model document (README, "The model"); every default is a named, documented
//! setting ([`settings::Settings`]).
//!
//! The pipeline, data flowing one way:
//! [`io`] (file formats) -> [`input`] (description, name mapping, units, lab axes) ->
//! [`subject`] (segment tracking) and [`model`] (database, frames, scaling, paths, wrap, patella) ->
//! [`dynamics`] (joint kinetics, inverse dynamics) -> [`optimise`] (per-frame QP) ->
//! [`loads`] (joint and patellofemoral contact forces) -> [`report`] (CSV, summary). [`pipeline::run`] is the one
//! entry point the CLI, the bench and the web worker call.

#![warn(missing_docs)]

pub mod analysis;
pub mod anatomy;
pub mod demo;
pub mod dynamics;
pub mod error;
pub mod figures;
pub mod geom;
pub mod input;
pub mod io;
pub mod loads;
pub mod model;
pub mod optimise;
pub mod pipeline;
pub mod plots;
pub mod report;
pub mod settings;
pub mod subject;

#[cfg(not(target_arch = "wasm32"))]
pub mod batch;
#[cfg(not(target_arch = "wasm32"))]
pub mod bench;
#[cfg(not(target_arch = "wasm32"))]
pub mod convert;
#[cfg(not(target_arch = "wasm32"))]
pub mod files;
#[cfg(not(target_arch = "wasm32"))]
pub mod output;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::{Error, InputError, Result};
