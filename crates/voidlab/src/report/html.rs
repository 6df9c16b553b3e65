//! The verification report as one self-contained HTML page (`voidlab verify --html FILE`,
//! `voidlab run --html FILE`).
//!
//! The page holds the pass/fail table, each case's checks (value, reference, error,
//! tolerance, source) and its figures inline as SVG, a link to the provenance of the
//! references (`reference/README.md`), and where and when it was made: host name, operating
//! system, CPU, the commit (`git describe`, else the crate version) and the UTC date. It
//! loads nothing: no script, stylesheet, font or image from outside the file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::checks::CheckOutcome;
use crate::report::ticks::number;

/// One case of the report.
#[derive(Debug, Clone)]
pub struct ReportCase {
    /// The case's name (its path below the cases folder, without `.toml`).
    pub name: String,
    /// The case file's title, if any.
    pub title: String,
    /// The check outcomes.
    pub checks: Vec<CheckOutcome>,
    /// What kept the case from a verdict (bad input, an incomplete run), if anything.
    pub problem: Option<String>,
    /// Wall time (s).
    pub seconds: f64,
    /// The case's result folder (its SVG figures are inlined), if it wrote one.
    pub out: Option<PathBuf>,
}

impl ReportCase {
    /// True if the case ran to its end and every check passed.
    pub fn pass(&self) -> bool {
        self.problem.is_none() && !self.checks.is_empty() && self.checks.iter().all(|c| c.pass)
    }
}

/// Where and when a report was made.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// Host name.
    pub host: String,
    /// Operating system and kernel.
    pub os: String,
    /// CPU model and logical core count.
    pub cpu: String,
    /// `git describe --always --dirty`, else `voidlab <crate version>`.
    pub commit: String,
    /// UTC date and time, ISO 8601.
    pub date: String,
}

fn read_trim(path: &str) -> Option<String> {
    std::fs::read_to_string(path)
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

/// The civil date (y, m, d) of a day count since 1970-01-01 (the proleptic Gregorian
/// calendar; the days-from-civil inverse in Howard Hinnant's "chrono-compatible low-level
/// date algorithms").
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// The UTC date and time of `secs` since the Unix epoch, as `YYYY-MM-DD HH:MM:SS UTC`.
pub fn utc_date(secs: u64) -> String {
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let s = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

impl Provenance {
    /// This machine, this commit, now.
    pub fn here() -> Self {
        let host = read_trim("/proc/sys/kernel/hostname")
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_else(|| "unknown".into());
        let os_name = read_trim("/etc/os-release")
            .and_then(|t| {
                t.lines()
                    .find_map(|l| l.strip_prefix("PRETTY_NAME="))
                    .map(|v| v.trim_matches('"').to_string())
            })
            .unwrap_or_else(|| std::env::consts::OS.to_string());
        let kernel = read_trim("/proc/sys/kernel/osrelease")
            .map(|k| format!(", kernel {k}"))
            .unwrap_or_default();
        let os = format!("{os_name}{kernel} ({})", std::env::consts::ARCH);
        let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
        let model = read_trim("/proc/cpuinfo")
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|v| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown CPU".into());
        let cpu = format!("{model}, {cores} logical cores");
        let commit = std::process::Command::new("git")
            .args(["describe", "--always", "--dirty", "--tags"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| format!("voidlab {}", env!("CARGO_PKG_VERSION")));
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        Self {
            host,
            os,
            cpu,
            commit,
            date: utc_date(now),
        }
    }
}

/// `s` with the HTML special characters escaped.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// The id of a case's section (letters, digits and `-` only).
pub fn anchor(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    format!("case-{s}")
}

/// The SVG figures of a result folder, sorted by name: (stem, the `<svg>` element).
pub fn figures(dir: &Path) -> Vec<(String, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "svg"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .filter_map(|p| {
            let text = std::fs::read_to_string(&p).ok()?;
            // the element only: an inline SVG takes no XML declaration
            let start = text.find("<svg")?;
            let stem = p.file_stem()?.to_string_lossy().into_owned();
            Some((stem, text[start..].trim_end().to_string()))
        })
        .collect()
}

const STYLE: &str = "
body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:1.5em auto;max-width:1200px;color:#1e1e1e;padding:0 1em}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}
th,td{border:1px solid #ccc;padding:0.25em 0.55em;text-align:left;vertical-align:top}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
th{background:#f2f2f2}.pass{color:#1a7f37;font-weight:bold}.fail{color:#c62828;font-weight:bold}
.problem{background:#fdecea;padding:0.4em 0.6em;border-left:4px solid #c62828}
figure{display:inline-block;margin:0.4em;width:48%;min-width:420px;vertical-align:top}
figure svg{width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:0.85em;color:#555}
.source{font-size:0.85em;color:#444}dl.meta{display:grid;grid-template-columns:max-content auto;gap:0.2em 1em}
dl.meta dt{font-weight:bold}";

fn verdict(pass: bool) -> &'static str {
    if pass {
        "<span class=\"pass\">PASS</span>"
    } else {
        "<span class=\"fail\">FAIL</span>"
    }
}

/// The report page. `provenance_link` is the href of `reference/README.md` from the page.
pub fn page(title: &str, cases: &[ReportCase], prov: &Provenance, provenance_link: &str) -> String {
    let mut h = String::new();
    let passed = cases.iter().filter(|c| c.pass()).count();
    let checks: usize = cases.iter().map(|c| c.checks.len()).sum();
    let checks_passed: usize = cases
        .iter()
        .map(|c| c.checks.iter().filter(|o| o.pass).count())
        .sum();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{t}</title><style>{STYLE}</style></head><body>\n<h1>{t}</h1>\n",
        t = escape(title)
    );
    let _ = writeln!(
        h,
        "<dl class=\"meta\"><dt>commit</dt><dd>{}</dd><dt>date</dt><dd>{}</dd>\
         <dt>host</dt><dd>{}</dd><dt>system</dt><dd>{}</dd><dt>CPU</dt><dd>{}</dd>\
         <dt>provenance</dt><dd>the source of every reference: <a href=\"{}\">reference/README.md</a></dd></dl>",
        escape(&prov.commit),
        escape(&prov.date),
        escape(&prov.host),
        escape(&prov.os),
        escape(&prov.cpu),
        escape(provenance_link)
    );
    let _ = writeln!(
        h,
        "<p id=\"totals\">{passed} of {} cases pass; {checks_passed} of {checks} checks pass.</p>",
        cases.len()
    );
    h.push_str(
        "<table id=\"summary\"><thead><tr><th>case</th><th>checks</th><th>passed</th>\
         <th>time (s)</th><th>verdict</th></tr></thead><tbody>\n",
    );
    for c in cases {
        let _ = writeln!(
            h,
            "<tr><td><a href=\"#{}\">{}</a></td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
             <td class=\"num\">{}</td><td>{}</td></tr>",
            anchor(&c.name),
            escape(&c.name),
            c.checks.len(),
            c.checks.iter().filter(|o| o.pass).count(),
            number(c.seconds),
            if c.problem.is_some() {
                "<span class=\"fail\">NO VERDICT</span>"
            } else {
                verdict(c.pass())
            }
        );
    }
    h.push_str("</tbody></table>\n");
    for c in cases {
        let _ = writeln!(
            h,
            "<section class=\"case\" id=\"{}\" data-case=\"{}\"><h2>{} {}</h2>",
            anchor(&c.name),
            escape(&c.name),
            escape(&c.name),
            verdict(c.pass())
        );
        if !c.title.is_empty() {
            let _ = writeln!(h, "<p>{}</p>", escape(&c.title));
        }
        if let Some(p) = &c.problem {
            let _ = writeln!(h, "<p class=\"problem\">{}</p>", escape(p));
        }
        if !c.checks.is_empty() {
            h.push_str(
                "<table class=\"checks\"><thead><tr><th>check</th><th>group</th><th>value</th>\
                 <th>reference</th><th>error</th><th>tolerance</th><th>pass</th><th>note and source</th>\
                 </tr></thead><tbody>\n",
            );
            for o in &c.checks {
                let _ = writeln!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
                     <td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
                     <td>{}<div class=\"source\">{} (<a href=\"{}\">provenance</a>)</div></td></tr>",
                    escape(&o.name),
                    o.group.name(),
                    number(o.value),
                    number(o.reference),
                    number(o.error),
                    number(o.tolerance),
                    verdict(o.pass),
                    escape(&o.note),
                    escape(&o.source),
                    escape(provenance_link)
                );
            }
            h.push_str("</tbody></table>\n");
        }
        if let Some(dir) = &c.out {
            for (stem, svg) in figures(dir) {
                let _ = writeln!(
                    h,
                    "<figure>{svg}<figcaption>{}.svg</figcaption></figure>",
                    escape(&stem)
                );
            }
        }
        h.push_str("</section>\n");
    }
    h.push_str("</body></html>\n");
    h
}

/// The href of the repository's `reference/README.md` as seen from `html` (relative when
/// both lie under the working directory, else the absolute path).
pub fn provenance_href(html: &Path) -> String {
    let cwd = std::env::current_dir().unwrap_or_default();
    let target = cwd.join("reference").join("README.md");
    let dir = html
        .parent()
        .map(|p| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                cwd.join(p)
            }
        })
        .unwrap_or_else(|| cwd.clone());
    let (dir, target) = (normalise(&dir), normalise(&target));
    // count the folders to climb from the page to a common ancestor
    let common = dir
        .components()
        .zip(target.components())
        .take_while(|(a, b)| a == b)
        .count();
    let ups = dir.components().count() - common;
    let rest: Vec<String> = target
        .components()
        .skip(common)
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let mut parts: Vec<String> = vec!["..".to_string(); ups];
    parts.extend(rest);
    parts.join("/")
}

fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::CheckGroup;

    fn outcome(pass: bool) -> CheckOutcome {
        CheckOutcome {
            name: "s11 <end>".into(),
            quantity: "s11".into(),
            value: 1.5e8,
            reference: 1.5e8,
            error: 1e-9,
            tolerance: 1e-6,
            pass,
            note: String::new(),
            group: CheckGroup::Reference,
            source: "closed form".into(),
        }
    }

    #[test]
    fn page_works() {
        let cases = vec![
            ReportCase {
                name: "point/a & b".into(),
                title: "A".into(),
                checks: vec![outcome(true)],
                problem: None,
                seconds: 0.25,
                out: None,
            },
            ReportCase {
                name: "mpm/c".into(),
                title: String::new(),
                checks: vec![],
                problem: Some("bad input: x < 0".into()),
                seconds: 0.0,
                out: None,
            },
        ];
        let p = Provenance {
            host: "h".into(),
            os: "o".into(),
            cpu: "c".into(),
            commit: "v1".into(),
            date: utc_date(0),
        };
        let html = page("voidlab verification", &cases, &p, "reference/README.md");
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("point/a &amp; b") && html.contains("bad input: x &lt; 0"));
        assert!(html.contains("id=\"case-point-a---b\""));
        assert!(html.contains("1 of 2 cases pass"));
        assert!(html.contains("1970-01-01 00:00:00 UTC"));
        // self-contained: nothing is loaded from elsewhere
        for bad in ["<script src", "<link", "@import", "url(", "<img"] {
            assert!(!html.contains(bad), "{bad}");
        }
    }

    #[test]
    fn dates_are_civil() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(utc_date(1_700_000_000), "2023-11-14 22:13:20 UTC");
    }

    #[test]
    fn provenance_href_is_relative() {
        assert_eq!(
            provenance_href(Path::new("report.html")),
            "reference/README.md"
        );
        assert_eq!(
            provenance_href(Path::new("out/x/report.html")),
            "../../reference/README.md"
        );
    }
}
