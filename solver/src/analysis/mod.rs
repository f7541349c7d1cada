//! Analyses on an assembled system.

pub mod campbell;
pub mod critical;
pub mod harmonic;
pub mod modes;
pub mod nonlinear;
pub mod response;
pub mod statics;
pub mod summary;
pub mod transient;

pub use campbell::{
    Campbell, CampbellError, CampbellOptions, Curve, CurvePoint, Event, EventKind, Nc2oStep, Onset,
    OrderCrossing, SweepControl, campbell, instability_onsets, nc2o_matrix, order_crossings,
    unstable_from_start, unstable_ranges,
};
pub use critical::{
    AUTO_SPARSE_DOFS, BearingCurve, CriticalOptions, CriticalSpeed, MAX_ORDER, UcsMap, UcsShaft,
    critical_speeds, critical_speeds_with, shaft_orders, ucs_map,
};
pub use modes::{
    EnergyShares, Method, Mode, ModeOptions, Modes, Orbit, SolveError, SparseCache, Whirl, modes,
    modes_cached,
};
pub use statics::{BearingReaction, StaticResult, static_gravity};
pub use summary::{RotorSummary, rotor_summaries};
