//! The O(N·M) reference search that the grid search is tested against.

use crate::error::SearchError;
use crate::filter::PairFilter;
use crate::list::NeighborList;
use crate::points::distance2;
use crate::points::first_non_finite;
use glam::Vec3;
use rayon::prelude::*;

/// All pairs with `|q_i − t_j|² < radius²`, by testing every pair: the oracle for the grid.
///
/// With `same_set`, `query` and `target` are the same set: `i` is not its own neighbour and
/// `filter` (if given) removes excluded pairs. Lists are ascending.
pub fn brute_force(
    query: &[Vec3],
    target: &[Vec3],
    radius: f32,
    same_set: bool,
    filter: Option<&PairFilter>,
) -> Result<NeighborList, SearchError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(SearchError::InvalidRadius(radius));
    }
    for (set, points) in [query, target].into_iter().enumerate() {
        if let Some(index) = first_non_finite(points) {
            return Err(SearchError::NonFinitePosition {
                set,
                index,
                position: points[index].to_array(),
            });
        }
    }
    let radius2 = radius * radius;
    let rows: Vec<Vec<u32>> = query
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            target
                .iter()
                .enumerate()
                .filter(|&(j, &q)| {
                    distance2(p, q) < radius2
                        && !(same_set
                            && (i == j || filter.is_some_and(|f| f.contains(i as u32, j as u32))))
                })
                .map(|(j, _)| j as u32)
                .collect()
        })
        .collect();
    Ok(NeighborList::from_rows(rows))
}
