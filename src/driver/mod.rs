//! Single-point driver: piecewise-linear paths, mixed strain/stress control, energy ledger.
