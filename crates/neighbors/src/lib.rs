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
//! **Verlet skin** ([`NeighborSearch::set_skin`], off by default): the grid is scanned with
//! `h + skin` only when particles have moved enough to need it, and the updates in between filter
//! those candidates by the current distances: the same lists, fewer scans. When only a few
//! particles moved that far, they alone are searched afresh (a refresh) instead of a scan.
//!
//! **Half self-search**: a plain scan of a set against itself finds each pair once, from the
//! particle that sorts first in the grid, and completes the lists by symmetry.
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
#![warn(missing_docs)]

mod brute;
mod chunks;
mod error;
mod filter;
mod grid;
mod list;
mod permutation;
mod points;
#[cfg(target_arch = "x86_64")]
mod scan16;
mod scan4;
#[cfg(target_arch = "x86_64")]
mod scan8;
mod search;

pub use brute::brute_force;
pub use error::SearchError;
pub use filter::PairFilter;
pub use list::NeighborList;
pub use permutation::{Permutation, Permute};
pub use search::{cell_order_of, NeighborSearch, SearchCounts, SetId};

#[cfg(test)]
mod tests;
