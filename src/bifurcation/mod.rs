//! Localization analysis: acoustic tensor, global minimum of det A(n) over normals (theory C).
