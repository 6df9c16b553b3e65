//! Foreign constitutive models behind the Abaqus/Standard UMAT interface (`model = "umat"`).
//!
//! [`abi`] fixes the calling convention and the conversions at the boundary (engineering
//! shear, component order, column-major DDSDDE), [`library`] finds the entry point (a shared
//! object relative to the case file, or a bundled `@name`), and [`behaviour`] makes the
//! UMAT a [`voidlab_kernels::material::Behaviour`], so every driver and check treats it as
//! it treats the native models.

pub mod abi;
pub mod behaviour;
pub mod library;

pub use abi::UmatFn;
pub use behaviour::{Umat, UmatState};
pub use library::{bundled, load, Bundled, BundledUmat, LoadedUmat, BUNDLED};
