//! The localization analysis against closed forms and its own cost.
//!
//! Each module opens with its goal and its reference.

#[path = "../common/mod.rs"]
mod common;
mod cost;
mod gtn;
mod gtn_kernel;
mod j2;
mod plane;
mod rudnicki_rice;
