//! Where a case's UMAT comes from: a shared object on disk, or a bundled `@name`.
//!
//! `library = "path/to/libumat.so"` is a path relative to the case file, opened with
//! `dlopen` (libloading) and searched for `symbol`. `library = "@name"` names a UMAT that
//! ships with voidlab, looked up in [`BUNDLED`]: a fixture compiled by the crate's build
//! script (its path baked into the binary), or a function linked into it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::abi::UmatFn;

/// How a bundled UMAT is reached.
#[derive(Debug, Clone, Copy)]
pub enum Bundled {
    /// A shared object built with voidlab (its absolute path); `symbol` is looked up in it.
    SharedObject(&'static str),
    /// A function linked into voidlab; `symbol` is not used.
    Function(UmatFn),
}

/// One bundled UMAT: its name after `@`, where it is, and what it expects of a case (so
/// that a wrong `state` or `properties` length is bad input naming the key).
#[derive(Debug, Clone, Copy)]
pub struct BundledUmat {
    /// The name a case gives after `@`.
    pub name: &'static str,
    /// How it is reached.
    pub source: Bundled,
    /// The `NSTATV` it needs for an `NTENS`, if fixed.
    pub state_length: Option<fn(usize) -> usize>,
    /// The smallest and largest `NPROPS` it accepts, if fixed.
    pub properties: Option<(usize, usize)>,
    /// What `properties` holds, for messages.
    pub properties_doc: &'static str,
}

/// The bundled UMATs.
///
/// - `j2_fixture`: J2 plasticity with linear isotropic hardening, radial return and the
///   consistent tangent, in C (`crates/voidlab/fixtures/umat/j2_umat.c`), compiled by
///   `crates/voidlab/build.rs`;
/// - `voidlab_umat`: voidlab's own GTN kernel behind the UMAT interface of
///   `crates/voidlab-umat` (`libvoidlab_umat.so`), called through the same `extern "C"`
///   entry point `umat_` a finite-element code calls (PROPS and STATEV in
///   docs/guides/fe-codes.md).
pub const BUNDLED: &[BundledUmat] = &[
    BundledUmat {
        name: "j2_fixture",
        source: Bundled::SharedObject(env!("VOIDLAB_UMAT_J2_FIXTURE")),
        state_length: Some(j2_fixture_state_length),
        properties: Some((4, 6)),
        properties_doc:
            "[E, nu, sigma0, H, tangent (0 consistent, 1 elastic), largest |DSTRAN_i| (0: none)]",
    },
    BundledUmat {
        name: "voidlab_umat",
        source: Bundled::Function(voidlab_umat::umat_),
        state_length: Some(voidlab_umat_state_length),
        properties: Some((13, 13)),
        properties_doc: "[E, nu, sigma0, H, q1, q2, q3, f0, f_c, f_F, f_N, eps_N, s_N]",
    },
];

/// voidlab's GTN UMAT: porosity, matrix plastic strain, the plastic strain (6), status.
fn voidlab_umat_state_length(_ntens: usize) -> usize {
    9
}

/// The J2 fixture's `STATEV`: p, then the plastic strain (NTENS components).
fn j2_fixture_state_length(ntens: usize) -> usize {
    1 + ntens
}

/// The bundled UMAT a `library` value names, if it is `@name`.
pub fn bundled(library: &str) -> Option<&'static BundledUmat> {
    let name = library.strip_prefix('@')?;
    BUNDLED.iter().find(|b| b.name == name)
}

/// A loaded UMAT: the entry point and the library that holds it (kept open while any copy
/// of the behaviour lives).
#[derive(Clone)]
pub struct LoadedUmat {
    /// The entry point.
    pub function: UmatFn,
    /// Where it came from, for messages and `summary.json`.
    pub origin: String,
    _library: Option<Arc<libloading::Library>>,
}

impl std::fmt::Debug for LoadedUmat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedUmat")
            .field("origin", &self.origin)
            .finish()
    }
}

/// Why a UMAT could not be loaded: the key at fault and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadError {
    /// `library` or `symbol`.
    pub key: &'static str,
    /// The problem.
    pub message: String,
}

/// Resolves `library` (relative to the folder `base` of the case file, or `@name`) and
/// looks up `symbol` in it.
pub fn load(library: &str, symbol: &str, base: &Path) -> Result<LoadedUmat, LoadError> {
    if library.starts_with('@') {
        let Some(bundled) = bundled(library) else {
            let names: Vec<String> = BUNDLED.iter().map(|b| format!("\"@{}\"", b.name)).collect();
            return Err(LoadError {
                key: "library",
                message: format!(
                    "\"{library}\" is not a bundled UMAT; bundled ones are {} (any other value is a path relative to the case file)",
                    names.join(", ")
                ),
            });
        };
        return match &bundled.source {
            Bundled::Function(f) => Ok(LoadedUmat {
                function: *f,
                origin: library.to_string(),
                _library: None,
            }),
            Bundled::SharedObject(path) => open(Path::new(path), symbol, library),
        };
    }
    let path: PathBuf = base.join(library);
    if !path.is_file() {
        return Err(LoadError {
            key: "library",
            message: format!(
                "\"{library}\" does not exist (looked for {}; a path is relative to the case file)",
                path.display()
            ),
        });
    }
    open(&path, symbol, library)
}

fn open(path: &Path, symbol: &str, library: &str) -> Result<LoadedUmat, LoadError> {
    // SAFETY: loading a shared object runs its initialisers; the user names the library to
    // verify, as a finite-element code's user does when it links a UMAT.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| LoadError {
        key: "library",
        message: format!("\"{library}\" cannot be loaded as a shared object: {e}"),
    })?;
    // SAFETY: the symbol is taken to be a UMAT (the case says so); its type is the Abaqus
    // signature. The pointer stays valid while `lib` is open, which LoadedUmat guarantees.
    let function: UmatFn = unsafe {
        *lib.get::<UmatFn>(symbol.as_bytes())
            .map_err(|e| LoadError {
                key: "symbol",
                message: format!(
                    "\"{symbol}\" is not defined in \"{library}\" ({e}); gfortran names SUBROUTINE UMAT \"umat_\", C code uses its own name"
                ),
            })?
    };
    Ok(LoadedUmat {
        function,
        origin: library.to_string(),
        _library: Some(Arc::new(lib)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_works() {
        let u = load("@j2_fixture", "umat_", Path::new(".")).unwrap();
        assert_eq!(u.origin, "@j2_fixture");
    }

    #[test]
    fn load_handles_errors() {
        let here = Path::new(".");
        assert_eq!(load("@nope", "umat_", here).unwrap_err().key, "library");
        assert_eq!(
            load("no/such/lib.so", "umat_", here).unwrap_err().key,
            "library"
        );
        let e = load("@j2_fixture", "no_such_symbol", here).unwrap_err();
        assert_eq!(e.key, "symbol");
        assert!(e.message.contains("no_such_symbol"));
    }
}
