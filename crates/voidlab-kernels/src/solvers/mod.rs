//! The solvers the kernels share: one implementation of each method, used by every model.
//!
//! - [`newton()`]: safeguarded Newton iteration for small fixed-size systems (backtracking line
//!   search, bounds, stall detection, typed failure; Dennis & Schnabel 1983), with
//!   [`bracketed_newton()`], its scalar form safeguarded by a sign-change bracket;
//! - [`illinois()`], [`illinois_keeping`]: bracketed scalar roots by Illinois regula falsi
//!   (Dowell & Jarratt 1971), the second keeping the caller's state of the samples;
//! - [`golden_section()`]: the minimum of a unimodal function on an interval (Kiefer 1953).
//!
//! Models use them in the GTN return map (the 2×2 and 3×3 Newton iterations, the bracket on
//! the plastic multiplier, the secant fallback on ε_M and the lowest point of its softening
//! parabola), in the decohesion return map and onset location, in the associated snap-back
//! limit, and in the point driver's onset location.

mod bracketed_newton;
mod golden_section;
mod illinois;
mod newton;

pub use bracketed_newton::{bracketed_newton, ScalarRoot};
pub use golden_section::{golden_section, Section, INVERSE_GOLDEN_RATIO};
pub use illinois::{illinois, illinois_keeping, Bracket, Sample, Search};
pub use newton::{
    newton, NewtonFailure, NewtonRoot, NewtonSettings, NewtonStall, NewtonSystem, SmoothSystem,
    TrialPoint,
};
