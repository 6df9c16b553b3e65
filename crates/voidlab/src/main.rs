//! The `voidlab` command line: `run`, `verify`, `cost`, `compare`, `schema`, `keys`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};

use voidlab::app::{self, RunOptions, EXIT_BAD_INPUT};

/// Verification of ductile-failure constitutive models: GTN porous plasticity, acoustic-tensor
/// localization, decohesion, and a 1D flyer-plate MPM.
///
/// Exit codes: 0 every check passed; 1 a check failed; 2 bad input, or a run that could not
/// finish; 130 / 143 interrupted by SIGINT / SIGTERM (no partial results are left).
#[derive(Parser)]
#[command(name = "voidlab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one case and write its results (exit 0: checks pass, 1: a check fails, 2: bad input or incomplete run).
    Run {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default `out/<case file stem>/`); replaced as a whole by the results.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Stop after this many seconds of wall time; the run is then incomplete (results kept, exit 2).
        #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
        time_limit: Option<Duration>,
        /// Also write the results as one self-contained HTML page (checks and figures).
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
    },
    /// Run every case under `cases/` (or DIR) and print one row per check (exit 0: all pass, 1: a check fails, 2: a case is bad input or incomplete).
    Verify {
        /// Folder of case files (default `cases`).
        dir: Option<PathBuf>,
        /// Where the results go: one folder per case, named by its path below DIR (default `out/`).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write a JUnit XML report of the checks to this file.
        #[arg(long)]
        junit: Option<PathBuf>,
        /// Time limit of each case, as for `run`.
        #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
        time_limit: Option<Duration>,
        /// Also write a self-contained HTML verification report (table, checks, figures, machine, commit, date).
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
    },
    /// Compare two result trees number by number (exit 0: identical within the tolerance, 1: they differ, 2: unreadable).
    Compare {
        /// The old tree (e.g. `voidlab verify --out OLD` of an earlier commit).
        old: PathBuf,
        /// The new tree.
        new: PathBuf,
        /// Relative tolerance per number.
        #[arg(long, default_value_t = 1e-12)]
        tolerance: f64,
    },
    /// Print the JSON Schema of every case kind (keys, descriptions, units, ranges, defaults) for editors.
    Schema,
    /// List every case key with its type, description, unit, range and default.
    Keys,
    /// Work–precision study: rerun a case on a ladder of step counts (point) or cell sizes (mpm);
    /// writes cost.csv, cost.json and cost.png/svg (exit 0: every rung finished, 2: bad input or a rung did not finish).
    Cost {
        /// The case file (TOML).
        case: PathBuf,
        /// Output folder (default `out/<case file stem>-cost/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn parse_seconds(s: &str) -> Result<Duration, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= 1e9 {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(format!("{v} is outside the allowed range (0, 1e9] seconds"))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = voidlab::report::install_interrupt_cleanup() {
        eprintln!("warning: cannot install the interrupt handler: {e}");
    }
    let code = match cli.command {
        Command::Run {
            case,
            out,
            time_limit,
            html,
        } => {
            let options = RunOptions { time_limit };
            match app::run_case(&case, out.as_deref(), &options) {
                Ok(o) => {
                    let dir = out.unwrap_or_else(|| app::default_out_dir(&case));
                    for c in &o.checks {
                        let num = |v: f64| {
                            if v.is_finite() {
                                format!("{v:.6e}")
                            } else {
                                format!("{v}")
                            }
                        };
                        println!(
                            "{:<4}  {}  (value {}, reference {}, error {} <= {:.1e}){}",
                            if c.pass { "PASS" } else { "FAIL" },
                            c.name,
                            num(c.value),
                            num(c.reference),
                            num(c.error),
                            c.tolerance,
                            if c.pass || c.note.is_empty() {
                                String::new()
                            } else {
                                format!(": {}", c.note)
                            }
                        );
                    }
                    match &o.status {
                        app::RunStatus::Incomplete { reason, .. } => {
                            eprintln!("error: the run is incomplete: {reason}")
                        }
                        app::RunStatus::MaterialFailure => {
                            println!("the material point failed; the run ended there (summary.json `failure`)")
                        }
                        app::RunStatus::Complete => {}
                    }
                    println!("results in {}", dir.display());
                    if let Some(path) = &html {
                        let cases = [app::html_report::from_run(&o, &dir)];
                        let title = format!("voidlab run {}", case.display());
                        if let Err(e) = app::html_report::write(path, &title, &cases) {
                            eprintln!("error: {e}");
                            return ExitCode::from(EXIT_BAD_INPUT as u8);
                        }
                        println!("report in {}", path.display());
                    }
                    o.exit_code()
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    EXIT_BAD_INPUT
                }
            }
        }
        Command::Verify {
            dir,
            out,
            junit,
            time_limit,
            html,
        } => {
            let dir = dir.unwrap_or_else(|| PathBuf::from("cases"));
            let options = RunOptions { time_limit };
            match app::verify::verify(&dir, &out, &options) {
                Ok(cases) => {
                    print!("{}", app::verify::format_table(&cases));
                    if let Some(path) = &junit {
                        if let Err(e) = voidlab::report::atomic_write(
                            path,
                            app::verify::junit_xml(&cases).as_bytes(),
                        ) {
                            eprintln!("error: {e}");
                            return ExitCode::from(EXIT_BAD_INPUT as u8);
                        }
                    }
                    if let Some(path) = &html {
                        let report = app::html_report::from_verify(&cases, &out);
                        let title = format!("voidlab verification of {}", dir.display());
                        if let Err(e) = app::html_report::write(path, &title, &report) {
                            eprintln!("error: {e}");
                            return ExitCode::from(EXIT_BAD_INPUT as u8);
                        }
                    }
                    app::verify::exit_code(&cases)
                }
                Err(e) => {
                    eprintln!("error: cannot read {}: {e}", dir.display());
                    EXIT_BAD_INPUT
                }
            }
        }
        Command::Compare {
            old,
            new,
            tolerance,
        } => match app::compare::compare(&old, &new, tolerance) {
            Ok(c) => {
                print!("{}", app::compare::format(&c, tolerance));
                if c.identical() {
                    app::EXIT_PASS
                } else {
                    app::EXIT_CHECK_FAILED
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_BAD_INPUT
            }
        },
        Command::Schema => match serde_json::to_string_pretty(&app::schema::schema()) {
            Ok(s) => {
                println!("{s}");
                app::EXIT_PASS
            }
            Err(e) => {
                eprintln!("error: {e}");
                EXIT_BAD_INPUT
            }
        },
        Command::Keys => {
            print!("{}", app::schema::keys_text());
            app::EXIT_PASS
        }
        Command::Cost { case, out } => {
            let dir = out.unwrap_or_else(|| app::cost::default_out_dir(&case));
            match app::cost::run(&case, &dir) {
                Ok((study, code)) => {
                    for m in &study.methods {
                        println!("method: {}", m.method);
                        println!(
                            "{:>14}  {:>14}  {:>12}  status",
                            study.resolution_name, "wall_seconds", "error"
                        );
                        for r in &m.rungs {
                            println!(
                                "{:>14.6e}  {:>14.6e}  {:>12.4e}  {}{}",
                                r.resolution,
                                r.wall_seconds,
                                r.error,
                                r.status(),
                                r.failure
                                    .as_ref()
                                    .map(|f| format!(": {f}"))
                                    .unwrap_or_default()
                            );
                        }
                        match m.order {
                            Some(p) => println!("observed convergence order: {p:.3}"),
                            None => println!(
                                "observed convergence order: not measurable (errors at the reference's own error)"
                            ),
                        }
                        println!();
                    }
                    println!(
                        "error against {}{}",
                        study.reference,
                        study
                            .reference_error
                            .map(|e| format!(" (its own error ≈ {e:.1e}, Richardson)"))
                            .unwrap_or_default()
                    );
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
