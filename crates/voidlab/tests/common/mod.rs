//! Helpers shared by the CLI and case test binaries: scratch folders and the binary itself.
//!
//! Each binary includes this module with `mod common;` in its `main.rs`.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// An empty folder for one test, `<tmp>/voidlab-<group>-<pid>-<name>` (emptied if it exists).
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voidlab-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the `voidlab` binary with `args` and waits for it.
pub fn voidlab<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .args(args)
        .output()
        .unwrap()
}
