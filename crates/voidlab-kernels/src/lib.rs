//! # voidlab-kernels
//!
//! The constitutive kernels of voidlab and the solvers they share. Every kernel is a pure
//! function of (parameters, state, increment) that returns the new state, the stress, the
//! tangents asked for and the dissipation, or a typed error; nothing here reads files, prints,
//! plots or keeps global state. The crate depends on `nalgebra` and `libm` only, so the
//! compiler keeps it that way.
//!
//! - [`tensor`], [`elasticity`]: Mandel notation on nalgebra, isotropic elasticity;
//! - [`material`]: the behaviour interface every model implements; [`elastic`]: linear
//!   elasticity;
//! - [`gtn`]: Gurson–Tvergaard–Needleman porous plasticity (docs/theory.md §A, §B);
//! - [`bifurcation`]: loss of material stability through the acoustic tensor (§C);
//! - [`decohesion`]: the dissipation-based decohesion law (§D);
//! - [`solvers`]: the safeguarded Newton, Illinois and golden-section methods every model
//!   uses; [`elementary`]: accurate elementary functions;
//! - [`error`]: the typed errors.

pub mod bifurcation;
pub mod decohesion;
pub mod elastic;
pub mod elasticity;
pub mod elementary;
pub mod error;
pub mod gtn;
pub mod material;
pub mod solvers;
pub mod tensor;
