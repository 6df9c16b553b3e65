//! Case files (TOML): schema and validation.
