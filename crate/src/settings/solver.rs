//! Settings of the per-frame optimisation: the solver, the cost function and the solver's
//! tolerances ([`crate::optimise`] solves with them).

use serde::{Deserialize, Serialize};

/// Which solver runs the QP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Semismooth Newton on the `m` dual multipliers ([`fast`](crate::optimise::fast)): exact for this structure.
    Fast,
    /// Clarabel interior point ([`clarabel`](crate::optimise::clarabel)): the reference.
    Clarabel,
}

impl SolverKind {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Fast => "fast",
            SolverKind::Clarabel => "clarabel",
        }
    }
}

/// The criterion minimised per leg and frame: the cost functions compared by Glitsch & Baumann
/// (1997). Serialised in snake case (`"sum_forces"`, ...); default `squared_stresses`, the
/// study's (method.md §8).
///
/// With `f_i = f_max,i q_i` and `f_max,i = σ_max A_i` (method.md §5; `A_i` the PCSA), a stress is
/// `f_i / A_i = σ_max q_i` for every muscle, so the stress criteria weight all muscles alike and
/// the force criteria weight them by `f_max,i`. Each criterion is written in activation units and
/// divided by a positive constant that does not move its minimiser ([`CostFunction::set_cost`]):
///
/// | criterion | cost | in activations (what [`QpProblem`](crate::optimise::QpProblem) carries) | solved by |
/// |---|---|---|---|
/// | `sum_forces` | `Σ f_i` | `Σ c_i q_i`, `c_i = f_max,i / mean(f_max)` | Clarabel (LP) |
/// | `squared_forces` | `Σ f_i²` | `Σ w_i q_i²`, `w_i = f_max,i² / mean(f_max²)` | fast or Clarabel (QP) |
/// | `sum_stresses` | `Σ f_i / A_i` | `Σ q_i` (`c_i = 1`) | Clarabel (LP) |
/// | `squared_stresses` | `Σ (f_i / A_i)²` | `Σ q_i²` (`w_i = 1`) | fast or Clarabel (QP) |
/// | `cubed_stresses` | `Σ (f_i / A_i)³` | `Σ q_i³` (`d_i = 1`) | Clarabel (power cones) |
///
/// Normalisation: the coefficients average 1 over the leg's muscles, so the cost of a typical
/// frame is of the same order under every criterion (about `Σ q_i^p` with activations of 0.01 to
/// 1). That keeps Clarabel's gap tolerances (absolute 1e-12, [`clarabel::TOLERANCE`](crate::optimise::clarabel::TOLERANCE)), polish's
/// sign test (relative to `1 + Σ_k |a_ki λ_k|`) and the meaning of
/// [`SolverSettings::reserve_weight`] (per (N·m)², against muscle weights of order 1) the same
/// for all five; the moment tolerance [`SolverSettings::tolerance_nm`] is in N·m and does not
/// depend on the cost at all.
///
/// The linear criteria (`sum_forces`, `sum_stresses`) are linear programs: their optima are
/// vertices of the feasible set, with at most `m` (5) muscles strictly between their activation
/// bounds per leg, and they need not be unique (for instance two muscles with the same cost per
/// unit moment on every axis, such as identical columns). The answer returned is then Clarabel's:
/// its interior point ends in the relative interior of the optimal face (tied muscles share the
/// load; identical ones equally), then polished by the smallest moment correction. It is
/// deterministic: the same problem gives the same answer bit for bit (Clarabel has no warm start
/// and no randomness, and nothing depends on earlier frames except through the bounds). Near
/// ties, small changes of the data can move the optimum from one vertex to another: a property of
/// linear criteria, not of the solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CostFunction {
    /// `Σ f_i`: a linear program; per unit moment the muscle with the largest moment arm is the
    /// cheapest.
    SumForces,
    /// `Σ f_i²`: diagonal quadratic, `w_i ∝ f_max,i²`.
    SquaredForces,
    /// `Σ f_i / A_i`: a linear program; per unit moment the muscle with the largest moment arm
    /// times PCSA is the cheapest.
    SumStresses,
    /// `Σ (f_i / A_i)²`, the study's criterion (method.md §8): diagonal quadratic with equal
    /// weights. Default.
    #[default]
    SquaredStresses,
    /// `Σ (f_i / A_i)³`, the endurance-based criterion of Crowninshield & Brand 1981: `Σ q_i³`,
    /// a conic program with one power cone per muscle (see [`clarabel`](crate::optimise::clarabel)).
    CubedStresses,
}

impl CostFunction {
    /// All five, in the order of the table above.
    pub const ALL: [CostFunction; 5] = [
        CostFunction::SumForces,
        CostFunction::SquaredForces,
        CostFunction::SumStresses,
        CostFunction::SquaredStresses,
        CostFunction::CubedStresses,
    ];

    /// Snake-case name, as in the settings.
    pub fn name(self) -> &'static str {
        match self {
            CostFunction::SumForces => "sum_forces",
            CostFunction::SquaredForces => "squared_forces",
            CostFunction::SumStresses => "sum_stresses",
            CostFunction::SquaredStresses => "squared_stresses",
            CostFunction::CubedStresses => "cubed_stresses",
        }
    }

    /// Whether the criterion is a positive diagonal quadratic (the fast solvers apply).
    pub fn is_diagonal_qp(self) -> bool {
        matches!(self, CostFunction::SquaredForces | CostFunction::SquaredStresses)
    }
}

/// Solver settings, every one documented; defaults from method.md §8.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// Solver used for every frame. Default `fast`. The fast solvers apply to diagonal quadratic
    /// costs only ([`QpProblem::is_diagonal_qp`](crate::optimise::QpProblem::is_diagonal_qp));
    /// problems with linear or cubic cost terms (the criteria `sum_forces`, `sum_stresses`,
    /// `cubed_stresses`) are solved by Clarabel even when this says `fast`, and
    /// [`LegSolution::solver`](crate::optimise::LegSolution::solver) says so (one exception, a rare
    /// fallback on the reserve rung of the cubic criterion: see
    /// [`LegSolver`](crate::optimise::LegSolver)).
    pub solver: SolverKind,
    /// Quadratic weight on reserve moments in the last step of the ladder, per (N·m)², in the
    /// units of the activation cost (whose coefficients average 1, see [`CostFunction`]): that
    /// step minimises the muscle cost plus `reserve_weight Σ_k r_k²`. Large, so reserves are used
    /// only where muscles cannot balance the moment: on an axis the muscles can balance the
    /// reserve is `λ_k / (2 reserve_weight)` with `λ_k` the cost per N·m of that axis, e.g.
    /// about `b_k / (reserve_weight Σ_i a_ki² / w_i)` for a quadratic cost: micro N·m. Must be
    /// positive. Default `1e4`. Range in the settings: 1 to 1e8 ([`RESERVE_WEIGHT`]: below 1 a
    /// reserve N·m costs less than a fully active muscle and reserves take load the muscles
    /// could carry; above 1e8 the reserve rung's problem is badly scaled for the solvers).
    pub reserve_weight: f64,
    /// Moment balance an answer must meet, N·m: a solver reports [`QpStatus::Optimal`](crate::optimise::QpStatus::Optimal) only if
    /// `max_k |(A q + r - b)_k| <= tolerance_nm` (the fast solver iterates until then). Default
    /// `1e-10`. Range in the settings: 1e-12 to 1e-3 N·m ([`TOLERANCE_NM`]: tighter than 1e-12
    /// is below the round-off of moments of tens of N·m summed over 42 muscles; a looser balance
    /// than a thousandth of a N·m is no longer a balance).
    pub tolerance_nm: f64,
    /// Newton iteration limit of the fast solver; a problem it cannot decide (optimal or proven
    /// infeasible) within it is [`QpStatus::Failed`](crate::optimise::QpStatus::Failed), and the ladder hands it to Clarabel. Warm
    /// started it needs 1-3 on realistic frames, cold 3-8. Default 100. Range in the settings:
    /// 1 to 10000 ([`MAX_ITERATIONS`]).
    pub max_iterations: usize,
}

/// [`SolverSettings::reserve_weight`]'s range in the settings.
pub const RESERVE_WEIGHT: crate::settings::Range = crate::settings::Range::closed(1.0, 1e8, "");
/// [`SolverSettings::tolerance_nm`]'s range in the settings.
pub const TOLERANCE_NM: crate::settings::Range = crate::settings::Range::closed(1e-12, 1e-3, "N·m");
/// [`SolverSettings::max_iterations`]' range in the settings.
pub const MAX_ITERATIONS: (usize, usize) = (1, 10_000);

impl SolverSettings {
    /// Range-check the fields (`path` is this struct's, `settings.solver`). The solvers
    /// themselves take any values (tests drive them to their limits); the settings a run uses
    /// are checked ([`crate::settings::Settings::check`]).
    pub fn check(&self, path: &str) -> Result<(), String> {
        RESERVE_WEIGHT.check(&format!("{path}.reserve_weight"), self.reserve_weight)?;
        TOLERANCE_NM.check(&format!("{path}.tolerance_nm"), self.tolerance_nm)?;
        crate::settings::check_count(&format!("{path}.max_iterations"), self.max_iterations, MAX_ITERATIONS.0, MAX_ITERATIONS.1)
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings { solver: SolverKind::Fast, reserve_weight: 1e4, tolerance_nm: 1e-10, max_iterations: 100 }
    }
}
