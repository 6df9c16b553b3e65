//! voidlab's verified GTN kernel behind the Abaqus UMAT and VUMAT interfaces.
//!
//! The shared library this crate builds (`libvoidlab_umat.so`) is what finite-element codes
//! call; it depends on the kernels only.
