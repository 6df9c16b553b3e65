//! Builds the bundled UMAT fixtures (C sources under `fixtures/umat/`) into shared objects
//! under OUT_DIR, so that a bundled case can name one as `library = "@j2_fixture"` on a
//! fresh machine. The path of each is baked into the binary (`VOIDLAB_UMAT_<NAME>`).

use std::path::PathBuf;
use std::process::Command;

/// (case name without `@`, C source, environment variable that receives the path).
const FIXTURES: [(&str, &str, &str); 1] = [(
    "j2_fixture",
    "fixtures/umat/j2_umat.c",
    "VOIDLAB_UMAT_J2_FIXTURE",
)];

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    for (name, source, var) in FIXTURES {
        println!("cargo:rerun-if-changed={source}");
        let object = out.join(format!("libvoidlab_{name}.so"));
        let compiler = cc::Build::new()
            .opt_level(2)
            .cargo_metadata(false)
            .get_compiler();
        let mut cmd: Command = compiler.to_command();
        cmd.args(["-shared", "-fPIC", "-O2", "-o"])
            .arg(&object)
            .arg(source)
            .arg("-lm");
        let status = cmd
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C compiler for {source}: {e}"));
        assert!(status.success(), "compiling {source} failed ({status})");
        println!("cargo:rustc-env={var}={}", object.display());
    }
}
