//! 1D material point method for flyer-plate impact (theory E).
