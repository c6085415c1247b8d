//! The ladder's two in-house solvers, each in its own file: [`FastSolver`] (`dual.rs`), exact
//! semismooth Newton on the `m` dual multipliers of the per-leg QP, and [`ReserveSolver`]
//! (`reserve.rs`), primal projected Newton for the ladder's reserve problem; and the small dense
//! algebra both use (`dense.rs`: a dot product and an `m × m` Cholesky). Clarabel, the reference
//! they are checked against, shares none of it (its polishing factorises with nalgebra).

mod dense;
mod dual;
mod reserve;

pub use dual::{CERTIFICATE_MARGIN, FastSolver, PIVOT_THRESHOLD, REGULARISATION};
pub use reserve::{RESERVE_CURVATURE_FLOOR, RESERVE_KKT_FLOOR, RESERVE_KKT_TOLERANCE, ReserveSolver};

/// Sufficient increase (Armijo) constant of both solvers' line searches.
const ARMIJO: f64 = 1e-4;
