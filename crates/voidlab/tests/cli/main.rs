//! The command line: bad input, verdicts and run endings, cost studies.
//!
//! Each module opens with its goal and its reference.

mod bad_input;
#[path = "../common/mod.rs"]
mod common;
mod cost;
mod html;
mod verdicts;
