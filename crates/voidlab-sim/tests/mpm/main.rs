//! The flyer-plate MPM against exact elastic waves and the Gurson scene.
//!
//! Each module opens with its goal and its reference.

mod elastic;
mod gurson;
