//! Goal: `voidlab verify --html` and `voidlab run --html` write one self-contained page that
//! a real browser loads without a console error, with every case of the run in it.
//!
//! The browser is headless Chromium from Debian's packages (`scripts/install-test-deps`
//! installs it; `.ci/run` calls that script when it is missing). Without it the test fails
//! and says so, unless `VOIDLAB_SKIP_BROWSER=1`. The console check is itself tested on a
//! page that logs an error.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voidlab-html-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const ELASTIC: &str = r#"
kind = "point"
title = "elastic uniaxial strain"
[material]
model = "elastic"
young = 200e9
poisson = 0.3
[path]
times = [0, 1]
steps = [20]
e11 = [0, 1e-3]
[[check]]
name = "s11 at the end"
quantity = "s11"
formula = "elastic_stress"
tolerance = 1e-9
source = "closed form σ = C : ε"
"#;

const ONSET: &str = r#"
kind = "point"
title = "von Mises softening, onset"
[material]
model = "gtn"
young = 200e9
poisson = 0.3
yield_stress = 300e6
hardening_modulus = -2e9
porosity = 0
[path]
times = [0, 1]
steps = [100]
e11 = [0, 0.02]
e22 = [0, 0]
e33 = [0, 0]
[bifurcation]
tangent = "continuum"
[[check]]
name = "energy balance"
quantity = "relative_energy_residual"
value = 0
relative = false
tolerance = 1e-3
group = "solver"
source = "the energy ledger closes"
"#;

const MPM: &str = r#"
kind = "mpm"
title = "elastic flyer plate"
[material]
model = "elastic"
young = 207e9
poisson = 0.3
density = 7850
[scene]
flyer_thickness = 0.002
target_thickness = 0.004
impact_velocity = 100
end_time = 1.6e-6
particles_per_cell = 2
cell_sizes = [1e-3, 5e-4]
cfl = 0.5
[[check]]
name = "arrival"
quantity = "arrival_time"
level = -1
formula = "elastic_arrival_time"
tolerance = 0.5
source = "closed form t = h_t / c_L"
"#;

/// The browser, or `None` when the test may be skipped (`VOIDLAB_SKIP_BROWSER=1`).
fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser"].iter().find_map(|n| {
        let out = Command::new("sh")
            .args(["-c", &format!("command -v {n}")])
            .output()
            .ok()?;
        let p = String::from_utf8_lossy(&out.stdout).trim().to_string();
        (out.status.success() && !p.is_empty()).then(|| PathBuf::from(p))
    });
    match found {
        Some(p) => Some(p),
        None if std::env::var("VOIDLAB_SKIP_BROWSER").as_deref() == Ok("1") => {
            eprintln!("chromium is absent and VOIDLAB_SKIP_BROWSER=1: the browser test is skipped");
            None
        }
        None => panic!(
            "the HTML report test needs headless Chromium: run `scripts/install-test-deps` \
             (as root), or set VOIDLAB_SKIP_BROWSER=1 to skip it"
        ),
    }
}

/// Loads `page` in headless Chromium: (the DOM after load, the browser's log).
fn load(
    browser: &Path,
    page: &Path,
    screenshot: Option<&Path>,
    profile: &Path,
) -> (String, String) {
    let url = format!("file://{}", page.display());
    let mut args: Vec<String> = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--enable-logging=stderr",
        "--log-level=0",
        "--v=0",
        "--window-size=1280,1600",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.push(format!("--user-data-dir={}", profile.display()));
    match screenshot {
        Some(p) => args.push(format!("--screenshot={}", p.display())),
        None => args.push("--dump-dom".into()),
    }
    args.push(url);
    let out = Command::new("timeout")
        .arg("180")
        .arg(browser)
        .args(&args)
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The console errors and failed loads in a Chromium log.
fn console_errors(log: &str) -> Vec<String> {
    log.lines()
        .filter(|l| {
            l.contains(":CONSOLE")
                || l.contains("Uncaught")
                || l.contains("Failed to load resource")
                || l.contains("net::ERR_")
        })
        .map(str::to_string)
        .collect()
}

#[test]
fn verify_html_loads_in_a_browser_with_every_case() {
    let d = scratch("verify");
    let cases = d.join("cases");
    std::fs::create_dir_all(cases.join("point")).unwrap();
    std::fs::create_dir_all(cases.join("mpm")).unwrap();
    std::fs::write(cases.join("point/elastic.toml"), ELASTIC).unwrap();
    std::fs::write(cases.join("point/onset.toml"), ONSET).unwrap();
    std::fs::write(cases.join("mpm/flyer.toml"), MPM).unwrap();
    let html = d.join("report.html");
    let out = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("verify")
        .arg(&cases)
        .arg("--out")
        .arg(d.join("out"))
        .arg("--html")
        .arg(&html)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = std::fs::read_to_string(&html).unwrap();
    // self-contained: no external resource, the figures inline
    for bad in [
        "<script src",
        "<link",
        "@import",
        "url(",
        "<img",
        "src=\"http",
        "href=\"http",
    ] {
        assert!(!page.contains(bad), "the page loads {bad}");
    }
    assert!(page.matches("<svg").count() >= 6, "figures inline");
    assert!(page.contains("reference/README.md"));
    assert!(page.contains("3 of 3 cases pass"));
    for key in ["commit", "date", "host", "CPU"] {
        assert!(page.contains(&format!("<dt>{key}</dt>")), "{key}");
    }
    let Some(browser) = chromium() else { return };
    let (dom, log) = load(&browser, &html, None, &d.join("profile"));
    for name in ["point/elastic", "point/onset", "mpm/flyer"] {
        assert!(
            dom.contains(&format!("data-case=\"{name}\"")),
            "case {name} missing from the rendered page"
        );
    }
    assert!(dom.contains("id=\"summary\""));
    let errors = console_errors(&log);
    assert!(errors.is_empty(), "console errors: {errors:?}");
    let shot = d.join("report.png");
    let (_, log) = load(&browser, &html, Some(&shot), &d.join("profile"));
    assert!(console_errors(&log).is_empty(), "{log}");
    let png = std::fs::read(&shot).unwrap();
    assert!(
        png.len() > 10_000 && png.starts_with(b"\x89PNG"),
        "screenshot"
    );
    if std::env::var("VOIDLAB_KEEP_REPORT").is_err() {
        let _ = std::fs::remove_dir_all(&d);
    }
}

#[test]
fn run_html_writes_one_case() {
    let d = scratch("run");
    let case = d.join("elastic.toml");
    std::fs::write(&case, ELASTIC).unwrap();
    let html = d.join("r/run.html");
    let out = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(d.join("out"))
        .arg("--html")
        .arg(&html)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("1 of 1 cases pass"));
    assert!(page.contains("s11 at the end") && page.contains("<svg"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_console_check_sees_errors() {
    // a page that logs an error and loads a missing image: both are found
    let Some(browser) = chromium() else { return };
    let d = scratch("control");
    let page = d.join("bad.html");
    std::fs::write(
        &page,
        "<!DOCTYPE html><html><body><img src=\"missing.png\">\
         <script>console.error('deliberate error')</script></body></html>",
    )
    .unwrap();
    let (_, log) = load(&browser, &page, None, &d.join("profile"));
    let errors = console_errors(&log);
    assert!(
        errors.iter().any(|e| e.contains("deliberate error")),
        "the console error was not seen: {log}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
