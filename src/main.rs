//! The `voidlab` command line: `run`, `verify`, `cost`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use voidlab::app::{self, EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_PASS};

/// Verification of ductile-failure constitutive models: GTN porous plasticity, acoustic-tensor
/// localization, decohesion, and a 1D flyer-plate MPM.
#[derive(Parser)]
#[command(name = "voidlab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one case and write its results (exit 0: checks pass, 1: a check fails, 2: bad input or failed run).
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default `out/<case file stem>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run every case under `cases/` (or DIR) and print one row per check (exit 0 only if all pass).
    Verify {
        /// Folder of case files (default `cases`).
        dir: Option<PathBuf>,
        /// Where the results go (default `out/`).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write a JUnit XML report of the checks to this file.
        #[arg(long)]
        junit: Option<PathBuf>,
    },
    /// Work–precision study: rerun a case on a ladder of step counts (point) or cell sizes (mpm);
    /// writes cost.csv, cost.json and cost.png/svg (exit 0 on success, 2 for bad input).
    Cost {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default `out/<case file stem>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run { case, out } => match app::run_case(&case, out.as_deref()) {
            Ok(o) => {
                let dir = out.unwrap_or_else(|| app::default_out_dir(&case));
                for c in &o.checks {
                    println!(
                        "{:<4}  {}  (value {:.6e}, reference {:.6e}, error {:.3e} <= {:.1e})",
                        if c.pass { "PASS" } else { "FAIL" },
                        c.name,
                        c.value,
                        c.reference,
                        c.error,
                        c.tolerance
                    );
                }
                println!("results in {}", dir.display());
                o.exit_code()
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_BAD_INPUT
            }
        },
        Command::Verify { dir, out, junit } => {
            let dir = dir.unwrap_or_else(|| PathBuf::from("cases"));
            match app::verify::verify(&dir, &out) {
                Ok(rows) => {
                    print!("{}", app::verify::format_table(&rows));
                    if let Some(path) = &junit {
                        if let Err(e) = voidlab::report::atomic_write(
                            path,
                            app::verify::junit_xml(&rows).as_bytes(),
                        ) {
                            eprintln!("error: {e}");
                            return ExitCode::from(EXIT_BAD_INPUT as u8);
                        }
                    }
                    if !rows.is_empty() && rows.iter().all(|r| r.outcome.pass) {
                        EXIT_PASS
                    } else {
                        EXIT_CHECK_FAILED
                    }
                }
                Err(e) => {
                    eprintln!("error: cannot read {}: {e}", dir.display());
                    EXIT_BAD_INPUT
                }
            }
        }
        Command::Cost { case, out } => {
            let dir = out.unwrap_or_else(|| app::default_out_dir(&case));
            match app::cost::run(&case, &dir) {
                Ok((study, code)) => {
                    println!(
                        "{:>14}  {:>14}  {:>12}",
                        study.resolution_name, "wall_seconds", "error"
                    );
                    for r in &study.rungs {
                        println!(
                            "{:>14.6e}  {:>14.6e}  {:>12.4e}",
                            r.resolution, r.wall_seconds, r.error
                        );
                    }
                    match study.order {
                        Some(p) => println!(
                            "observed convergence order: {p:.3} (error against {})",
                            study.reference
                        ),
                        None => println!(
                            "observed convergence order: not measurable (errors at round-off)"
                        ),
                    }
                    println!("results in {}", dir.display());
                    code
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    EXIT_BAD_INPUT
                }
            }
        }
    };
    ExitCode::from(code as u8)
}
