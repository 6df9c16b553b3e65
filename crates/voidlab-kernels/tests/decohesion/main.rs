//! The decohesion law: fracture energies, paths after onset, the GTN switch, the cubic law.
//!
//! Each module opens with its goal and its reference.

#[path = "../common/mod.rs"]
mod common;
mod energy;
mod gtn;
mod path;
mod tvergaard;
