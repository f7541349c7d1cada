//! Analyses on an assembled system.

pub mod modes;
pub mod statics;
pub mod summary;

pub use modes::{EnergyShares, Mode, ModeOptions, Modes, Orbit, SolveError, Whirl, modes};
pub use statics::{BearingReaction, StaticResult, static_gravity};
pub use summary::{RotorSummary, rotor_summaries};
