//! Goal: no case file, however mangled, makes voidlab panic, hang or leave a half-written
//! result.
//!
//! A seeded property test mutates the bundled cases at random: drop a line; negate,
//! string-ify, NaN-ify or blow up a number; duplicate a key; empty a list. Each mutant runs
//! through the CLI (`voidlab run --time-limit 0.1`, so every run ends quickly). Every run must
//! exit 0, 1 or 2 without a panic; an exit 2 must leave either nothing (bad input) or a
//! summary whose status is "incomplete"; exits 0 and 1 leave a complete summary; no staging
//! folder or temporary file may remain. The seed is `VOIDLAB_MUTATION_SEED` (default below)
//! and is printed with every failure; `VOIDLAB_MUTATIONS` sets the count (default 1,000).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

const DEFAULT_SEED: u64 = 0x766f_6964_6c61_6221;
const DEFAULT_MUTATIONS: usize = 1000;

/// SplitMix64 (Steele, Lea & Flood 2014): a small, well-mixed seeded generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The spans of the numbers on a line (outside comments and strings).
fn numbers(line: &str) -> Vec<(usize, usize)> {
    let code = line.split('#').next().unwrap_or("");
    let Some(eq) = code.find('=') else {
        return Vec::new();
    };
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut i = eq + 1;
    let mut in_string = false;
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_string = !in_string;
        }
        let starts = !in_string
            && (c.is_ascii_digit() || (c == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit()))
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_');
        if starts {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'_')
                    || (matches!(b[i], b'-' | b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// One random mutation of `text`, and its description.
fn mutate(text: &str, rng: &mut Rng) -> (String, String) {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let is_key = |l: &str| {
        let t = l.trim_start();
        !t.starts_with('#') && !t.starts_with('[') && t.contains('=')
    };
    for _ in 0..100 {
        let i = rng.below(lines.len());
        let line = lines[i].clone();
        match rng.below(7) {
            0 => {
                lines.remove(i);
                return (lines.join("\n"), format!("dropped line {}: {line}", i + 1));
            }
            k @ 1..=4 => {
                let nums = numbers(&line);
                if nums.is_empty() {
                    continue;
                }
                let (a, b) = nums[rng.below(nums.len())];
                let n = &line[a..b];
                let new = match k {
                    1 => {
                        if let Some(p) = n.strip_prefix('-') {
                            p.to_string()
                        } else {
                            format!("-{n}")
                        }
                    }
                    2 => format!("\"{n}\""),
                    3 => "nan".to_string(),
                    _ => {
                        if n.contains(['e', 'E']) || n.contains('.') {
                            "1e300".to_string()
                        } else {
                            // an integer stays an integer, just much larger
                            format!("{n}000000")
                        }
                    }
                };
                let what = ["negated", "string-ified", "NaN-ified", "blown up"][k - 1];
                lines[i] = format!("{}{new}{}", &line[..a], &line[b..]);
                return (
                    lines.join("\n"),
                    format!("{what} `{n}` on line {}: {}", i + 1, lines[i]),
                );
            }
            5 if is_key(&line) => {
                lines.insert(i + 1, line.clone());
                return (
                    lines.join("\n"),
                    format!("duplicated line {}: {line}", i + 1),
                );
            }
            6 if is_key(&line) && line.contains('[') => {
                let (key, _) = line.split_once('=').expect("a key line");
                lines[i] = format!("{key}= []");
                return (
                    lines.join("\n"),
                    format!("emptied the list on line {}: {line}", i + 1),
                );
            }
            _ => continue,
        }
    }
    (text.to_string(), "unchanged".into())
}

/// Every file and folder below `d`, hidden ones included.
fn all_entries(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        if let Ok(r) = std::fs::read_dir(&p) {
            for e in r.flatten() {
                let q = e.path();
                if q.is_dir() {
                    stack.push(q.clone());
                }
                out.push(q);
            }
        }
    }
    out
}

/// Runs one mutant; returns a description of what went wrong, if anything.
fn check_one(root: &Path, dir: &Path, text: &str) -> Option<String> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let case = dir.join("mutant.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_voidlab"))
        .current_dir(root)
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .arg("--time-limit")
        .arg("0.1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let code = o.status.code();
    if stderr.contains("panicked") {
        return Some(format!("panicked: {stderr}"));
    }
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let status = summary
        .as_ref()
        .and_then(|s| s["status"].as_str().map(str::to_string));
    let problem = match code {
        Some(0 | 1) if status.is_none() => Some("exit 0/1 without a summary".to_string()),
        Some(0 | 1) if status.as_deref() == Some("incomplete") => {
            Some("exit 0/1 for an incomplete run".into())
        }
        Some(2) if out.exists() && status.as_deref() != Some("incomplete") => Some(format!(
            "exit 2 left results that are not an incomplete run (status {status:?})"
        )),
        Some(0..=2) => None,
        other => Some(format!("exit {other:?}: {stderr}")),
    };
    if problem.is_some() {
        return problem;
    }
    let stray: Vec<PathBuf> = all_entries(dir)
        .into_iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    if !stray.is_empty() {
        return Some(format!("temporary files left: {stray:?}"));
    }
    let _ = std::fs::remove_dir_all(dir);
    None
}

#[test]
fn mutated_cases_end_cleanly() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let seed: u64 = std::env::var("VOIDLAB_MUTATION_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SEED);
    let count: usize = std::env::var("VOIDLAB_MUTATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_MUTATIONS);
    let mut cases: Vec<PathBuf> = all_entries(&root.join("cases"))
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 15);
    let texts: Vec<String> = cases
        .iter()
        .map(|c| std::fs::read_to_string(c).unwrap())
        .collect();
    let mut rng = Rng(seed);
    let mutants: Vec<(usize, String, String)> = (0..count)
        .map(|_| {
            let k = rng.below(texts.len());
            let (t, what) = mutate(&texts[k], &mut rng);
            (k, t, what)
        })
        .collect();
    let scratch = std::env::temp_dir().join(format!("voidlab-mutants-{}", std::process::id()));
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let ran = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for w in 0..2 {
            let (next, failures, ran, mutants, cases) = (&next, &failures, &ran, &mutants, &cases);
            let dir = scratch.join(format!("worker-{w}"));
            s.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some((k, text, what)) = mutants.get(i) else {
                    break;
                };
                if let Some(problem) = check_one(root, &dir, text) {
                    failures.lock().unwrap().push(format!(
                        "mutation {i} of {} ({what}): {problem}\n--- mutant ---\n{text}\n",
                        cases[*k].display()
                    ));
                }
                ran.fetch_add(1, Ordering::Relaxed);
            });
        }
    });
    let _ = std::fs::remove_dir_all(&scratch);
    let failures = failures.into_inner().unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), count, "every mutant ran");
    assert!(
        failures.is_empty(),
        "seed {seed}: {} of {count} mutants did not end cleanly:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn mutations_are_what_they_say() {
    assert_eq!(numbers("steps = [100, 2e-3] # 5"), vec![(9, 12), (14, 18)]);
    assert_eq!(
        numbers("name = \"s11 at 0.5\""),
        Vec::<(usize, usize)>::new()
    );
    let mut rng = Rng(1);
    let text = "a = 1\nb = [1, 2]\n[t]\nc = 3.5";
    let kinds: std::collections::BTreeSet<String> = (0..200)
        .map(|_| {
            mutate(text, &mut rng)
                .1
                .split(' ')
                .next()
                .unwrap()
                .to_string()
        })
        .collect();
    for k in [
        "dropped",
        "negated",
        "string-ified",
        "NaN-ified",
        "blown",
        "duplicated",
        "emptied",
    ] {
        assert!(kinds.contains(k), "{k} never drawn: {kinds:?}");
    }
}
