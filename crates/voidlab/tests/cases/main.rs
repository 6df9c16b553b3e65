//! The bundled cases end to end, and the studies built on them.
//!
//! Each module opens with its goal and its reference.

mod bifurcation_driver;
mod bundled;
mod mpm_cases;
mod mpm_decohesion;
mod schema;
