//! Dissipation-based decohesion (traction–separation) inside a material point (theory D).
