//! Uniform-grid bucket neighbour search for springsph, with the paper's spring-aware pair filter.
//!
//! Several point sets (fluid, body, wall, …) share one grid of cubic cells of edge ≈ the
//! search radius `h`. Each update bins every set's particles into cells by a counting sort (no
//! hash map in the hot path; a set whose points did not move, such as walls, keeps its bins),
//! then, for every enabled (query set, target set) pair, writes a [`NeighborList`] in CSR form
//! (offsets + indices): for each query particle, the indices of the target particles strictly
//! closer than `h` (`|r_i − r_j|² < h²`, computed in `f32`), in ascending order. A query scans
//! the up to 9 rows of cells its search sphere reaches, trimmed per row, computed once per
//! query point for all its target sets; where two distinct sets search each other, the later
//! set's list is the transpose of the earlier one's (the same pairs, no second search). A particle is never its own neighbour. Results depend only on the input, not
//! on the rayon thread count: they are bit-identical for any number of threads.
//!
//! **Spring-aware search** (Hirato & Kawaguchi 2009, Fig. 1): a set may carry a [`PairFilter`], a
//! symmetric CSR list of excluded pairs (the spring adjacency of the bodies). Excluded pairs never
//! appear as neighbours of each other, so particles joined by a spring interact only through it.
//!
//! **Memory** is O(N) whatever the extent of the cloud: when the bounding box holds more cells
//! than a few per particle, cells are folded into a table of O(N) buckets by a spatial hash;
//! each bucket is scanned once per query and every candidate is checked by distance, so
//! collisions cost time, never correctness.
//!
//! **Reordering**: [`NeighborSearch::cell_order`] and [`Permutation::morton`] give permutations
//! that callers apply to all their SoA arrays at once with [`Permutation::apply_all`], keeping a
//! stable-id array among them; [`Permutation::remap_indices`] rewrites stored indices (springs).
//! Particles stored in cell order make the search cache-friendly and its output ascending without
//! sorting.
//!
//! [`brute_force`] is the O(N·M) oracle the tests compare against.
//!
//! # Example
//! ```
//! use glam::Vec3;
//! use springsph_neighbors::{NeighborSearch, PairFilter};
//!
//! let fluid = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.05, 0.0, 0.0)];
//! let body = vec![Vec3::new(0.0, 0.08, 0.0), Vec3::new(0.05, 0.08, 0.0)];
//! let wall = vec![Vec3::new(0.0, -0.05, 0.0)];
//!
//! let mut search = NeighborSearch::new(0.1)?;
//! let f = search.add_set();
//! let b = search.add_set();
//! let w = search.add_set();
//! search.enable_search(f, &[f, b, w])?;
//! search.enable_search(b, &[f, b, w])?;
//! // Walls are found by the others but never search. Body particles 0 and 1 are joined by a
//! // spring, so they are not neighbours of each other.
//! search.set_pair_filter(b, Some(PairFilter::from_pairs(2, &[(0, 1)])?))?;
//! search.update(&[&fluid, &body, &wall])?;
//!
//! assert_eq!(search.neighbors(f, f)?.neighbors(0), &[1]);
//! assert_eq!(search.neighbors(f, w)?.neighbors(1), &[0]);
//! assert!(search.neighbors(b, b)?.neighbors(0).is_empty());
//! assert!(search.neighbors(w, f).is_err());
//! # Ok::<(), springsph_neighbors::SearchError>(())
//! ```

use glam::Vec3;
use rayon::prelude::*;

mod brute;
mod filter;
mod grid;
mod list;
mod permutation;

pub use brute::brute_force;
pub use filter::PairFilter;
pub use list::NeighborList;
pub use permutation::{Permutation, Permute};

use grid::{BucketTable, GridGeometry};

/// Errors of the neighbour search.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The search radius must be finite and strictly positive.
    #[error("search radius must be finite and > 0 m, got {0}")]
    InvalidRadius(f32),
    /// A position had a NaN or infinite coordinate.
    #[error("position {index} of point set {set} is not finite: {position:?}")]
    NonFinitePosition {
        /// The point set.
        set: usize,
        /// Index of the particle in its set.
        index: usize,
        /// The offending position.
        position: [f32; 3],
    },
    /// `update` got a different number of position slices than there are sets.
    #[error("expected positions for {expected} point sets, got {found}")]
    SetCountMismatch {
        /// Number of sets added.
        expected: usize,
        /// Number of slices given.
        found: usize,
    },
    /// A set id that this search did not hand out.
    #[error("unknown point set {0}")]
    UnknownSet(usize),
    /// Neighbours of a pair of sets that was not enabled (or not yet updated) were asked for.
    #[error("set {query} does not search set {target} (call enable_search and update first)")]
    PairNotSearched {
        /// The querying set.
        query: usize,
        /// The target set.
        target: usize,
    },
    /// A pair filter or permutation was made for a different number of particles.
    #[error("size mismatch: expected {expected} particles, got {found}")]
    SizeMismatch {
        /// The number of particles expected.
        expected: usize,
        /// The number found.
        found: usize,
    },
    /// A pair-filter entry names a particle outside its set.
    #[error("pair ({i}, {j}) names a particle outside a set of {len}")]
    PairOutOfRange {
        /// First particle of the pair.
        i: usize,
        /// Second particle of the pair.
        j: usize,
        /// Size of the set.
        len: usize,
    },
    /// Malformed CSR arrays (offsets not starting at 0, decreasing, or not ending at the
    /// number of indices).
    #[error("malformed CSR arrays: {0}")]
    MalformedCsr(&'static str),
    /// A permutation array that is not a permutation of `0..n`.
    #[error("not a permutation: index {0} is out of range or repeated")]
    NotAPermutation(usize),
    /// More particles in one set than 32-bit indices can address.
    #[error("a point set holds {0} particles; at most {max} are supported", max = u32::MAX)]
    TooManyParticles(usize),
    /// The cloud spans more than 2⁵² cells along an axis: the radius is too small for the extent.
    #[error("the point cloud spans {extent} m, more than 2^52 cells of {radius} m")]
    DomainTooLarge {
        /// Largest extent of the bounding box (m).
        extent: f64,
        /// The search radius (m).
        radius: f32,
    },
}

/// Handle of a point set registered with [`NeighborSearch::add_set`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SetId(usize);

impl SetId {
    /// The set's position in the slice given to [`NeighborSearch::update`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// Number of query particles handled by one parallel task. Fixed, so that the work split, and
/// hence the output, never depends on the thread count.
const CHUNK: usize = 1024;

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

/// One query chunk's output buffers, one per target set searched directly.
#[derive(Debug, Default)]
struct ChunkSet {
    buffers: Vec<ChunkBuffer>,
}

#[derive(Debug, Default)]
struct ChunkBuffer {
    counts: Vec<u32>,
    /// The chunk's neighbours are `indices[..used]`; the rest is scratch space.
    indices: Vec<u32>,
    used: usize,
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
        })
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
        self.sets.push(PointSet::default());
        self.updated = false;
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
        Ok(())
    }

    /// Stops `query` from searching `target`.
    pub fn disable_search(&mut self, query: SetId, target: SetId) -> Result<(), SearchError> {
        self.check_set(query)?;
        self.check_set(target)?;
        let n = self.sets.len();
        self.searches[query.0 * n + target.0] = false;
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
        let geometry = GridGeometry::enclosing(positions, self.radius)?;
        let same_cells = geometry.same_cells(&self.geometry);
        self.geometry = geometry;
        for (set, p) in self.sets.iter_mut().zip(positions) {
            // A static set (walls) in unchanged cells keeps its bins.
            if !(same_cells && set.binned && set.table.holds(p)) {
                set.table.rebuild(&self.geometry, p);
                set.binned = true;
            }
            set.len = p.len();
        }
        let mut direct = std::mem::take(&mut self.direct);
        for (q, query) in positions.iter().enumerate() {
            direct.clear();
            direct.extend(
                (0..n_sets).filter(|&t| self.searches[q * n_sets + t] && !self.transposed(q, t)),
            );
            if !direct.is_empty() {
                self.query_set(q, &direct, query);
            }
        }
        self.direct = direct;
        for (q, query) in positions.iter().enumerate() {
            for t in 0..n_sets {
                if self.searches[q * n_sets + t] && self.transposed(q, t) {
                    let mut list = std::mem::take(&mut self.lists[q * n_sets + t]);
                    list.transpose_from(&self.lists[t * n_sets + q], query.len());
                    self.lists[q * n_sets + t] = list;
                }
            }
        }
        self.updated = true;
        Ok(())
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
    /// cells of each query point once for all targets.
    fn query_set(&mut self, q: usize, targets: &[usize], query: &[Vec3]) {
        let n_chunks = query.len().div_ceil(CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, ChunkSet::default);
        }
        for chunk in &mut self.chunks[..n_chunks] {
            if chunk.buffers.len() < targets.len() {
                chunk
                    .buffers
                    .resize_with(targets.len(), ChunkBuffer::default);
            }
        }
        let geometry = &self.geometry;
        let sets = &self.sets;
        self.chunks[..n_chunks]
            .par_iter_mut()
            .zip(query.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (chunk, points))| {
                for buffer in &mut chunk.buffers[..targets.len()] {
                    buffer.counts.clear();
                    buffer.used = 0;
                }
                let mut scratch: [grid::QueryScratch; MAX_DIRECT_TARGETS] = Default::default();
                let mut point = grid::QueryPoint::default();
                for (k, &p) in points.iter().enumerate() {
                    let i = (c * CHUNK + k) as u32;
                    geometry.query_point(p, &mut point);
                    for (slot, (&t, buffer)) in
                        targets.iter().zip(chunk.buffers.iter_mut()).enumerate()
                    {
                        let same_set = q == t;
                        let skip = if same_set { i } else { u32::MAX };
                        let start = buffer.used;
                        let mut end = start;
                        sets[t].table.gather(
                            geometry,
                            p,
                            &point,
                            skip,
                            &mut scratch[slot.min(MAX_DIRECT_TARGETS - 1)],
                            &mut buffer.indices,
                            &mut end,
                        );
                        let found = &mut buffer.indices[start..end];
                        if !found.is_sorted() {
                            found.sort_unstable();
                        }
                        if same_set {
                            if let Some(filter) = &sets[q].filter {
                                end = remove_sorted(
                                    &mut buffer.indices,
                                    start,
                                    end,
                                    filter.excluded(i),
                                );
                            }
                        }
                        buffer.used = end;
                        buffer.counts.push((end - start) as u32);
                    }
                }
            });
        let n_sets = self.sets.len();
        for (slot, &t) in targets.iter().enumerate() {
            let mut list = std::mem::take(&mut self.lists[q * n_sets + t]);
            list.assemble(&self.chunks[..n_chunks], slot, query.len());
            self.lists[q * n_sets + t] = list;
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
    /// of the set, then call [`update`](Self::update) again.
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

/// Squared distance, written out so that the grid search and the brute-force oracle round alike.
#[inline(always)]
pub(crate) fn distance2(a: Vec3, b: Vec3) -> f32 {
    let dx = a.x - b.x;
    let dy = a.y - b.y;
    let dz = a.z - b.z;
    dx * dx + dy * dy + dz * dz
}

/// Index of the first non-finite position, found deterministically in parallel.
pub(crate) fn first_non_finite(positions: &[Vec3]) -> Option<usize> {
    positions.par_iter().position_first(|p| !p.is_finite())
}

#[cfg(test)]
mod tests;
