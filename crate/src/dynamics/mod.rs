//! Joint kinetics: the loads the static optimisation balances (method.md §2, §10).
//!
//! Either the lab exported them (read by the input stage) or they are computed here from force
//! plates by bottom-up Newton–Euler inverse dynamics ([`newton_euler`]) after zero-lag
//! Butterworth filtering ([`filter`]), with segment inertial parameters from a table
//! ([`inertia`]) and plate processing and foot assignment ([`plates`]).
//!
//! The flow when plates are given: [`plates::process_plates`] (plate samples -> a
//! [`FootReaction`](crate::kinetics::FootReaction) per foot and motion frame, with warnings) -> [`plates::PlateOutput::ground`]
//! -> [`newton_euler::inverse_dynamics`] (with per-leg [`inertia::segment_inertia`] results)
//! -> [`JointKinetics`](crate::kinetics::JointKinetics).
//!
//! Frame: the canonical lab frame of the pipeline (X forward, Y up, Z to the right, gravity
//! `(0, −9.81, 0)` m/s²). Units: N, N·m, m, s.

pub mod filter;
pub mod inertia;
pub mod newton_euler;
pub mod plates;
