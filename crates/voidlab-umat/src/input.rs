//! Input errors at the interface boundary and the one-message-per-problem report to stderr.
//!
//! A finite-element code calls a UMAT once per integration point and iteration, so a bad
//! PROPS card would otherwise print the same message millions of times: each distinct
//! message is printed once per process.

use std::collections::HashSet;
use std::fmt;
use std::sync::Mutex;

/// Something the host passed that the interface cannot work with: a PROPS value outside
/// its range, too few state variables, an unsupported tensor layout, a bad state variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Messages already printed by [`report_once`].
static REPORTED: Mutex<Option<HashSet<String>>> = Mutex::new(None);

/// Prints `message` to stderr, prefixed with the library name, unless it was printed before
/// in this process. Returns true if it printed.
pub fn report_once(message: &str) -> bool {
    let mut guard = match REPORTED.lock() {
        Ok(g) => g,
        Err(poisoned) => poisoned.into_inner(),
    };
    let seen = guard.get_or_insert_with(HashSet::new);
    if seen.insert(message.to_string()) {
        eprintln!("voidlab-umat: {message}");
        true
    } else {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_once_works() {
        assert!(report_once("a test message"));
        assert!(!report_once("a test message"));
        assert!(report_once("another test message"));
    }
}
