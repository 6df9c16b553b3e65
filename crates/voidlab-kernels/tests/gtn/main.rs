//! The GTN kernel against closed forms, MFront's references, finite differences and random properties.
//!
//! Each module opens with its goal and its reference.

mod closed_form;
#[path = "../common/mod.rs"]
mod common;
mod hard_cases;
mod mfront;
mod properties;
mod stress_nucleation;
mod tangent;
