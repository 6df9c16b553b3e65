//! voidlab's verified GTN kernel behind the Abaqus UMAT and VUMAT interfaces.
//!
//! The shared library this crate builds (`libvoidlab_umat.so`) exports
//!
//! * [`umat_`] and [`UMAT`]: the Abaqus/Standard UMAT (also CalculiX, Code_Aster, MOOSE);
//! * [`vumat_`] and [`VUMAT`]: the Abaqus/Explicit VUMAT.
//!
//! Both integrate the kernel's Gurson–Tvergaard–Needleman update (theory A.5, with the
//! consistent tangent A.6 for the UMAT), with no second implementation:
//!
//! ```text
//! Φ = (q/σ_y)² + 2 q1 f* cosh(3 q2 σ_m/(2 σ_y)) − 1 − q3 f*² ≤ 0,   σ_y = σ0 + H ε_M
//! dε_p = Δλ ∂Φ/∂σ,   (1 − f) σ_y dε_M = σ:dε_p,   1 − f = (1 − f_n) e^{−Δε_v} − ΔF_N(ε_M)
//! ```
//!
//! * [`props`]: the 13 PROPS and their mapping onto the kernel's parameters;
//! * [`point`]: STATEV, the status of a point and one increment through the kernel;
//! * [`components`]: the component orders and the engineering-shear conversion;
//! * [`model`]: the concrete kernel instantiation of a parameter set;
//! * [`umat`], [`vumat`]: the C entry points;
//! * [`input`]: bad input and its one-time report.
//!
//! The tables of PROPS and STATEV are in the crate's README and in the guide
//! `docs/guides/fe-codes.md`.

pub mod components;
pub mod input;
pub mod model;
pub mod point;
pub mod props;
pub mod umat;
pub mod vumat;

pub use umat::{umat_, UmatFn, UMAT};
pub use vumat::{vumat_, VumatFn, VUMAT};
