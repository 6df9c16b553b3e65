//! Outputs: CSV, JSON and plots.
