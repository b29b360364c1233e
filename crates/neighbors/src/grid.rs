//! Grid geometry and the per-set bucket table built by counting sort.

use crate::error::SearchError;
use crate::points::{first_non_finite, TEST_BLOCK};
use glam::Vec3;
use rayon::prelude::*;

mod near;

/// Cells per search radius along an axis. One: cells a radius wide, up to 9 rows of 3 cells
/// per query. The code takes any value: with 2 (half-radius cells, up to 25 rows of 5, about
/// half the candidates) the neighbour bench was 2–12 % faster, but whole steps were slower
/// (box-drop's full second 13.1 against 10.6 ms a step, the whole coupled step bench
/// 13.8/58.8/266 against 11.5/48.5/241 ms at 10k/100k/500k, 2 threads, 2026-12-15): more rows
/// and sparser cells cost more than the candidates saved once the fluid is disordered.
const CELLS_PER_RADIUS: i64 = 1;

/// Cell edge = radius × (1 + this) / [`CELLS_PER_RADIUS`]. The margin absorbs the rounding of
/// the cell assignment, so a pair closer than the radius in `f32` arithmetic always lies within
/// [`CELLS_PER_RADIUS`] cells of each other along each axis.
const CELL_MARGIN: f64 = 1e-4;

/// A neighbour cell is skipped when the point's squared distance to it, in cell units, is at
/// least this. The radius is `CELLS_PER_RADIUS / (1 + CELL_MARGIN)` cells, and the threshold
/// is (1 + 10⁻⁵)² times its square: a margin far above the `f32` rounding of the distance
/// test, so no pair closer than the radius is skipped.
const SKIP_THRESHOLD2: f32 = {
    let r = (CELLS_PER_RADIUS as f64) * (1.0 + 1e-5) / (1.0 + CELL_MARGIN);
    (r * r) as f32
};

/// Largest number of cells along an axis (2⁵²): cell coordinates stay exact in `f64`.
const MAX_CELLS_PER_AXIS: f64 = 4_503_599_627_370_496.0;

/// The shared cell geometry of one update: cells on a lattice through the world origin,
/// covering the bounding box.
#[derive(Debug, Clone, Default)]
pub(crate) struct GridGeometry {
    origin: [f64; 3],
    inv_cell: f64,
    /// Cells along x, y, z (each ≥ 1).
    dims: [i64; 3],
    /// `dims` multiplied out, if it fits in `u64`.
    total_cells: Option<u64>,
    /// The search radius squared (m²), in the `f32` the distance test uses.
    radius2: f32,
}

impl GridGeometry {
    /// The geometry enclosing all sets; fails on non-finite positions or an extent too large
    /// for the radius.
    pub(crate) fn enclosing(sets: &[&[Vec3]], radius: f32) -> Result<Self, SearchError> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for (set, positions) in sets.iter().enumerate() {
            if let Some(index) = first_non_finite(positions) {
                return Err(SearchError::NonFinitePosition {
                    set,
                    index,
                    position: positions[index].to_array(),
                });
            }
            let (l, h) = positions
                .par_iter()
                .fold(
                    || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                    |(l, h), &p| (l.min(p), h.max(p)),
                )
                .reduce(
                    || (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                    |a, b| (a.0.min(b.0), a.1.max(b.1)),
                );
            lo = lo.min(l);
            hi = hi.max(h);
        }
        if lo.x > hi.x {
            // No particles at all.
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        let cell = f64::from(radius) * (1.0 + CELL_MARGIN) / CELLS_PER_RADIUS as f64;
        let inv_cell = 1.0 / cell;
        let mut dims = [1i64; 3];
        let mut origin = [0.0f64; 3];
        let mut total: Option<u64> = Some(1);
        for k in 0..3 {
            let extent = f64::from(hi[k]) - f64::from(lo[k]);
            if (extent * inv_cell).floor() + 2.0 >= MAX_CELLS_PER_AXIS {
                return Err(SearchError::DomainTooLarge { extent, radius });
            }
            if (f64::from(lo[k]) * inv_cell).abs() >= MAX_CELLS_PER_AXIS {
                return Err(SearchError::DomainTooLarge {
                    extent: f64::from(lo[k]).abs(),
                    radius,
                });
            }
            // The origin snapped down to a whole number of cells: cell faces then lie on one
            // fixed lattice, whatever the bounding box, so point sets binned at different
            // times (or by `cell_order_of`) share them.
            origin[k] = ((f64::from(lo[k]) * inv_cell).floor() * cell).min(f64::from(lo[k]));
            let cells = ((f64::from(hi[k]) - origin[k]) * inv_cell).floor() + 1.0;
            dims[k] = cells as i64;
            total = total.and_then(|t| t.checked_mul(dims[k] as u64));
        }
        Ok(Self {
            origin,
            inv_cell,
            dims,
            total_cells: total,
            radius2: radius * radius,
        })
    }

    /// Integer cell coordinates of a point and its position inside the cell, in `[0, 1)³`.
    #[inline(always)]
    pub(crate) fn locate(&self, p: Vec3) -> ([i64; 3], [f32; 3]) {
        let u = self.cell_units(p);
        let c = [
            floor_non_negative(u[0]),
            floor_non_negative(u[1]),
            floor_non_negative(u[2]),
        ];
        (
            [c[0] as i64, c[1] as i64, c[2] as i64],
            [
                (u[0] - c[0]) as f32,
                (u[1] - c[1]) as f32,
                (u[2] - c[2]) as f32,
            ],
        )
    }

    /// Fills `query` for the point `p`: its cell and the rows of cells within reach of a
    /// sphere of one radius around it, each trimmed in x to the cells the sphere reaches.
    /// Cells of a row in x are adjacent in dense bucket order, so a row is one range.
    #[inline]
    pub(crate) fn query_point(&self, p: Vec3, query: &mut QueryPoint) {
        const SPAN: usize = (2 * CELLS_PER_RADIUS + 1) as usize;
        let (c, f) = self.locate(p);
        query.cell = c;
        query.linear_cell = ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize;
        query.rows_len = 0;
        // Squared gap, in cell units, from the point to the cell at offset o per axis
        // (index o + R): the distance to the near face of that cell.
        let gap2 = |k: usize| {
            let mut gaps = [0.0f32; SPAN];
            for (slot, gap) in gaps.iter_mut().enumerate() {
                let o = slot as i64 - CELLS_PER_RADIUS;
                let d = match o.cmp(&0) {
                    std::cmp::Ordering::Less => f[k] + (-o - 1) as f32,
                    std::cmp::Ordering::Equal => 0.0,
                    std::cmp::Ordering::Greater => (o - 1) as f32 + (1.0 - f[k]),
                };
                *gap = d * d;
            }
            gaps
        };
        let (gx, gy, gz) = (gap2(0), gap2(1), gap2(2));
        let r = CELLS_PER_RADIUS;
        let dims = self.dims;
        for dz in -r..=r {
            let z = c[2] + dz;
            let gz2 = gz[(dz + r) as usize];
            if z < 0 || z >= dims[2] || gz2 >= SKIP_THRESHOLD2 {
                continue;
            }
            for dy in -r..=r {
                let y = c[1] + dy;
                let gyz = gz2 + gy[(dy + r) as usize];
                if y < 0 || y >= dims[1] || gyz >= SKIP_THRESHOLD2 {
                    continue;
                }
                let mut x0 = c[0];
                while x0 > 0
                    && c[0] - x0 < r
                    && gyz + gx[(x0 - 1 - c[0] + r) as usize] < SKIP_THRESHOLD2
                {
                    x0 -= 1;
                }
                let mut x1 = c[0];
                while x1 + 1 < dims[0]
                    && x1 - c[0] < r
                    && gyz + gx[(x1 + 1 - c[0] + r) as usize] < SKIP_THRESHOLD2
                {
                    x1 += 1;
                }
                let row = (z * dims[1] + y) * dims[0];
                query.rows[query.rows_len] = ((row + x0) as usize, (row + x1 + 1) as usize);
                query.rows_len += 1;
            }
        }
    }

    /// The same cells with a search radius of `radius` (m), at most the one they were made
    /// for: the rows [`query_point`](Self::query_point) gives still cover the smaller sphere,
    /// and the distance test is the new radius's.
    pub(crate) fn with_radius(&self, radius: f32) -> Self {
        Self {
            radius2: radius * radius,
            ..self.clone()
        }
    }

    /// True when `other` bins points into the same cells.
    pub(crate) fn same_cells(&self, other: &Self) -> bool {
        self.origin == other.origin
            && self.inv_cell == other.inv_cell
            && self.dims == other.dims
            && self.radius2 == other.radius2
    }

    /// Whether `p` lies inside the grid's cells (its bounding box, snapped out to whole
    /// cells), where [`query_point`](Self::query_point) may be asked about it.
    pub(crate) fn covers(&self, p: Vec3) -> bool {
        let u = self.cell_units(p);
        (0..3).all(|k| u[k] >= 0.0 && u[k] < self.dims[k] as f64)
    }

    /// `p`'s coordinates from the origin, in cells (exact in `f64`).
    #[inline(always)]
    fn cell_units(&self, p: Vec3) -> [f64; 3] {
        [
            (f64::from(p.x) - self.origin[0]) * self.inv_cell,
            (f64::from(p.y) - self.origin[1]) * self.inv_cell,
            (f64::from(p.z) - self.origin[2]) * self.inv_cell,
        ]
    }

    /// Integer cell coordinates of a point.
    #[inline(always)]
    pub(crate) fn cell_of(&self, p: Vec3) -> [i64; 3] {
        self.cell_units(p).map(|u| floor_non_negative(u) as i64)
    }
}

/// `⌊u⌋` for `u ≥ 0` (every point lies inside the grid's bounding box, so its coordinates
/// relative to the origin are never negative): truncation, which baseline x86-64 does in one
/// instruction where `f64::floor` is a library call.
#[inline(always)]
fn floor_non_negative(u: f64) -> f64 {
    debug_assert!(u >= 0.0, "point below the grid origin: {u}");
    (u as i64) as f64
}

/// The coarse cell (one radius wide) holding a fine cell, which hashed mode works with.
#[inline(always)]
fn coarse(c: [i64; 3]) -> [i64; 3] {
    [
        c[0] / CELLS_PER_RADIUS,
        c[1] / CELLS_PER_RADIUS,
        c[2] / CELLS_PER_RADIUS,
    ]
}

/// How a set maps cells to buckets.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
enum Mode {
    /// One bucket per cell of the bounding box, x fastest (bucket = linear cell index).
    #[default]
    Dense,
    /// Coarse cells (one radius wide, [`CELLS_PER_RADIUS`]³ fine cells) folded into a
    /// power-of-two table by a spatial hash (sparse clouds).
    Hashed { mask: u64 },
}

/// A set's particles sorted by bucket, with bucket start offsets.
#[derive(Debug, Default)]
pub(crate) struct BucketTable {
    mode: Mode,
    /// `starts[b]..starts[b + 1]` is bucket `b` in the sorted arrays.
    starts: Vec<u32>,
    sorted_index: Vec<u32>,
    /// The sorted points' coordinates by axis (x, y, z), so the scan loads four candidates'
    /// coordinates as one lane each.
    sorted_xyz: [Vec<f32>; 3],
    /// `sorted_rank[i]`: where particle `i` lies in the sorted arrays (the inverse of
    /// `sorted_index`).
    sorted_rank: Vec<u32>,
    buckets: Vec<u32>,
    /// Whether the set is stored in cell order in a dense table: the stable sort then keeps
    /// every particle in place (`sorted_index[k] = k`), and a gather, which visits the cells
    /// in ascending order, finds its neighbours in ascending order.
    in_cell_order: bool,
    /// Dense mode, once [`mark_near`](Self::mark_near) ran: `near[c]` says whether any
    /// particle lies in the cells a query from cell `c` can reach (within [`CELLS_PER_RADIUS`]
    /// cells along each axis), so that a query far from the set (a fluid particle far from
    /// every wall) skips its gather. Empty otherwise.
    near: Vec<bool>,
}

/// Most fine-cell rows a dense query scans.
const ROWS: usize = ((2 * CELLS_PER_RADIUS + 1) * (2 * CELLS_PER_RADIUS + 1)) as usize;

/// Per-task memo of the hashed bucket ranges around the last queried coarse cell.
#[derive(Debug, Default)]
pub(crate) struct QueryScratch {
    /// The coarse cell whose ranges are memoised (hashed mode only).
    cell: Option<[i64; 3]>,
    /// The table they are ranges of, by address: a memo shared between tables refills
    /// when the table changes instead of handing one table's ranges to another.
    table: usize,
    ranges: [(u32, u32); 27],
    len: usize,
}

/// One query point's cell and the rows of fine cells its search sphere can reach: the same
/// for every target set (they share the geometry), so computed once per point.
#[derive(Debug)]
pub(crate) struct QueryPoint {
    cell: [i64; 3],
    /// `cell` as a linear cell index (dense order: x fastest, then y, then z).
    linear_cell: usize,
    /// `(first cell, one past the last cell)` of each reachable row, as linear cell indices.
    rows: [(usize, usize); ROWS],
    rows_len: usize,
}

impl Default for QueryPoint {
    fn default() -> Self {
        Self {
            cell: [0; 3],
            linear_cell: 0,
            rows: [(0, 0); ROWS],
            rows_len: 0,
        }
    }
}

impl QueryScratch {
    #[inline]
    fn push(&mut self, start: u32, end: u32) {
        if start >= end {
            return;
        }
        if self.len > 0 && self.ranges[self.len - 1].1 == start {
            self.ranges[self.len - 1].1 = end;
        } else {
            self.ranges[self.len] = (start, end);
            self.len += 1;
        }
    }
}

#[inline(always)]
fn spatial_hash(c: [i64; 3]) -> u64 {
    (c[0] as u64).wrapping_mul(73_856_093)
        ^ (c[1] as u64).wrapping_mul(19_349_663)
        ^ (c[2] as u64).wrapping_mul(83_492_791)
}

#[inline(always)]
fn bucket_of(mode: Mode, g: &GridGeometry, c: [i64; 3]) -> u32 {
    match mode {
        Mode::Dense => ((c[2] * g.dims[1] + c[1]) * g.dims[0] + c[0]) as u32,
        Mode::Hashed { mask } => (spatial_hash(coarse(c)) & mask) as u32,
    }
}

/// Largest hashed table: bucket numbers must fit in `u32`.
const MAX_HASHED_TABLE: usize = 1 << 31;

/// The bucket mode of a table of `n` points in `g`, and its number of buckets: dense while
/// the grid has at most about four cells per point, hashed beyond.
fn table_mode(g: &GridGeometry, n: usize) -> (Mode, usize) {
    let dense_limit = (4 * n as u64 + 4096).min(u64::from(u32::MAX) - 1);
    match g.total_cells {
        Some(total) if total <= dense_limit => (Mode::Dense, total as usize),
        _ => {
            let size = (2 * n).max(1024).next_power_of_two().min(MAX_HASHED_TABLE);
            (
                Mode::Hashed {
                    mask: size as u64 - 1,
                },
                size,
            )
        }
    }
}

/// `buckets[i]` = the bucket of `positions[i]`, in parallel.
fn fill_buckets(mode: Mode, g: &GridGeometry, positions: &[Vec3], buckets: &mut Vec<u32>) {
    buckets.resize(positions.len(), 0);
    buckets
        .par_iter_mut()
        .zip(positions.par_iter())
        .for_each(|(b, &p)| *b = bucket_of(mode, g, g.cell_of(p)));
}

/// Whether `buckets` never decrease, tested in parallel blocks.
fn ascending(buckets: &[u32]) -> bool {
    buckets
        .par_chunks(TEST_BLOCK)
        .enumerate()
        .all(|(c, block)| {
            let before = if c == 0 {
                0
            } else {
                buckets[c * TEST_BLOCK - 1]
            };
            block
                .iter()
                .fold((true, before), |(ordered, last), &b| {
                    (ordered & (b >= last), b)
                })
                .0
        })
}

/// The order (new → old) a [`BucketTable`] of `positions` in `g` would sort them into, without
/// the table: the identity when they are already in it, else a stable counting sort of the
/// indices alone.
pub(crate) fn bucket_order(g: &GridGeometry, positions: &[Vec3]) -> Vec<u32> {
    let n = positions.len();
    let (mode, table_len) = table_mode(g, n);
    let mut buckets = Vec::new();
    fill_buckets(mode, g, positions, &mut buckets);
    if ascending(&buckets) {
        return (0..n as u32).into_par_iter().collect();
    }
    let mut order = vec![0u32; n];
    counting_sort(&buckets, table_len, &mut Vec::new(), |i, slot| {
        order[slot] = i as u32
    });
    order
}

/// A stable counting sort of the indices by `buckets` into `table_len` buckets: counts, an
/// inclusive prefix sum (the bucket ends), then a reverse scatter that calls `place(i, slot)`
/// for each index `i` with its sorted slot, decrementing each end down to its bucket's start.
/// Leaves `starts` (resized to `table_len + 1`) with each bucket's start and `n` last.
#[inline(always)]
fn counting_sort(
    buckets: &[u32],
    table_len: usize,
    starts: &mut Vec<u32>,
    mut place: impl FnMut(usize, usize),
) {
    starts.clear();
    starts.resize(table_len + 1, 0);
    for &b in buckets {
        starts[b as usize] += 1;
    }
    let mut running = 0u32;
    for s in starts.iter_mut() {
        running += *s;
        *s = running;
    }
    for (i, &b) in buckets.iter().enumerate().rev() {
        let start = &mut starts[b as usize];
        *start -= 1;
        place(i, *start as usize);
    }
    starts[table_len] = buckets.len() as u32;
}

impl BucketTable {
    /// Original indices in bucket order (the cell-order permutation, new → old).
    pub(crate) fn sorted_indices(&self) -> &[u32] {
        &self.sorted_index
    }

    /// True when `positions` are exactly the points binned last time (a static set, such as
    /// walls), so a rebuild in the same geometry would change nothing.
    pub(crate) fn holds(&self, positions: &[Vec3]) -> bool {
        let [xs, ys, zs] = &self.sorted_xyz;
        // Whole blocks without branches: a per-position parallel test cost several times as
        // much.
        positions.len() == self.sorted_index.len()
            && self
                .sorted_index
                .par_chunks(TEST_BLOCK)
                .enumerate()
                .all(|(c, ids)| {
                    let base = c * TEST_BLOCK;
                    ids.iter().enumerate().fold(true, |same, (k, &i)| {
                        let k = base + k;
                        same & (positions[i as usize] == Vec3::new(xs[k], ys[k], zs[k]))
                    })
                })
    }

    /// Bins `positions` (already checked finite and inside `g`): by counting sort, or, when
    /// they are already in the dense table's cell order, by parallel passes.
    pub(crate) fn rebuild(&mut self, g: &GridGeometry, positions: &[Vec3]) {
        let (mode, table_len) = table_mode(g, positions.len());
        self.mode = mode;
        let mut buckets = std::mem::take(&mut self.buckets);
        fill_buckets(mode, g, positions, &mut buckets);
        // Positions already in cell order (a run that reorders before it searches) need no
        // sort: the bucket starts and the identity come out of parallel passes, the same
        // table the counting sort would build.
        let ordered = mode == Mode::Dense && ascending(&buckets);
        if ordered {
            self.rebuild_in_order(&buckets, positions, table_len);
        } else {
            self.rebuild_by_counting(&buckets, positions, table_len);
        }
        self.buckets = buckets;
        self.near.clear();
    }

    /// The table of `positions` in `buckets` by a stable [`counting_sort`].
    fn rebuild_by_counting(&mut self, buckets: &[u32], positions: &[Vec3], table_len: usize) {
        let n = positions.len();
        self.in_cell_order = false;
        self.sorted_index.resize(n, 0);
        for axis in &mut self.sorted_xyz {
            axis.resize(n, 0.0);
        }
        self.sorted_rank.resize(n, 0);
        let [xs, ys, zs] = &mut self.sorted_xyz;
        let (sorted_index, sorted_rank) = (&mut self.sorted_index, &mut self.sorted_rank);
        counting_sort(buckets, table_len, &mut self.starts, |i, slot| {
            sorted_index[slot] = i as u32;
            sorted_rank[i] = slot as u32;
            let p = positions[i];
            (xs[slot], ys[slot], zs[slot]) = (p.x, p.y, p.z);
        });
    }

    /// The dense table of `positions` whose `buckets` are ascending: each bucket's start is
    /// the first position at or past it (a search per block of buckets, then a merge), and
    /// the sorted arrays are the positions themselves.
    fn rebuild_in_order(&mut self, buckets: &[u32], positions: &[Vec3], table_len: usize) {
        let n = positions.len();
        self.in_cell_order = true;
        self.starts.resize(table_len + 1, 0);
        self.starts
            .par_chunks_mut(TEST_BLOCK)
            .enumerate()
            .for_each(|(c, starts)| {
                let first = (c * TEST_BLOCK) as u32;
                let mut k = buckets.partition_point(|&b| b < first);
                for (bucket, start) in (first..).zip(starts.iter_mut()) {
                    while k < n && buckets[k] < bucket {
                        k += 1;
                    }
                    *start = k as u32;
                }
            });
        self.sorted_index.resize(n, 0);
        self.sorted_rank.resize(n, 0);
        self.sorted_index
            .par_iter_mut()
            .zip(self.sorted_rank.par_iter_mut())
            .enumerate()
            .for_each(|(i, (index, rank))| (*index, *rank) = (i as u32, i as u32));
        for (k, axis) in self.sorted_xyz.iter_mut().enumerate() {
            axis.resize(n, 0.0);
            axis.par_iter_mut()
                .zip(positions.par_iter())
                .for_each(|(x, p)| *x = p[k]);
        }
    }

    /// Hashed mode: the deduplicated buckets of all 27 coarse cells around coarse cell `c`.
    fn fill_hashed_ranges(&self, c: [i64; 3], scratch: &mut QueryScratch) {
        scratch.len = 0;
        let Mode::Hashed { mask } = self.mode else {
            return;
        };
        let mut buckets = [0u32; 27];
        let mut k = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    buckets[k] = (spatial_hash([c[0] + dx, c[1] + dy, c[2] + dz]) & mask) as u32;
                    k += 1;
                }
            }
        }
        buckets.sort_unstable();
        let mut last = None;
        for &b in &buckets {
            if last == Some(b) {
                continue;
            }
            last = Some(b);
            let b = b as usize;
            scratch.push(self.starts[b], self.starts[b + 1]);
        }
    }

    /// Appends the original indices of this set's particles with `|p − q|² < radius²` to
    /// `out[*used..]`, advancing `used` (bucket order; ascending when the set is stored in cell
    /// order), except particle `skip` (the query itself in a self-search, else `u32::MAX`).
    /// `query` is `p`'s cell and reachable rows ([`GridGeometry::query_point`]). `out` is grown
    /// as needed; entries past `used` are scratch. The append is branch-free: every candidate
    /// is written and the cursor advances only for hits.
    /// `range_scan` is the distance test of one candidate range (the four-lane `scan4::four_lane_range_scan` or a
    /// wider one).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn gather<S: RangeScan>(
        &self,
        g: &GridGeometry,
        p: Vec3,
        query: &QueryPoint,
        skip: u32,
        scratch: &mut QueryScratch,
        out: &mut Vec<u32>,
        used: &mut usize,
        range_scan: &S,
    ) {
        match self.mode {
            Mode::Dense => {
                let starts = &self.starts;
                let ranges = query.rows[..query.rows_len]
                    .iter()
                    .map(|&(first, last)| (starts[first] as usize, starts[last] as usize));
                self.scan(g, p, ranges, skip, out, used, range_scan);
            }
            Mode::Hashed { .. } => {
                let c = coarse(query.cell);
                let table = std::ptr::from_ref(self) as usize;
                if scratch.cell != Some(c) || scratch.table != table {
                    self.fill_hashed_ranges(c, scratch);
                    scratch.cell = Some(c);
                    scratch.table = table;
                }
                let ranges = scratch.ranges[..scratch.len]
                    .iter()
                    .map(|&(s, e)| (s as usize, e as usize));
                self.scan(g, p, ranges, skip, out, used, range_scan);
            }
        }
    }

    /// Sorts `found`, one query's gather from this table, into ascending order, unless the
    /// table's set is stored in cell order (then [`gather`](Self::gather) and
    /// [`gather_forward`](Self::gather_forward) give ascending indices already) or it happens
    /// to be.
    #[inline]
    pub(crate) fn sort_gathered(&self, found: &mut [u32]) {
        if !self.in_cell_order && !found.is_sorted() {
            found.sort_unstable();
        }
    }

    /// Whether the table is one bucket per cell (so [`gather_forward`](Self::gather_forward)
    /// applies).
    pub(crate) fn is_dense(&self) -> bool {
        self.mode == Mode::Dense
    }

    /// Like [`gather`](Self::gather) in a self-search of a dense table, but only the half of
    /// the candidates after particle `i` in bucket order (its own cell's later particles and
    /// the rows of later cells): each pair is found once, by the particle that sorts first,
    /// and [`NeighborList::symmetrize_from`](crate::list::NeighborList) adds the other half.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn gather_forward<S: RangeScan>(
        &self,
        g: &GridGeometry,
        p: Vec3,
        i: u32,
        query: &QueryPoint,
        out: &mut Vec<u32>,
        used: &mut usize,
        range_scan: &S,
    ) {
        debug_assert!(self.is_dense());
        let starts = &self.starts;
        let own = query.linear_cell;
        let after_self = self.sorted_rank[i as usize] as usize + 1;
        let ranges = query.rows[..query.rows_len]
            .iter()
            .filter(move |&&(_, last)| last > own)
            .map(move |&(first, last)| {
                let start = if first <= own {
                    after_self
                } else {
                    starts[first] as usize
                };
                (start, starts[last] as usize)
            });
        self.scan(g, p, ranges, u32::MAX, out, used, range_scan);
    }

    /// The distance test over candidate ranges of the sorted arrays.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan<S: RangeScan>(
        &self,
        g: &GridGeometry,
        p: Vec3,
        ranges: impl Iterator<Item = (usize, usize)> + Clone,
        skip: u32,
        out: &mut Vec<u32>,
        used: &mut usize,
        range_scan: &S,
    ) {
        // The non-empty ranges (at most 27: a hashed query's coarse cells), then their total.
        let mut kept = [(0usize, 0usize); MAX_RANGES];
        let mut count = 0;
        for (start, end) in ranges {
            kept[count] = (start, end);
            count += usize::from(end > start);
        }
        let kept = &kept[..count];
        let candidates: usize = kept.iter().map(|&(s, e)| e - s).sum();
        if out.len() < *used + candidates + SCAN_SLACK {
            out.resize(2 * (*used + candidates) + SCAN_SLACK, 0);
        }
        let [xs, ys, zs] = &self.sorted_xyz;
        let query = RangeQuery {
            p,
            radius2: g.radius2,
            skip,
            xyz: [xs, ys, zs],
            ids: &self.sorted_index,
        };
        *used += range_scan(
            &query,
            kept,
            &mut out[*used..*used + candidates + SCAN_SLACK],
        );
    }
}

/// Most candidate ranges of one query: a hashed query's 27 coarse cells (a dense one has
/// at most [`ROWS`] rows).
const MAX_RANGES: usize = 27;

/// Entries a range scan may write past its returned end (scratch the caller provides).
pub(crate) const SCAN_SLACK: usize = 16;

/// One query point against one table: what a range scan reads.
#[derive(Clone, Copy)]
pub(crate) struct RangeQuery<'a> {
    /// The query point.
    pub(crate) p: Vec3,
    /// The squared search radius, in the `f32` of the distance test.
    pub(crate) radius2: f32,
    /// The index never kept (the query itself in a self-search, else `u32::MAX`).
    pub(crate) skip: u32,
    /// The table's sorted coordinates by axis and original indices, whole.
    pub(crate) xyz: [&'a [f32]; 3],
    pub(crate) ids: &'a [u32],
}

/// The distance test of one query's candidate ranges: writes the indices of the candidates
/// of `ranges` (of the query's sorted arrays, in order) closer than the radius (and not
/// `skip`) to `room` from 0 on, in order, and returns how many; it may write up to
/// [`SCAN_SLACK`] entries past them. The four-lane `scan4::four_lane_range_scan`, or a wider one the caller
/// picked for the processor.
pub(crate) trait RangeScan:
    Fn(&RangeQuery<'_>, &[(usize, usize)], &mut [u32]) -> usize
{
}

impl<F: Fn(&RangeQuery<'_>, &[(usize, usize)], &mut [u32]) -> usize> RangeScan for F {}

#[cfg(test)]
mod table_tests {
    use super::*;

    /// `n` points spread over a cube `extent` wide by three irrational strides.
    fn scattered(n: usize, extent: f32) -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                let t = k as f32;
                Vec3::new(
                    (t * 0.618_034).fract(),
                    (t * 0.414_214).fract(),
                    (t * 0.732_051).fract(),
                ) * extent
            })
            .collect()
    }

    /// `points` in the order `table` sorted them into.
    fn in_table_order(table: &BucketTable, points: &[Vec3]) -> Vec<Vec3> {
        table
            .sorted_indices()
            .iter()
            .map(|&i| points[i as usize])
            .collect()
    }

    #[test]
    fn a_table_knows_when_its_set_is_in_cell_order() {
        // A 10 × 10 × 5 lattice of spacing 0.05 m, stored in a scrambled order.
        let points: Vec<Vec3> = (0..500)
            .map(|k| {
                let k = (k * 7) % 500;
                Vec3::new((k % 10) as f32, (k / 10 % 10) as f32, (k / 100) as f32) * 0.05
            })
            .collect();
        let g = GridGeometry::enclosing(&[&points], 0.1).unwrap();
        let mut table = BucketTable::default();
        table.rebuild(&g, &points);
        assert!(!table.in_cell_order);
        let sorted = in_table_order(&table, &points);
        table.rebuild(&g, &sorted);
        assert!(table.in_cell_order);
        assert!(table
            .sorted_indices()
            .iter()
            .enumerate()
            .all(|(k, &i)| k == i as usize));
    }

    #[test]
    fn the_in_order_table_is_the_counting_sorts_table() {
        // 3,000 scattered points in a 2 m cube at a 0.1 m radius: 8,000 cells, many empty,
        // more than one block of buckets and of positions.
        let points = scattered(3000, 2.0);
        let g = GridGeometry::enclosing(&[&points], 0.1).unwrap();
        let mut table = BucketTable::default();
        table.rebuild(&g, &points);
        assert!(!table.in_cell_order && table.mode == Mode::Dense);
        let sorted = in_table_order(&table, &points);
        table.rebuild(&g, &sorted);
        assert!(table.in_cell_order);
        let mut counted = BucketTable {
            mode: table.mode,
            ..BucketTable::default()
        };
        counted.rebuild_by_counting(&table.buckets, &sorted, table.starts.len() - 1);
        assert!(table.starts.len() > TEST_BLOCK);
        assert_eq!(table.starts, counted.starts);
        assert_eq!(table.sorted_index, counted.sorted_index);
        assert_eq!(table.sorted_rank, counted.sorted_rank);
        assert_eq!(table.sorted_xyz, counted.sorted_xyz);
    }

    #[test]
    fn the_bucket_order_is_the_tables_order() {
        // Dense (8,000 cells for 3,000 points) and hashed (a 100 m cube at 0.1 m).
        for (points, mode_is_dense) in
            [(scattered(3000, 2.0), true), (scattered(500, 100.0), false)]
        {
            let g = GridGeometry::enclosing(&[&points], 0.1).unwrap();
            let mut table = BucketTable::default();
            table.rebuild(&g, &points);
            assert_eq!(table.mode == Mode::Dense, mode_is_dense);
            assert_eq!(bucket_order(&g, &points), table.sorted_indices());
            // In that order already: the identity, both ways.
            let sorted = in_table_order(&table, &points);
            table.rebuild(&g, &sorted);
            let identity: Vec<u32> = (0..points.len() as u32).collect();
            assert_eq!(table.sorted_indices(), identity);
            assert_eq!(bucket_order(&g, &sorted), identity);
        }
    }
}
