//! Compiled UMATs driven through voidlab (`model = "umat"`): the bundled C fixture against
//! closed forms, the tangent check, the gfortran ABI, bad input and PNEWDT step cuts.
//!
//! Each module opens with its goal and its reference.

mod abi;
mod bad_input;
mod closed_forms;
mod common;
mod exported;
mod tangent_check;
