//! Outputs: atomic files, CSV tables, JSON summaries and plots (PNG and SVG).
//!
//! A run writes its results into a staging folder beside its output folder and swaps it in
//! whole at the end ([`StagedDir`]); single files elsewhere are written to a temporary sibling
//! and renamed into place ([`atomic_write`]). So an interrupted or failed run never leaves a
//! half-written result, and a reused output folder never mixes two runs. On SIGINT or SIGTERM
//! the staging folders and temporary files are removed ([`install_interrupt_cleanup`]).

pub mod decimate;
pub mod html;
pub mod plot;
pub mod ticks;

use rayon::prelude::*;
use std::fmt;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An output could not be written.
#[derive(Debug)]
pub struct ReportError {
    /// The file concerned.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ReportError {}

impl ReportError {
    /// Wraps any error with the path it concerns.
    pub fn at(path: &Path, err: impl fmt::Display) -> Self {
        Self {
            path: path.to_path_buf(),
            message: err.to_string(),
        }
    }
}

/// Paths to remove if the process is interrupted: staging folders and temporary files of
/// results being written. [`install_interrupt_cleanup`] removes them on SIGINT or SIGTERM.
static IN_PROGRESS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Set once an interrupt is being handled: no writer may create a folder any more (it
/// would recreate a staging folder the handler just removed).
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Registers `path` for removal on interrupt until the returned guard is dropped.
#[derive(Debug)]
struct InProgress(PathBuf);

impl InProgress {
    fn new(path: &Path) -> Self {
        if let Ok(mut v) = IN_PROGRESS.lock() {
            v.push(path.to_path_buf());
        }
        Self(path.to_path_buf())
    }
}

impl Drop for InProgress {
    fn drop(&mut self) {
        if let Ok(mut v) = IN_PROGRESS.lock() {
            if let Some(i) = v.iter().rposition(|p| *p == self.0) {
                v.swap_remove(i);
            }
        }
    }
}

/// Removes everything registered as in progress (staging folders, temporary files).
fn remove_in_progress() {
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
    // A writer holding the lock is only pushing or popping a path; waiting for it is brief.
    let paths = match IN_PROGRESS.lock() {
        Ok(v) => v.clone(),
        Err(p) => p.into_inner().clone(),
    };
    for p in paths {
        if p.is_dir() {
            let _ = fs::remove_dir_all(&p);
        } else {
            let _ = fs::remove_file(&p);
        }
    }
}

/// On SIGINT or SIGTERM, removes the staging folders and temporary files of the results
/// being written and exits with 128 + the signal number (130 or 143), as shells expect.
/// Results already in place are untouched. Call once, from the binary.
pub fn install_interrupt_cleanup() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("interrupt-cleanup".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                remove_in_progress();
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

/// Creates `dir` and its parents, unless an interrupt is being handled.
pub fn ensure_dir(dir: &Path) -> Result<(), ReportError> {
    if dir.as_os_str().is_empty() || dir.is_dir() {
        return Ok(());
    }
    if INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(ReportError::at(dir, "interrupted"));
    }
    fs::create_dir_all(dir).map_err(|e| ReportError::at(dir, e))
}

/// Files that mark a folder as one voidlab wrote (a run's or a cost study's results).
const RESULT_MARKERS: [&str; 2] = ["summary.json", "cost.json"];

/// A result folder written under a staging name beside its destination and swapped in
/// whole by [`Self::commit`].
///
/// Creating it tests that the destination can be written, before any work. Until the
/// commit, the destination keeps its previous content; dropped uncommitted (bad input, a
/// failed write, a panic), the staging folder is removed; on SIGINT or SIGTERM, the
/// interrupt handler removes it. A destination that exists but does not hold voidlab
/// results (and is not empty) is never replaced.
#[derive(Debug)]
pub struct StagedDir {
    staging: PathBuf,
    dest: PathBuf,
    guard: Option<InProgress>,
}

impl StagedDir {
    /// Creates the staging folder of `dest`.
    pub fn create(dest: &Path) -> Result<Self, ReportError> {
        if dest.exists() {
            if !dest.is_dir() {
                return Err(ReportError::at(
                    dest,
                    "exists and is not a folder; choose another --out",
                ));
            }
            let entries = fs::read_dir(dest).map_err(|e| ReportError::at(dest, e))?;
            let names: Vec<String> = entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect();
            if !names.is_empty() && !RESULT_MARKERS.iter().any(|m| names.iter().any(|n| n == m)) {
                return Err(ReportError::at(
                    dest,
                    "exists and does not hold voidlab results (no summary.json or cost.json); \
                     refusing to replace it, choose another --out",
                ));
            }
        }
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| ReportError::at(dest, "is not a folder name"))?;
        let parent = dest.parent().unwrap_or(Path::new(""));
        ensure_dir(parent)?;
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| ReportError::at(&staging, e))?;
        }
        let guard = InProgress::new(&staging);
        fs::create_dir(&staging)
            .map_err(|e| ReportError::at(dest, format!("cannot be written: {e}")))?;
        Ok(Self {
            staging,
            dest: dest.to_path_buf(),
            guard: Some(guard),
        })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Replaces the destination with the staging folder.
    pub fn commit(mut self) -> Result<(), ReportError> {
        let old = self.dest.with_file_name(format!(
            ".{}.old-{}",
            self.dest
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            std::process::id()
        ));
        let had_old = self.dest.exists();
        if had_old {
            fs::rename(&self.dest, &old).map_err(|e| ReportError::at(&self.dest, e))?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.dest) {
            if had_old {
                let _ = fs::rename(&old, &self.dest);
            }
            return Err(ReportError::at(&self.dest, e));
        }
        self.guard = None;
        if had_old {
            let _ = fs::remove_dir_all(&old);
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if self.guard.is_some() {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

/// Temporary sibling of `path`, keeping its extension (plot backends choose the format from it).
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".tmp-{}-{}", std::process::id(), name))
}

/// Writes `bytes` to `path` atomically: temporary file, then rename (see [`StagedFile`]).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    atomic_write_parts(path, &[bytes])
}

/// [`atomic_write`] of the concatenation of `parts`, without forming it in memory (a long
/// history is a few MB: the copy and its page faults were a tenth of the output time).
pub fn atomic_write_parts<P: AsRef<[u8]>>(path: &Path, parts: &[P]) -> Result<(), ReportError> {
    let mut staged = StagedFile::create(path)?;
    for part in parts {
        staged.write(part.as_ref())?;
    }
    staged.commit()
}

/// A result file written under a temporary name and renamed into place by [`Self::commit`].
///
/// A run that fails, panics or returns early drops it uncommitted, and the temporary file is
/// removed: the destination keeps its previous content or stays absent, never half-written.
/// Writing can therefore go on while the run computes (the point driver streams its history
/// this way), with only the rename left for the end. There is no `fsync`: it protects only
/// against a crash of the operating system, not of the run, and it cost 2–3 ms of a
/// 10,000-step point run's ~33 ms (the plots, written by [`atomic_render`], never had one).
#[derive(Debug)]
pub struct StagedFile {
    file: Option<fs::File>,
    tmp: PathBuf,
    dest: PathBuf,
    _guard: InProgress,
}

impl StagedFile {
    /// Creates the temporary sibling of `dest` (and `dest`'s folder if needed).
    pub fn create(dest: &Path) -> Result<Self, ReportError> {
        if let Some(dir) = dest.parent() {
            ensure_dir(dir)?;
        }
        let tmp = temporary_path(dest);
        let guard = InProgress::new(&tmp);
        let file = fs::File::create(&tmp).map_err(|e| ReportError::at(dest, e))?;
        Ok(Self {
            file: Some(file),
            tmp,
            dest: dest.to_path_buf(),
            _guard: guard,
        })
    }

    /// Appends `bytes`.
    pub fn write(&mut self, bytes: &[u8]) -> Result<(), ReportError> {
        let file = self
            .file
            .as_mut()
            .expect("a staged file is open until committed");
        file.write_all(bytes)
            .map_err(|e| ReportError::at(&self.dest, e))
    }

    /// Closes the file and renames it into place.
    pub fn commit(mut self) -> Result<(), ReportError> {
        drop(self.file.take());
        fs::rename(&self.tmp, &self.dest).map_err(|e| {
            let _ = fs::remove_file(&self.tmp);
            ReportError::at(&self.dest, e)
        })
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        // uncommitted (a failed run): the temporary file goes
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Renders with `render` into a temporary sibling of `path`, then renames it into place.
pub fn atomic_render(
    path: &Path,
    render: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), ReportError> {
    if let Some(dir) = path.parent() {
        ensure_dir(dir)?;
    }
    let tmp = temporary_path(path);
    let _guard = InProgress::new(&tmp);
    match render(&tmp).and_then(|_| fs::rename(&tmp, path).map_err(|e| e.to_string())) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(ReportError::at(path, e))
        }
    }
}

/// A numeric table with named columns; empty cells are `None`.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names, in order.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<Option<f64>>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new<S: AsRef<str>>(columns: &[S]) -> Self {
        Self {
            columns: columns.iter().map(|c| c.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row of present values.
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row.into_iter().map(Some).collect());
    }

    /// Appends a row that may have empty cells.
    pub fn push_optional(&mut self, row: Vec<Option<f64>>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }

    /// Index of a column by name.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of one column (empty cells as NaN).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column_index(name)?;
        Some(self.rows.iter().map(|r| r[i].unwrap_or(f64::NAN)).collect())
    }

    /// CSV text; floats in shortest round-trip form (ryu) so that results can be reread exactly.
    ///
    /// Numeric cells never need quoting, so they are written directly; the header goes through
    /// the csv crate, which quotes a column name when it must.
    pub fn to_csv(&self) -> Result<Vec<u8>, String> {
        Ok(self.to_csv_parts()?.concat())
    }

    /// The CSV text in consecutive parts: the header, then blocks of rows.
    pub fn to_csv_parts(&self) -> Result<Vec<Vec<u8>>, String> {
        let mut parts = vec![csv_header(&self.columns)?];
        // Formatting dominates the output of a long run (10⁴ rows × 21 columns: ~10 ms), and
        // chunks of rows format independently: both cores share it, in row order.
        parts.par_extend(self.rows.par_chunks(CSV_ROWS_PER_TASK).map(csv_rows));
        Ok(parts)
    }

    /// Writes the table as CSV, atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), ReportError> {
        let parts = self.to_csv_parts().map_err(|e| ReportError::at(path, e))?;
        atomic_write_parts(path, &parts)
    }
}

/// Rows one formatting task takes (small tables stay on one thread).
pub const CSV_ROWS_PER_TASK: usize = 2048;

/// The CSV header line of `columns`.
pub fn csv_header<S: AsRef<[u8]>>(columns: &[S]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(columns).map_err(|e| e.to_string())?;
    w.into_inner().map_err(|e| e.to_string())
}

/// A CSV cell: a number, or an empty field for `None`.
pub trait Cell: Copy {
    /// The value, if present.
    fn value(self) -> Option<f64>;
}

impl Cell for f64 {
    fn value(self) -> Option<f64> {
        Some(self)
    }
}

impl Cell for Option<f64> {
    fn value(self) -> Option<f64> {
        self
    }
}

/// CSV lines of `rows`: shortest round-trip numbers (ryu), an empty field for `None`.
pub fn csv_rows<C: Cell, R: AsRef<[C]>>(rows: &[R]) -> Vec<u8> {
    let width = rows.first().map_or(0, |r| r.as_ref().len());
    let mut out = Vec::with_capacity(22 * width * rows.len());
    let mut buf = ryu::Buffer::new();
    for row in rows {
        for (k, v) in row.as_ref().iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            match v.value() {
                // Zeros are common (free shear components, absent effects).
                Some(x) if x == 0.0 && x.is_sign_positive() => out.extend_from_slice(b"0.0"),
                Some(x) if x.is_finite() => out.extend_from_slice(buf.format_finite(x).as_bytes()),
                Some(x) => out.extend_from_slice(x.to_string().as_bytes()),
                None => {}
            }
        }
        out.push(b'\n');
    }
    out
}

/// Rows per block handed to a [`CsvStream`]'s writer thread.
const STREAM_BLOCK_ROWS: usize = 256;
/// Blocks that may wait for the writer: the producer blocks beyond them, so a run that
/// computes faster than its CSV is formatted still holds at most this much in memory.
const STREAM_QUEUE_BLOCKS: usize = 8;

/// A CSV file written on another thread while a run computes, from blocks of rows.
///
/// The queue between the two is bounded (`STREAM_QUEUE_BLOCKS` blocks of
/// `STREAM_BLOCK_ROWS` rows), so memory does not grow with the rows streamed. The file is
/// written into the run's staging folder (see [`StagedDir`]), which makes it atomic.
#[derive(Debug)]
pub struct CsvStream {
    block: Vec<Vec<f64>>,
    to_writer: Option<std::sync::mpsc::SyncSender<Vec<Vec<f64>>>>,
    writer: Option<std::thread::JoinHandle<Result<usize, ReportError>>>,
}

impl CsvStream {
    /// Creates `path` with the header `columns` and starts its writer thread.
    pub fn create<S: AsRef<str>>(path: &Path, columns: &[S]) -> Result<Self, ReportError> {
        let names: Vec<&str> = columns.iter().map(AsRef::as_ref).collect();
        let header = csv_header(&names).map_err(|e| ReportError::at(path, e))?;
        if let Some(dir) = path.parent() {
            ensure_dir(dir)?;
        }
        let file = fs::File::create(path).map_err(|e| ReportError::at(path, e))?;
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Vec<f64>>>(STREAM_QUEUE_BLOCKS);
        let dest = path.to_path_buf();
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || {
                let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
                w.write_all(&header)
                    .map_err(|e| ReportError::at(&dest, e))?;
                let mut rows = 0;
                for block in rx.iter() {
                    rows += block.len();
                    w.write_all(&csv_rows(&block))
                        .map_err(|e| ReportError::at(&dest, e))?;
                }
                w.flush().map_err(|e| ReportError::at(&dest, e))?;
                Ok(rows)
            })
            .map_err(|e| ReportError::at(path, e))?;
        Ok(Self {
            block: Vec::with_capacity(STREAM_BLOCK_ROWS),
            to_writer: Some(tx),
            writer: Some(writer),
        })
    }

    /// Appends one row.
    pub fn push(&mut self, row: Vec<f64>) {
        self.block.push(row);
        if self.block.len() == STREAM_BLOCK_ROWS {
            self.send();
        }
    }

    fn send(&mut self) {
        let block = std::mem::replace(&mut self.block, Vec::with_capacity(STREAM_BLOCK_ROWS));
        if let Some(tx) = &self.to_writer {
            // a failed send means the writer stopped on an error, which finish() reports
            if tx.send(block).is_err() {
                self.to_writer = None;
            }
        }
    }

    /// Writes the last rows, waits for the writer and returns the number of rows written.
    pub fn finish(mut self) -> Result<usize, ReportError> {
        self.send();
        self.to_writer = None;
        match self.writer.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(ReportError {
                path: PathBuf::new(),
                message: "the CSV writer thread panicked".into(),
            }),
            None => Ok(0),
        }
    }
}

/// Writes a JSON value, pretty-printed, atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), ReportError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| ReportError::at(path, e))?;
    atomic_write(path, text.as_bytes())
}

/// A finite float as JSON, or `null` for NaN/infinity (JSON has no NaN).
pub fn json_number(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("voidlab-report-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    /// Number of entries in a scratch folder (results plus any temporary files left).
    fn entries(d: &Path) -> usize {
        fs::read_dir(d).unwrap().count()
    }

    #[test]
    fn atomic_write_works() {
        let d = scratch("atomic");
        let p = d.join("a.txt");
        atomic_write(&p, b"hello").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"hello");
        assert_eq!(entries(&d), 1, "no temporary file left behind");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn atomic_render_handles_errors() {
        let d = scratch("render");
        let p = d.join("b.png");
        let e = atomic_render(&p, |tmp| {
            fs::write(tmp, b"partial").unwrap();
            Err("boom".into())
        })
        .unwrap_err();
        assert!(e.to_string().contains("boom"));
        assert!(!p.exists());
        assert_eq!(entries(&d), 0, "the partial file is removed");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn staged_file_works() {
        let d = scratch("staged");
        let p = d.join("h.csv");
        fs::create_dir_all(&d).unwrap();
        fs::write(&p, b"old").unwrap();
        let mut f = StagedFile::create(&p).unwrap();
        f.write(b"a,b\n").unwrap();
        // the destination keeps its previous content until the commit
        assert_eq!(fs::read(&p).unwrap(), b"old");
        f.write(b"1,2\n").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"a,b\n1,2\n");
        assert_eq!(entries(&d), 1, "no temporary file left");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn staged_file_handles_errors() {
        // dropped uncommitted (a failed run): nothing appears, and the temporary file goes
        let d = scratch("staged-drop");
        let p = d.join("h.csv");
        {
            let mut f = StagedFile::create(&p).unwrap();
            f.write(b"partial").unwrap();
            assert_eq!(entries(&d), 1);
        }
        assert!(!p.exists());
        assert_eq!(entries(&d), 0);
        // a destination whose folder cannot exist is an error naming it
        let blocked = d.join("file");
        fs::write(&blocked, b"").unwrap();
        let e = StagedFile::create(&blocked.join("h.csv")).unwrap_err();
        assert!(e.to_string().contains("file"), "{e}");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn table_csv_works() {
        let mut t = Table::new(&["a", "b"]);
        t.push(vec![1.0, 0.1]);
        t.push_optional(vec![Some(2.5), None]);
        let text = String::from_utf8(t.to_csv().unwrap()).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("a,b"));
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(row, vec![1.0, 0.1]);
        assert_eq!(lines.next(), Some("2.5,"));
        assert_eq!(t.column("a").unwrap(), vec![1.0, 2.5]);
        assert!(t.column("zz").is_none());
    }
}
