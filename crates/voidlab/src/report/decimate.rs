//! Bounded, spike-preserving reductions of long series for plots.
//!
//! A plot is a few hundred pixels wide, so a series of a million points can be drawn from a
//! few thousand without a visible difference, provided that each pixel column keeps its
//! extremes. Two stages do this:
//!
//! - [`RowDecimator`] streams the rows of a run (all columns at once) into at most
//!   `2·blocks` blocks of consecutive rows. A block keeps its first and last rows and, for
//!   every column, the rows where that column is smallest and largest. When the blocks run
//!   out, neighbours merge (keeping the merged extremes), so memory stays bounded however long
//!   the run, and any later plot of column y against column x sees every block's extremes.
//! - [`min_max_per_column`] reduces an (x, y) series to the points a plot of a given pixel
//!   width needs: per run of consecutive points in one pixel column, the first, the lowest, the
//!   highest and the last (the M4 reduction of Jugel et al., "M4: a visualization-oriented time
//!   series data aggregation", PVLDB 7(10), 2014).

/// One block of consecutive rows, reduced to the rows that matter for plots.
#[derive(Debug, Clone)]
struct Block {
    /// Indices (into the run) and values of the kept rows, in row order.
    rows: Vec<(usize, Vec<f64>)>,
}

impl Block {
    fn reduce(rows: Vec<(usize, Vec<f64>)>) -> Self {
        let Some(width) = rows.first().map(|r| r.1.len()) else {
            return Self { rows };
        };
        let mut keep = vec![false; rows.len()];
        keep[0] = true;
        keep[rows.len() - 1] = true;
        for c in 0..width {
            let (mut lo, mut hi) = (0, 0);
            for (i, r) in rows.iter().enumerate() {
                // NaN never wins a comparison, so a non-finite cell cannot hide an extreme
                if r.1[c] < rows[lo].1[c] || rows[lo].1[c].is_nan() {
                    lo = i;
                }
                if r.1[c] > rows[hi].1[c] || rows[hi].1[c].is_nan() {
                    hi = i;
                }
            }
            keep[lo] = true;
            keep[hi] = true;
        }
        Self {
            rows: rows
                .into_iter()
                .zip(keep)
                .filter_map(|(r, k)| k.then_some(r))
                .collect(),
        }
    }
}

/// Where an open block's candidate row is: the newest row, or a kept copy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Newest,
    Kept(usize),
}

/// The block being filled: its first row, its newest row and each column's extremes, held
/// without an allocation per row. The newest row is copied into a kept slot only when a
/// newer one arrives while it is still an extreme (or the first row); slots are reused once
/// no extreme refers to them.
#[derive(Debug, Clone)]
struct OpenBlock {
    newest: Vec<f64>,
    newest_index: usize,
    rows: usize,
    kept: Vec<(usize, Vec<f64>)>,
    refs: Vec<u32>,
    free: Vec<usize>,
    first: Option<Slot>,
    lo: Vec<(f64, Slot)>,
    hi: Vec<(f64, Slot)>,
}

impl OpenBlock {
    fn new(width: usize) -> Self {
        Self {
            newest: vec![0.0; width],
            newest_index: 0,
            rows: 0,
            kept: Vec::new(),
            refs: Vec::new(),
            free: Vec::new(),
            first: None,
            lo: Vec::with_capacity(width),
            hi: Vec::with_capacity(width),
        }
    }

    fn release(&mut self, s: Slot) {
        if let Slot::Kept(k) = s {
            self.refs[k] -= 1;
            if self.refs[k] == 0 {
                self.free.push(k);
            }
        }
    }

    /// Moves the newest row into a kept slot if anything refers to it.
    fn keep_newest(&mut self) {
        let users = self
            .lo
            .iter()
            .chain(&self.hi)
            .filter(|e| e.1 == Slot::Newest)
            .count()
            + usize::from(self.first == Some(Slot::Newest));
        if users == 0 {
            return;
        }
        let k = match self.free.pop() {
            Some(k) => {
                self.kept[k].0 = self.newest_index;
                self.kept[k].1.copy_from_slice(&self.newest);
                k
            }
            None => {
                self.kept.push((self.newest_index, self.newest.clone()));
                self.refs.push(0);
                self.kept.len() - 1
            }
        };
        self.refs[k] = users as u32;
        for e in self.lo.iter_mut().chain(self.hi.iter_mut()) {
            if e.1 == Slot::Newest {
                e.1 = Slot::Kept(k);
            }
        }
        if self.first == Some(Slot::Newest) {
            self.first = Some(Slot::Kept(k));
        }
    }

    fn push(&mut self, index: usize, row: &[f64]) {
        if self.rows > 0 {
            self.keep_newest();
        }
        self.newest.copy_from_slice(row);
        self.newest_index = index;
        self.rows += 1;
        if self.first.is_none() {
            self.first = Some(Slot::Newest);
        }
        if self.lo.is_empty() {
            self.lo.extend(row.iter().map(|&v| (v, Slot::Newest)));
            self.hi.extend(row.iter().map(|&v| (v, Slot::Newest)));
            return;
        }
        for (c, &v) in row.iter().enumerate() {
            // NaN never wins a comparison, so a NaN extreme is replaced by the next number
            if v < self.lo[c].0 || (self.lo[c].0.is_nan() && !v.is_nan()) {
                let old = std::mem::replace(&mut self.lo[c], (v, Slot::Newest));
                self.release(old.1);
            }
            if v > self.hi[c].0 || (self.hi[c].0.is_nan() && !v.is_nan()) {
                let old = std::mem::replace(&mut self.hi[c], (v, Slot::Newest));
                self.release(old.1);
            }
        }
    }

    /// The block's rows (first, newest and every extreme, once each, in row order); empties
    /// the block.
    fn close(&mut self) -> Block {
        let mut slots: Vec<Slot> = self
            .first
            .into_iter()
            .chain(self.lo.iter().chain(&self.hi).map(|e| e.1))
            .chain((self.rows > 0).then_some(Slot::Newest))
            .collect();
        slots.sort_by_key(|s| match s {
            Slot::Newest => usize::MAX,
            Slot::Kept(k) => self.kept[*k].0,
        });
        slots.dedup();
        let rows = slots
            .into_iter()
            .map(|s| match s {
                Slot::Newest => (self.newest_index, self.newest.clone()),
                Slot::Kept(k) => self.kept[k].clone(),
            })
            .collect();
        self.rows = 0;
        self.first = None;
        self.lo.clear();
        self.hi.clear();
        self.free = (0..self.kept.len()).collect();
        self.refs.iter_mut().for_each(|r| *r = 0);
        Block { rows }
    }
}

/// Streams the rows of a run into a bounded set that keeps, per block of consecutive rows,
/// the first and last row and each column's extremes (see the module documentation).
#[derive(Debug, Clone)]
pub struct RowDecimator {
    width: usize,
    max_blocks: usize,
    /// Rows per block (doubles whenever the blocks are merged).
    block_rows: usize,
    blocks: Vec<Block>,
    open: OpenBlock,
    seen: usize,
}

impl RowDecimator {
    /// A decimator of rows with `width` columns, keeping between `blocks` and `2·blocks`
    /// blocks (a plot `blocks` pixels wide keeps every pixel column's extremes).
    pub fn new(width: usize, blocks: usize) -> Self {
        Self {
            width,
            max_blocks: 2 * blocks.max(1),
            block_rows: 1,
            blocks: Vec::new(),
            open: OpenBlock::new(width),
            seen: 0,
        }
    }

    /// Sees the next row.
    pub fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        self.open.push(self.seen, row);
        self.seen += 1;
        if self.open.rows == self.block_rows {
            let block = self.open.close();
            self.blocks.push(block);
            if self.blocks.len() == self.max_blocks {
                self.merge();
            }
        }
    }

    fn merge(&mut self) {
        let blocks = std::mem::take(&mut self.blocks);
        let mut it = blocks.into_iter();
        while let Some(mut a) = it.next() {
            if let Some(b) = it.next() {
                a.rows.extend(b.rows);
            }
            self.blocks.push(Block::reduce(a.rows));
        }
        self.block_rows *= 2;
    }

    /// Rows seen so far.
    pub fn rows_seen(&self) -> usize {
        self.seen
    }

    /// The kept rows, in row order.
    pub fn rows(&self) -> Vec<&[f64]> {
        let mut out: Vec<&[f64]> = self
            .blocks
            .iter()
            .flat_map(|b| b.rows.iter().map(|(_, r)| r.as_slice()))
            .collect();
        if self.open.rows > 0 {
            let mut slots: Vec<(usize, &[f64])> = self
                .open
                .first
                .into_iter()
                .chain(self.open.lo.iter().chain(&self.open.hi).map(|e| e.1))
                .filter_map(|s| match s {
                    Slot::Newest => None,
                    Slot::Kept(k) => Some((self.open.kept[k].0, self.open.kept[k].1.as_slice())),
                })
                .collect();
            slots.push((self.open.newest_index, &self.open.newest));
            slots.sort_by_key(|s| s.0);
            slots.dedup_by_key(|s| s.0);
            out.extend(slots.into_iter().map(|s| s.1));
        }
        out
    }

    /// Column `c` of the kept rows.
    pub fn column(&self, c: usize) -> Vec<f64> {
        self.rows().into_iter().map(|r| r[c]).collect()
    }
}

/// The points of `points` a plot `pixels` wide over `x_range` needs: for each run of
/// consecutive points that fall into one pixel column, the first, the lowest, the highest and
/// the last, in their original order. Non-finite points are dropped (they cannot be drawn).
///
/// # Examples
/// ```
/// use voidlab::report::decimate::min_max_per_column;
/// // a million-point sine with one spike
/// let mut pts: Vec<(f64, f64)> = (0..1_000_000)
///     .map(|i| (i as f64, (i as f64 * 1e-4).sin()))
///     .collect();
/// pts[500_123].1 = 10.0;
/// let kept = min_max_per_column(&pts, 800, (0.0, 1e6));
/// assert!(kept.len() <= 4 * 800 + 4);
/// assert!(kept.contains(&(500_123.0, 10.0)));
/// ```
pub fn min_max_per_column(
    points: &[(f64, f64)],
    pixels: usize,
    x_range: (f64, f64),
) -> Vec<(f64, f64)> {
    let (x0, x1) = x_range;
    let span = x1 - x0;
    let pixels = pixels.max(1);
    let column = |x: f64| -> i64 {
        if span > 0.0 && span.is_finite() {
            ((x - x0) / span * pixels as f64).floor() as i64
        } else {
            0
        }
    };
    let mut out = Vec::with_capacity(points.len().min(4 * pixels + 4));
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut current = None;
    let flush = |run: &mut Vec<(f64, f64)>, out: &mut Vec<(f64, f64)>| {
        if run.is_empty() {
            return;
        }
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in run.iter().enumerate() {
            if p.1 < run[lo].1 {
                lo = i;
            }
            if p.1 > run[hi].1 {
                hi = i;
            }
        }
        let mut idx = [0, lo, hi, run.len() - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(run[i]);
                last = i;
            }
        }
        run.clear();
    };
    for &p in points {
        if !(p.0.is_finite() && p.1.is_finite()) {
            continue;
        }
        let c = column(p.0);
        if current != Some(c) {
            flush(&mut run, &mut out);
            current = Some(c);
        }
        run.push(p);
    }
    flush(&mut run, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_decimator_works() {
        let n = 1_000_003;
        let mut d = RowDecimator::new(3, 256);
        let (mut max1, mut min2) = (f64::MIN, f64::MAX);
        for i in 0..n {
            let t = i as f64;
            let spike = if i == 777_777 { 100.0 } else { 0.0 };
            let dip = if i == 123_457 { -50.0 } else { 0.0 };
            let row = [t, (t * 1e-3).sin() + spike, (t * 1e-4).cos() + dip];
            max1 = max1.max(row[1]);
            min2 = min2.min(row[2]);
            d.push(&row);
        }
        assert_eq!(d.rows_seen(), n);
        let kept: Vec<&[f64]> = d.rows();
        // bounded: at most 2·256 blocks of at most 2 + 2·3 rows, plus the open block's
        // candidates, however long the run
        assert!(kept.len() <= 512 * 8 + 8, "{}", kept.len());
        // in order, first and last kept, spikes of every column kept
        assert!(kept.windows(2).all(|w| w[0][0] < w[1][0]));
        assert_eq!(kept[0][0], 0.0);
        assert_eq!(kept.last().unwrap()[0], (n - 1) as f64);
        assert!(kept.iter().any(|r| r[1] > 99.0));
        assert!(kept.iter().any(|r| r[2] < -49.0));
        // every column's global extremes survive
        assert_eq!(d.column(1).into_iter().fold(f64::MIN, f64::max), max1);
        assert_eq!(d.column(2).into_iter().fold(f64::MAX, f64::min), min2);
    }

    #[test]
    fn min_max_per_column_works() {
        // min and max of every pixel column survive, in order
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i % 100 == 37 { -5.0 } else { (i % 7) as f64 }))
            .collect();
        let kept = min_max_per_column(&pts, 100, (0.0, 10_000.0));
        assert!(kept.len() <= 400);
        for c in 0..100 {
            let lo = c as f64 * 100.0;
            let col: Vec<f64> = kept
                .iter()
                .filter(|p| p.0 >= lo && p.0 < lo + 100.0)
                .map(|p| p.1)
                .collect();
            assert!(col.contains(&-5.0), "column {c}");
            assert!(col.contains(&6.0), "column {c}");
        }
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn min_max_per_column_handles_errors() {
        assert!(min_max_per_column(&[], 100, (0.0, 1.0)).is_empty());
        // non-finite points are dropped; a degenerate range keeps one column
        let kept = min_max_per_column(
            &[
                (0.0, 1.0),
                (f64::NAN, 2.0),
                (0.0, 3.0),
                (0.0, f64::INFINITY),
            ],
            100,
            (0.0, 0.0),
        );
        assert_eq!(kept, vec![(0.0, 1.0), (0.0, 3.0)]);
        // a path that comes back to a column starts a new run there (reversals stay drawn)
        let back = [(0.0, 0.0), (0.9, 1.0), (0.1, 2.0)];
        assert_eq!(min_max_per_column(&back, 2, (0.0, 1.0)).len(), 3);
    }
}
