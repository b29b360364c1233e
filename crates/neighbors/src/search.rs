//! [`NeighborSearch`]: point sets, pair filters, the Verlet skin and the queries.

use crate::chunks::{ChunkBuffer, ChunkSet, CHUNK};
use crate::error::SearchError;
use crate::filter::PairFilter;
use crate::grid::{BucketTable, GridGeometry, RangeQuery, RangeScan};
use crate::list::NeighborList;
use crate::permutation::Permutation;
use glam::Vec3;
use rayon::prelude::*;

mod refresh;

/// Handle of a point set registered with [`NeighborSearch::add_set`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SetId(pub(crate) usize);

impl SetId {
    /// The set's position in the slice given to [`NeighborSearch::update`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// Hashed-mode memo slots per query task: one per directly searched target up to this many;
/// further targets share the last slot (correct, only less memoised).
const MAX_DIRECT_TARGETS: usize = 8;

#[derive(Debug, Default)]
struct PointSet {
    len: usize,
    /// Whether `table` holds a binning of this set's points.
    binned: bool,
    filter: Option<PairFilter>,
    table: BucketTable,
}

/// Multi-set uniform-grid neighbour search. See the crate documentation.
#[derive(Debug)]
pub struct NeighborSearch {
    radius: f32,
    sets: Vec<PointSet>,
    /// `searches[query * n_sets + target]`
    searches: Vec<bool>,
    /// `lists[query * n_sets + target]`, valid where `searches` is set after an update.
    lists: Vec<NeighborList>,
    updated: bool,
    geometry: GridGeometry,
    chunks: Vec<ChunkSet>,
    /// Scratch: the targets one query set searches directly in an update.
    direct: Vec<usize>,
    /// Scratch: where each chunk's pairs begin in a list being assembled.
    chunk_starts: Vec<usize>,
    /// Scratch of a half self-search: the pairs found once.
    half_scratch: NeighborList,
    /// Whether a plain self-search of a dense table finds each pair once and completes the
    /// lists by symmetry ([`half_self_scan_pays`]); the lists are the same either way.
    pub(crate) half_self_scan: bool,
    /// Verlet skin (m): extra search distance of the reused candidate lists; 0 disables them.
    skin: f32,
    /// `candidates[query * n_sets + target]`: pairs closer than `radius + skin` at the last
    /// rebuild, for directly searched pairs (skin > 0 only).
    candidates: Vec<NeighborList>,
    /// Each set's positions at the last rebuild of the candidates.
    reference: Vec<Vec<Vec3>>,
    /// Whether `candidates` and `reference` describe the current sets, searches and filters.
    candidates_valid: bool,
    /// Updates and candidate rebuilds so far.
    counts: SearchCounts,
    /// One bit per skin update, newest lowest: whether it rescanned the grid.
    recent_rescans: u8,
    /// Updates left that scan without the skin, after it rescanned at most recent updates.
    plain_updates_left: u32,
    /// The plan [`next_update_scans`](Self::next_update_scans) chose for the next update.
    prepared: Option<Plan>,
    /// Per set, for a partial refresh: the particles that moved at least half the skin since
    /// the last scan, ascending.
    fast: Vec<Vec<u32>>,
    /// Per set: each particle's position in `fast`, or `u32::MAX` for a slow one.
    fast_slot: Vec<Vec<u32>>,
    /// Scratch of a refresh: for each particle, the fast ones whose fresh lists hold it.
    extras: NeighborList,
}

/// What an update with a valid skin does (chosen by `plan`, in `search/refresh.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plan {
    /// Every candidate list holds: filter them.
    Filter,
    /// Only a few particles moved too far: search them afresh, filter the rest.
    Refresh,
    /// Rebuild the candidates from a grid scan.
    Rescan,
}

/// With a skin, when at least this many of the last eight updates rescanned the grid, the
/// next [`PLAIN_UPDATES`] scan at the bare radius instead: a rescan at `radius + skin` plus
/// the filter costs about twice a bare scan, so past about half the updates the skin only
/// costs. Measured on the dam-break with IISPH (L/20, steps of up to 4 ms, skin 0.2 h): the
/// skin rescanned at 98 % of the updates, 3.8–4.4 ms of search a step before this rule,
/// 2.4–2.6 ms with it (the same lists: metrics.csv byte-identical). Box-drop with WCSPH
/// (rescans at 38 % of its steps) never triggers it; with four of eight instead it scanned at
/// 65 % of the steps and took 8.8–9.9 ms a step against 8.2–9.3.
const SKIN_RESCANS_OF_EIGHT: u32 = 6;

/// Updates without the skin once it stopped paying (see [`SKIN_RESCANS_OF_EIGHT`]).
const PLAIN_UPDATES: u32 = 32;

/// How many updates a [`NeighborSearch`] has done, and how many of them rebuilt the grid.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchCounts {
    /// Calls of [`NeighborSearch::update`] that succeeded.
    pub updates: u64,
    /// Updates that binned the points and scanned the grid; without a skin, every update.
    pub rebuilds: u64,
    /// Updates with a skin that searched afresh only the few particles that had moved half
    /// the skin or more, and filtered the other candidates (see
    /// [`NeighborSearch::set_skin`]).
    pub refreshes: u64,
}

impl NeighborSearch {
    /// A search for neighbours strictly closer than `radius` (m).
    pub fn new(radius: f32) -> Result<Self, SearchError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(SearchError::InvalidRadius(radius));
        }
        Ok(Self {
            radius,
            sets: Vec::new(),
            searches: Vec::new(),
            lists: Vec::new(),
            updated: false,
            geometry: GridGeometry::default(),
            chunks: Vec::new(),
            direct: Vec::new(),
            chunk_starts: Vec::new(),
            half_scratch: Default::default(),
            half_self_scan: half_self_scan_pays(),
            skin: 0.0,
            candidates: Vec::new(),
            reference: Vec::new(),
            candidates_valid: false,
            counts: SearchCounts::default(),
            recent_rescans: 0,
            plain_updates_left: 0,
            prepared: None,
            fast: Vec::new(),
            fast_slot: Vec::new(),
            extras: NeighborList::default(),
        })
    }

    /// Sets the Verlet skin (m): with `skin > 0`, an update scans the grid for pairs closer
    /// than `radius + skin` only when the two largest moves of any particles since the last
    /// such scan add up to the skin, and otherwise filters those candidates by the current
    /// distances. When they do add up to it but at most one particle in sixteen moved half
    /// the skin or more, and only self-searches and searches of static sets have such
    /// particles as targets, the update refreshes instead of scanning: those few are searched
    /// afresh at the bare radius and everyone else's candidates are filtered
    /// ([`SearchCounts::refreshes`]). The lists are exactly those of a search without a skin
    /// (the same pairs in the same order); only the cost changes: fewer grid scans, each with
    /// more candidates, plus a filter pass per update. When the skin rescanned at most of the recent updates
    /// (six of the last eight), the next 32 updates scan at the bare radius, and then the skin
    /// is tried again: the lists are the same either way. [`cell_order`](Self::cell_order)
    /// then reflects the binning of the last scan. `0` (the default) scans on every update.
    ///
    /// Fails unless `skin` is 0 or finite and at least 10⁻³ of the radius.
    pub fn set_skin(&mut self, skin: f32) -> Result<(), SearchError> {
        if !(skin == 0.0 || (skin.is_finite() && skin >= 1e-3 * self.radius)) {
            return Err(SearchError::InvalidSkin {
                skin,
                radius: self.radius,
            });
        }
        self.skin = skin;
        self.candidates_valid = false;
        self.updated = false;
        self.recent_rescans = 0;
        self.plain_updates_left = 0;
        Ok(())
    }

    /// The radius a grid scan searches: the radius plus the skin (m). Sorting a set by
    /// [`cell_order_of`] with it matches the scans' cells, so their lists come out ascending
    /// without sorting.
    pub fn scan_radius(&self) -> f32 {
        self.radius + self.skin
    }

    /// The Verlet skin in metres (0 when disabled).
    pub fn skin(&self) -> f32 {
        self.skin
    }

    /// Updates, grid rebuilds and partial refreshes done so far.
    pub fn counts(&self) -> SearchCounts {
        self.counts
    }

    /// The search radius in metres.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// Registers a new, empty point set. Its positions are the next slice given to
    /// [`update`](Self::update). A new set searches nothing until [`enable_search`](Self::enable_search).
    pub fn add_set(&mut self) -> SetId {
        let old = self.sets.len();
        let new = old + 1;
        let mut searches = vec![false; new * new];
        let mut lists: Vec<NeighborList> =
            (0..new * new).map(|_| NeighborList::default()).collect();
        for q in 0..old {
            for t in 0..old {
                searches[q * new + t] = self.searches[q * old + t];
                lists[q * new + t] = std::mem::take(&mut self.lists[q * old + t]);
            }
        }
        self.searches = searches;
        self.lists = lists;
        self.candidates = (0..new * new).map(|_| NeighborList::default()).collect();
        self.reference.push(Vec::new());
        self.fast.push(Vec::new());
        self.fast_slot.push(Vec::new());
        self.sets.push(PointSet::default());
        self.updated = false;
        self.candidates_valid = false;
        SetId(old)
    }

    /// Number of registered sets.
    pub fn set_count(&self) -> usize {
        self.sets.len()
    }

    fn check_set(&self, set: SetId) -> Result<(), SearchError> {
        if set.0 < self.sets.len() {
            Ok(())
        } else {
            Err(SearchError::UnknownSet(set.0))
        }
    }

    /// Makes `query` search each of `targets` (itself included, if listed) from the next update on.
    pub fn enable_search(&mut self, query: SetId, targets: &[SetId]) -> Result<(), SearchError> {
        self.check_set(query)?;
        for &t in targets {
            self.check_set(t)?;
        }
        let n = self.sets.len();
        for &t in targets {
            self.searches[query.0 * n + t.0] = true;
        }
        self.updated = false;
        self.candidates_valid = false;
        Ok(())
    }

    /// Stops `query` from searching `target`.
    pub fn disable_search(&mut self, query: SetId, target: SetId) -> Result<(), SearchError> {
        self.check_set(query)?;
        self.check_set(target)?;
        let n = self.sets.len();
        self.searches[query.0 * n + target.0] = false;
        // Which lists are transposes may change, and with it which need candidates.
        self.candidates_valid = false;
        Ok(())
    }

    /// Sets (or, with `None`, removes) the excluded pairs within `set`: the paper's
    /// spring-aware search. The filter's size must match the set's size at each update.
    pub fn set_pair_filter(
        &mut self,
        set: SetId,
        filter: Option<PairFilter>,
    ) -> Result<(), SearchError> {
        self.check_set(set)?;
        self.sets[set.0].filter = filter;
        self.updated = false;
        self.candidates_valid = false;
        Ok(())
    }

    /// The pair filter of `set`, if any.
    pub fn pair_filter(&self, set: SetId) -> Result<Option<&PairFilter>, SearchError> {
        self.check_set(set)?;
        Ok(self.sets[set.0].filter.as_ref())
    }

    /// Rebuilds the grid and every enabled neighbour list from the sets' positions, given in
    /// [`SetId`] order. Buffers are reused between calls.
    pub fn update(&mut self, positions: &[&[Vec3]]) -> Result<(), SearchError> {
        // Taken first, so an update that fails below leaves no plan for another's positions.
        let prepared = self.prepared.take();
        let n_sets = self.sets.len();
        if positions.len() != n_sets {
            return Err(SearchError::SetCountMismatch {
                expected: n_sets,
                found: positions.len(),
            });
        }
        for (s, p) in positions.iter().enumerate() {
            if p.len() > u32::MAX as usize {
                return Err(SearchError::TooManyParticles(p.len()));
            }
            if let Some(filter) = &self.sets[s].filter {
                if filter.len() != p.len() {
                    return Err(SearchError::SizeMismatch {
                        expected: p.len(),
                        found: filter.len(),
                    });
                }
            }
        }
        self.updated = false;
        if self.skin == 0.0 || self.plain_updates_left > 0 {
            if self.skin > 0.0 {
                self.plain_updates_left -= 1;
                self.candidates_valid = false;
            }
            self.scan_grid(positions, self.radius, false)?;
            self.fill_transposes(positions, false);
        } else {
            // A non-finite position counts as an infinite move, so the scan, which checks
            // every position, reports it.
            let plan = match prepared {
                Some(plan) if self.candidates_valid => plan,
                _ if self.candidates_valid => self.plan(positions),
                _ => Plan::Rescan,
            };
            let rescan = plan == Plan::Rescan;
            self.recent_rescans = (self.recent_rescans << 1) | u8::from(rescan);
            if self.recent_rescans.count_ones() >= SKIN_RESCANS_OF_EIGHT {
                self.recent_rescans = 0;
                self.plain_updates_left = PLAIN_UPDATES;
            }
            if plan == Plan::Refresh {
                self.refresh(positions)?;
            } else {
                if rescan {
                    self.candidates_valid = false;
                    self.scan_grid(positions, self.scan_radius(), true)?;
                    // The scan wrote the direct pairs' exact lists too. Transposed pairs get
                    // transposed candidates, filtered in parallel below (the distance test is
                    // symmetric, so the lists are the same).
                    self.fill_transposes(positions, true);
                    for (reference, p) in self.reference.iter_mut().zip(positions) {
                        reference.clear();
                        reference.extend_from_slice(p);
                    }
                    self.candidates_valid = true;
                }
                for q in 0..n_sets {
                    for t in 0..n_sets {
                        // After a rescan only the transposed pairs still need it.
                        let exact = rescan && !self.transposed(q, t);
                        if self.searches[q * n_sets + t] && !exact {
                            self.filter_candidates(q, t, positions[q], positions[t]);
                        }
                    }
                }
            }
        }
        self.updated = true;
        self.counts.updates += 1;
        Ok(())
    }

    /// Makes the next [`update`](Self::update) scan the grid and forgets which updates
    /// scanned before, as a search just built with the same sets and skin would: from here
    /// on, its updates choose what a new search's would for the same positions. A caller
    /// whose state depends on when the grid is scanned (one that reorders before each scan)
    /// calls it where it writes a checkpoint, so a run resumed with a new search steps as
    /// the run that wrote it.
    pub fn start_afresh(&mut self) {
        self.candidates_valid = false;
        self.recent_rescans = 0;
        self.plain_updates_left = 0;
        self.prepared = None;
    }

    /// Whether the next [`update`](Self::update) scans the grid (at `radius + skin`, or at
    /// the bare radius without a skin or while the skin steps aside). With a skin it chooses
    /// that update's plan from `positions` and keeps it, so the update does not choose again.
    /// The next update must get the same `positions`, or, when this returned `true`, the same
    /// sets in any order of their particles (a scan reads nothing of the last one): a caller
    /// can put a set in the scan's cell order ([`cell_order_of`]) just before a scan.
    pub fn next_update_scans(&mut self, positions: &[&[Vec3]]) -> Result<bool, SearchError> {
        if positions.len() != self.sets.len() {
            return Err(SearchError::SetCountMismatch {
                expected: self.sets.len(),
                found: positions.len(),
            });
        }
        if self.skin == 0.0 || self.plain_updates_left > 0 || !self.candidates_valid {
            self.prepared = None;
            return Ok(true);
        }
        let plan = self.plan(positions);
        self.prepared = Some(plan);
        Ok(plan == Plan::Rescan)
    }

    /// Fills every transposed pair's list (or, with `candidates`, its candidate list) from the
    /// opposite pair's.
    fn fill_transposes(&mut self, positions: &[&[Vec3]], candidates: bool) {
        let n_sets = self.sets.len();
        for (q, query) in positions.iter().enumerate() {
            for t in 0..n_sets {
                if self.searches[q * n_sets + t] && self.transposed(q, t) {
                    let lists = if candidates {
                        &mut self.candidates
                    } else {
                        &mut self.lists
                    };
                    let mut list = std::mem::take(&mut lists[q * n_sets + t]);
                    list.transpose_from(&lists[t * n_sets + q], query.len());
                    lists[q * n_sets + t] = list;
                }
            }
        }
    }

    /// Bins every set and searches every directly searched pair within `radius`, writing the
    /// lists (or, with `into_candidates`, the skin's candidate lists).
    fn scan_grid(
        &mut self,
        positions: &[&[Vec3]],
        radius: f32,
        into_candidates: bool,
    ) -> Result<(), SearchError> {
        let n_sets = self.sets.len();
        self.bin_sets(positions, radius)?;
        let mut direct = std::mem::take(&mut self.direct);
        for q in 0..positions.len() {
            direct.clear();
            direct.extend(
                (0..n_sets).filter(|&t| self.searches[q * n_sets + t] && !self.transposed(q, t)),
            );
            if !direct.is_empty() {
                self.query_set(q, &direct, positions, into_candidates);
            }
        }
        self.direct = direct;
        self.counts.rebuilds += 1;
        Ok(())
    }

    /// Bins every set in a grid for `radius` around all the positions (failing on
    /// non-finite positions or too large an extent).
    fn bin_sets(&mut self, positions: &[&[Vec3]], radius: f32) -> Result<(), SearchError> {
        let geometry = GridGeometry::enclosing(positions, radius)?;
        let same_cells = geometry.same_cells(&self.geometry);
        self.geometry = geometry;
        let n_sets = self.sets.len();
        for (s, p) in positions.iter().enumerate() {
            // A set that another searches directly gets the cells marked from which no
            // query reaches it (most of a fluid's, for its walls): their gathers are skipped.
            let searched_by_others = (0..n_sets)
                .any(|q| q != s && self.searches[q * n_sets + s] && !self.transposed(q, s));
            let set = &mut self.sets[s];
            // A static set (walls) in unchanged cells keeps its bins (and their marks).
            if !(same_cells && set.binned && set.table.holds(p)) {
                set.table.rebuild(&self.geometry, p);
                set.binned = true;
            }
            if searched_by_others && !set.table.marks_near() {
                set.table.mark_near(&self.geometry);
            }
            set.len = p.len();
        }
        Ok(())
    }

    /// Makes room for the chunks of `n` query particles, each with at least one buffer;
    /// returns their number.
    fn one_buffer_chunks(&mut self, n: usize) -> usize {
        let n_chunks = n.div_ceil(CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, ChunkSet::default);
        }
        for chunk in &mut self.chunks[..n_chunks] {
            if chunk.buffers.is_empty() {
                chunk.buffers.push(ChunkBuffer::default());
            }
        }
        n_chunks
    }

    /// `lists[q → t]` = the candidates of `q → t` closer than the radius now, in their order.
    fn filter_candidates(&mut self, q: usize, t: usize, query: &[Vec3], target: &[Vec3]) {
        let n_sets = self.sets.len();
        let n_chunks = self.one_buffer_chunks(query.len());
        let radius2 = self.radius * self.radius;
        let candidates = &self.candidates[q * n_sets + t];
        self.chunks[..n_chunks]
            .par_iter_mut()
            .zip(query.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (chunk, points))| {
                let buffer = &mut chunk.buffers[0];
                buffer.counts.clear();
                let first = c * CHUNK;
                let offsets = candidates.offsets();
                let span = offsets[first]..offsets[first + points.len()];
                if buffer.indices.len() < span.len() {
                    buffer.indices.resize(span.len(), 0);
                }
                let out = &mut buffer.indices[..span.len()];
                let all = &candidates.indices()[span.clone()];
                let rows = &offsets[first..=first + points.len()];
                let mut write = 0;
                if span.is_empty() {
                    // No candidates in the whole chunk (walls far from the fluid).
                    buffer.counts.resize(points.len(), 0);
                } else {
                    for (row, &p) in rows.windows(2).zip(points) {
                        let start = write;
                        let row = &all[row[0] - span.start..row[1] - span.start];
                        write = keep_within(p, row, target, radius2, out, write);
                        buffer.counts.push((write - start) as u32);
                    }
                }
                buffer.used = write;
            });
        self.assemble_list(q, t, n_chunks, query.len());
    }

    /// `lists[q → t]` from the first buffer of the first `n_chunks` chunks (`n` rows).
    fn assemble_list(&mut self, q: usize, t: usize, n_chunks: usize, n: usize) {
        let n_sets = self.sets.len();
        let mut list = std::mem::take(&mut self.lists[q * n_sets + t]);
        list.assemble(&self.chunks[..n_chunks], 0, n, &mut self.chunk_starts);
        self.lists[q * n_sets + t] = list;
    }

    /// Whether the `query` → `target` list is the transpose of `target` → `query` rather than
    /// a search of its own: for distinct sets that search each other, the set added later
    /// takes the transpose. The distance test is symmetric in `f32` (`a − b` is exactly
    /// `−(b − a)`), so the lists are exactly those a search would give, and ascending.
    fn transposed(&self, query: usize, target: usize) -> bool {
        let n = self.sets.len();
        query > target && self.searches[target * n + query]
    }

    /// Searches each of `targets` for every particle of set `q`, computing the reachable
    /// cells of each query point once for all targets. With `into_candidates` (a scan at
    /// `radius + skin`) it writes the candidate lists and also each pair's exact list: the
    /// candidates filtered by the bare radius while they are in cache, the lists
    /// [`filter_candidates`](Self::filter_candidates) would make from them.
    fn query_set(
        &mut self,
        q: usize,
        targets: &[usize],
        positions: &[&[Vec3]],
        into_candidates: bool,
    ) {
        let query = positions[q];
        let n_chunks = query.len().div_ceil(CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, ChunkSet::default);
        }
        // Slots `0..targets.len()` hold the scan's lists, the next as many the exact lists.
        let slots = if into_candidates { 2 } else { 1 } * targets.len();
        for chunk in &mut self.chunks[..n_chunks] {
            if chunk.buffers.len() < slots {
                chunk.buffers.resize_with(slots, ChunkBuffer::default);
            }
        }
        let geometry = &self.geometry;
        let sets = &self.sets;
        let radius2 = self.radius * self.radius;
        // A plain self-search of a dense table can find each pair once, from the particle that
        // sorts first, and complete the lists by symmetry below: half the candidates
        // ([`half_self_scan_pays`] says where it does). A scan into candidates does not:
        // completing both of its lists cost more than the half it saved (the search of a 30³
        // block on 2 threads, 8.4–8.7 against 8.0–8.2 ms).
        let half_self = self.half_self_scan && !into_candidates && sets[q].table.is_dense();
        let job = QueryJob {
            q,
            targets,
            slots,
            half_self,
            radius2,
            geometry,
            sets,
            positions,
        };
        self.chunks[..n_chunks]
            .par_iter_mut()
            .zip(query.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (chunk, points))| query_chunk(&job, c, chunk, points));
        let n_sets = self.sets.len();
        let chunks = &self.chunks[..n_chunks];
        let starts = &mut self.chunk_starts;
        let forward = &mut self.half_scratch;
        let mut assemble = |list: &mut NeighborList, slot: usize, half: bool| {
            if half {
                forward.assemble(chunks, slot, query.len(), starts);
                list.symmetrize_from(forward);
            } else {
                list.assemble(chunks, slot, query.len(), starts);
            }
        };
        for (slot, &t) in targets.iter().enumerate() {
            let half = half_self && t == q;
            if into_candidates {
                assemble(&mut self.candidates[q * n_sets + t], slot, half);
                let exact = targets.len() + slot;
                assemble(&mut self.lists[q * n_sets + t], exact, half);
            } else {
                assemble(&mut self.lists[q * n_sets + t], slot, half);
            }
        }
    }

    /// The neighbour list of `query` in `target` from the last [`update`](Self::update): for each
    /// particle of `query`, indices into `target`.
    pub fn neighbors(&self, query: SetId, target: SetId) -> Result<&NeighborList, SearchError> {
        self.check_set(query)?;
        self.check_set(target)?;
        let n = self.sets.len();
        if !self.updated || !self.searches[query.0 * n + target.0] {
            return Err(SearchError::PairNotSearched {
                query: query.0,
                target: target.0,
            });
        }
        Ok(&self.lists[query.0 * n + target.0])
    }

    /// The permutation that puts `set` into the grid's cell order as of the last update
    /// (x fastest, then y, then z; hashed buckets for sparse clouds). Apply it to every SoA array
    /// of the set, then call [`update`](Self::update) again. With a skin, this is the binning of
    /// the last grid scan, which depends on when it happened; [`cell_order_of`] depends
    /// on the positions alone.
    pub fn cell_order(&self, set: SetId) -> Result<Permutation, SearchError> {
        self.check_set(set)?;
        if !self.updated {
            return Err(SearchError::PairNotSearched {
                query: set.0,
                target: set.0,
            });
        }
        Permutation::from_new_to_old(self.sets[set.0].table.sorted_indices().to_vec())
    }
}

/// The permutation (new → old) that puts `positions` into the cell order of a grid of cells
/// about `radius` wide, on the same lattice of cell faces as every search of that radius (its
/// origin snapped to whole cells), over the positions' bounding box: x fastest, then y, then z (hashed buckets
/// for sparse clouds), stable within a cell. It depends on the positions alone, not on any
/// search's history, so a run that reorders by it stays reproducible whatever its searches
/// reused (see [`NeighborSearch::set_skin`]).
///
/// Fails on a bad radius, non-finite positions or an extent too large for the radius.
pub fn cell_order_of(positions: &[Vec3], radius: f32) -> Result<Permutation, SearchError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SearchError::InvalidRadius(radius));
    }
    if positions.len() > u32::MAX as usize {
        return Err(SearchError::TooManyParticles(positions.len()));
    }
    let geometry = GridGeometry::enclosing(&[positions], radius)?;
    Permutation::from_new_to_old(crate::grid::bucket_order(&geometry, positions))
}

/// Whether a plain self-search should find each pair once and complete the lists by
/// symmetry: only where the four-lane range scan runs. With the eight-lane one (AVX2, picked at
/// run time as in [`query_chunk`]), scanning every candidate costs less than the symmetric
/// completion's scattered writes: alternate pairs of whole runs (docs/performance.md,
/// 2026-12-22, fourth session) read 0.950 and 0.959 of the half scan's search time on
/// box-drop-iisph and on the dam-break with IISPH.
fn half_self_scan_pays() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !(std::arch::is_x86_feature_detected!("avx")
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("popcnt"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        true
    }
}

/// A range scan picked at run time for code not compiled per processor (the refresh's
/// fresh searches): sixteen lanes where the processor has AVX-512F, else four; the same
/// lists. The wide scan is a call, not inlined, once per query point.
pub(super) fn detected_range_scan() -> impl RangeScan + Copy {
    #[cfg(target_arch = "x86_64")]
    let wide = std::arch::is_x86_feature_detected!("avx512f");
    move |query: &RangeQuery<'_>, ranges: &[(usize, usize)], room: &mut [u32]| {
        #[cfg(target_arch = "x86_64")]
        if wide {
            // SAFETY: the processor has AVX-512F, detected above.
            return unsafe { crate::scan16::scan_ranges_avx512(query, ranges, room) };
        }
        crate::scan4::four_lane_range_scan(query, ranges, room)
    }
}

/// What every chunk of one query set's scan reads.
struct QueryJob<'a> {
    q: usize,
    targets: &'a [usize],
    slots: usize,
    half_self: bool,
    radius2: f32,
    geometry: &'a GridGeometry,
    sets: &'a [PointSet],
    positions: &'a [&'a [Vec3]],
}

/// The scan of chunk `c` of the query set (its particles `points`) into `chunk`'s buffers,
/// compiled for AVX-512 and for AVX2 too and run so where the processor has them (picked
/// once, at run time), with the sixteen- or eight-lane range scan there and the four-lane one
/// elsewhere: the same lists.
#[multiversion::multiversion(targets("x86_64+avx+avx2+avx512f+popcnt", "x86_64+avx+avx2+popcnt"))]
fn query_chunk(job: &QueryJob<'_>, c: usize, chunk: &mut ChunkSet, points: &[Vec3]) {
    multiversion::target::match_target! {
        "x86_64+avx+avx2+avx512f+popcnt" => {
            let range_scan = |query: &RangeQuery<'_>, ranges: &[(usize, usize)], room: &mut [u32]| {
                // SAFETY: as below, with AVX-512F.
                #[allow(unused_unsafe)]
                let kept = unsafe { crate::scan16::scan_ranges_avx512(query, ranges, room) };
                kept
            };
            query_chunk_with(job, c, chunk, points, &range_scan);
        }
        "x86_64+avx+avx2+popcnt" => {
            let range_scan = |query: &RangeQuery<'_>, ranges: &[(usize, usize)], room: &mut [u32]| {
                // SAFETY: this arm is compiled only where AVX, AVX2 and POPCNT are enabled:
                // into the clone that multiversion calls where the processor has them, or into
                // the one function of a build that enables them everywhere (`-C
                // target-cpu=native`), which needs no `unsafe` in the clone but does there.
                #[allow(unused_unsafe)]
                let kept = unsafe { crate::scan8::scan_ranges_avx2(query, ranges, room) };
                kept
            };
            query_chunk_with(job, c, chunk, points, &range_scan);
        }
        _ => query_chunk_with(job, c, chunk, points, &crate::scan4::four_lane_range_scan),
    }
}

/// [`query_chunk`] with the range scan `range_scan`.
#[inline(always)]
fn query_chunk_with<S: RangeScan>(
    job: &QueryJob<'_>,
    c: usize,
    chunk: &mut ChunkSet,
    points: &[Vec3],
    range_scan: &S,
) {
    let QueryJob {
        q,
        targets,
        slots,
        half_self,
        radius2,
        geometry,
        sets,
        positions,
    } = *job;
    for buffer in &mut chunk.buffers[..slots] {
        buffer.counts.clear();
        buffer.used = 0;
    }
    let (scanned, exact) = chunk.buffers[..slots].split_at_mut(targets.len());
    let mut scratch: [crate::grid::QueryScratch; MAX_DIRECT_TARGETS] = Default::default();
    let mut point = crate::grid::QueryPoint::default();
    for (k, &p) in points.iter().enumerate() {
        let i = (c * CHUNK + k) as u32;
        geometry.query_point(p, &mut point);
        for (slot, (&t, buffer)) in targets.iter().zip(scanned.iter_mut()).enumerate() {
            let same_set = q == t;
            let skip = if same_set { i } else { u32::MAX };
            let start = buffer.used;
            let mut end = start;
            if sets[t].table.nothing_near(&point) {
                // No particle of `t` in reach: an empty row, with nothing to sort or filter.
                buffer.counts.push(0);
                if let Some(kept) = exact.get_mut(slot) {
                    kept.counts.push(0);
                }
                continue;
            }
            if same_set && half_self {
                sets[t].table.gather_forward(
                    geometry,
                    p,
                    i,
                    &point,
                    &mut buffer.indices,
                    &mut end,
                    range_scan,
                );
            } else {
                sets[t].table.gather(
                    geometry,
                    p,
                    &point,
                    skip,
                    &mut scratch[slot.min(MAX_DIRECT_TARGETS - 1)],
                    &mut buffer.indices,
                    &mut end,
                    range_scan,
                );
            }
            sets[t].table.sort_gathered(&mut buffer.indices[start..end]);
            if same_set {
                if let Some(filter) = &sets[q].filter {
                    end = remove_sorted(&mut buffer.indices, start, end, filter.excluded(i));
                }
            }
            buffer.used = end;
            buffer.counts.push((end - start) as u32);
            if let Some(kept) = exact.get_mut(slot) {
                let row = &buffer.indices[start..end];
                let from = kept.used;
                if kept.indices.len() < from + row.len() {
                    kept.indices.resize(2 * (from + row.len()), 0);
                }
                kept.used = keep_within(p, row, positions[t], radius2, &mut kept.indices, from);
                kept.counts.push((kept.used - from) as u32);
            }
        }
    }
}

/// Copies the candidates `row` strictly closer than `√radius2` to `p` into `out` from
/// `write` on, in order; returns the new end. An empty row (a wall far from the fluid, in
/// most of the walls' rows) returns at once, without the call through the processor's
/// dispatch.
#[inline(always)]
fn keep_within(
    p: Vec3,
    row: &[u32],
    target: &[Vec3],
    radius2: f32,
    out: &mut [u32],
    write: usize,
) -> usize {
    if row.is_empty() {
        write
    } else {
        keep_within_dispatched(p, row, target, radius2, out, write)
    }
}

/// [`keep_within`] for a non-empty row. Compiled for AVX2 too and run so where the
/// processor has it (picked once, at run time): eight candidates at a time there
/// (`scan8::keep_within_avx2`), one by one elsewhere, the same lists.
#[multiversion::multiversion(targets("x86_64+avx+avx2+popcnt"))]
fn keep_within_dispatched(
    p: Vec3,
    row: &[u32],
    target: &[Vec3],
    radius2: f32,
    out: &mut [u32],
    write: usize,
) -> usize {
    multiversion::target::match_target! {
        "x86_64+avx+avx2+popcnt" => {
            // SAFETY: as in `query_chunk`: this arm is compiled only where AVX, AVX2 and
            // POPCNT are enabled.
            #[allow(unused_unsafe)]
            let end = unsafe {
                crate::scan8::keep_within_avx2(p, row, target, radius2, out, write)
            };
            end
        }
        _ => crate::points::keep_within_one_by_one(p, row, target, radius2, out, write),
    }
}

/// Removes from `buf[start..end]` (sorted ascending) every value of `excluded` (sorted
/// ascending), compacting in place; returns the new end. A branch-free two-pointer merge: each
/// step advances the list, the exclusions, or both.
fn remove_sorted(buf: &mut [u32], start: usize, end: usize, excluded: &[u32]) -> usize {
    let (mut read, mut write, mut e) = (start, start, 0);
    while read < end && e < excluded.len() {
        let (v, x) = (buf[read], excluded[e]);
        buf[write] = v;
        write += usize::from(v < x);
        read += usize::from(v <= x);
        e += usize::from(v >= x);
    }
    buf.copy_within(read..end, write);
    write + (end - read)
}
