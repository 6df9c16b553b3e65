//! Gurson–Tvergaard–Needleman porous plasticity (theory A.2–A.7).
