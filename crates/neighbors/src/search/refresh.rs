//! The Verlet skin's partial refresh. Between grid scans, when the moves since the last scan
//! are too large for every candidate list to hold, but only a few particles made them, those
//! few are searched afresh and everyone else's candidates are filtered: the lists are still
//! exactly those of a search without a skin.
//!
//! Why it is exact: call a particle slow when it moved less than half the skin's budget since
//! the last scan. Two slow particles closed in by less than the budget, so a slow pair closer
//! than the radius now was closer than `radius + skin` then: it is among the candidates. Every
//! pair with a fast particle is found by that particle's fresh search at the bare radius. So a
//! slow particle's list is its candidates closer than the radius now (the distance test is
//! exact for any candidate, slow or fast), united with the fast particles whose fresh lists
//! hold it; a fast particle's list is its fresh search.
//!
//! The fresh searches read the grid as the last scan binned it, not a new binning: a slow
//! particle lies within half the skin of where it was binned, so one closer than the radius
//! to a fast one now was binned closer than the radius plus half the skin to it, in the
//! scan's cells (`radius + skin` wide); the candidates found so are tested at the bare radius
//! with the positions of now. Fast particles are binned apart, among themselves.

use super::{keep_within, remove_sorted, NeighborSearch, Plan};
use crate::chunks::CHUNK;
use crate::error::SearchError;
use crate::grid::{BucketTable, GridGeometry, QueryPoint, QueryScratch};
use crate::list::NeighborList;
use crate::points::distance2;
use glam::Vec3;
use rayon::prelude::*;

/// A refresh is tried only while the fast particles are at most one in this many of all the
/// particles: their fresh searches cost a few times a filter each.
const FAST_FRACTION: usize = 16;

/// Marks a slow particle in `fast_slot`.
const SLOW: u32 = u32::MAX;

impl NeighborSearch {
    /// Chooses the update: filter when the two largest moves since the last scan add up to
    /// less than the budget (the skin less a rounding margin); else refresh when few particles
    /// moved half the budget or more, and each moving set with such particles searches no
    /// other moving set directly; else rescan. Fills `fast` and `fast_slot` for a refresh.
    /// One pass over each set finds both its two largest moves and its fast particles.
    pub(super) fn plan(&mut self, positions: &[&[Vec3]]) -> Plan {
        if positions
            .iter()
            .zip(&self.reference)
            .any(|(p, reference)| p.len() != reference.len())
        {
            return Plan::Rescan;
        }
        let budget = self.skin - 1e-4 * (self.radius + self.skin);
        let half = 0.5 * budget;
        let mut top = Top2::default();
        let fast: Vec<Vec<u32>> = positions
            .iter()
            .zip(&self.reference)
            .map(|(p, reference)| {
                let (set_top, fast) = moves(p, reference, half);
                top = top.merge(set_top);
                fast
            })
            .collect();
        if top.first.sqrt() + top.second.sqrt() < budget {
            return Plan::Filter;
        }
        let total: usize = positions.iter().map(|p| p.len()).sum();
        let fast_total: usize = fast.iter().map(Vec::len).sum();
        let non_finite = || {
            fast.iter()
                .zip(positions)
                .any(|(fast, p)| fast.iter().any(|&i| !p[i as usize].is_finite()))
        };
        if fast_total * FAST_FRACTION > total || non_finite() {
            // The scan checks every position and reports a non-finite one.
            return Plan::Rescan;
        }
        // A fast particle's fresh search reads the last scan's grid, which must hold it.
        let geometry = &self.geometry;
        let outside = || {
            fast.iter()
                .zip(positions)
                .any(|(fast, p)| fast.iter().any(|&i| !geometry.covers(p[i as usize])))
        };
        if outside() {
            return Plan::Rescan;
        }
        let n_sets = self.sets.len();
        for q in 0..n_sets {
            for (t, fast_in_t) in fast.iter().enumerate() {
                let direct = self.searches[q * n_sets + t] && !self.transposed(q, t);
                if direct && q != t && !fast_in_t.is_empty() {
                    return Plan::Rescan;
                }
            }
        }
        // `fast_slot[s]` marks exactly the particles of `fast[s]`: unmark the last refresh's,
        // mark this one's (a set whose size changed is marked afresh).
        for (s, (p, fast)) in positions.iter().zip(fast).enumerate() {
            let slot = &mut self.fast_slot[s];
            if slot.len() == p.len() {
                for &i in &self.fast[s] {
                    slot[i as usize] = SLOW;
                }
            } else {
                slot.clear();
                slot.resize(p.len(), SLOW);
            }
            for (k, &i) in fast.iter().enumerate() {
                slot[i as usize] = k as u32;
            }
            self.fast[s] = fast;
        }
        Plan::Refresh
    }

    /// The refresh planned by [`plan`](Self::plan): searches the fast particles afresh in
    /// the last scan's grid and filters everyone else's candidates (see the module
    /// documentation). Nothing is binned anew.
    pub(super) fn refresh(&mut self, positions: &[&[Vec3]]) -> Result<(), SearchError> {
        let n_sets = self.sets.len();
        let mut direct = std::mem::take(&mut self.direct);
        for q in 0..n_sets {
            direct.clear();
            direct.extend(
                (0..n_sets).filter(|&t| self.searches[q * n_sets + t] && !self.transposed(q, t)),
            );
            if direct.is_empty() {
                continue;
            }
            if self.fast[q].is_empty() {
                // No fast query particles and (by the plan) no fast targets but its own,
                // which are then none: the candidates alone.
                for &t in &direct {
                    self.filter_candidates(q, t, positions[q], positions[t]);
                }
                continue;
            }
            let fresh = self.search_fast(q, &direct, positions)?;
            for (&t, fresh) in direct.iter().zip(&fresh) {
                self.merge_refreshed(q, t, fresh, positions);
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
        self.counts.refreshes += 1;
        Ok(())
    }

    /// The fast particles of set `q` searched afresh in each of `targets` at the bare radius,
    /// as a scan without the skin would find them (sorted, the set's pair filter applied):
    /// one list per target, a row per fast particle in `fast[q]`'s order. Every target's slow
    /// particles come from the last scan's grid, by where it binned them, within the radius
    /// plus half the skin (its cells are `radius + skin` wide), then by where they are now
    /// within the radius; `q`'s fast ones (by the plan, no other target has any) from their
    /// own grid of where they are now.
    fn search_fast(
        &self,
        q: usize,
        targets: &[usize],
        positions: &[&[Vec3]],
    ) -> Result<Vec<NeighborList>, SearchError> {
        let fast = &self.fast[q];
        let fast_slot = &self.fast_slot[q];
        let binned = &self.geometry;
        // Half the skin is a little more than half the budget the plan held the slow moves
        // to: the margin covers the rounding of the distance test.
        let widened = binned.with_radius(self.radius + 0.5 * self.skin);
        let radius2 = self.radius * self.radius;
        let sets = &self.sets;
        let query = positions[q];
        let fast_positions: Vec<Vec3> = fast.iter().map(|&i| query[i as usize]).collect();
        let among_fast = GridGeometry::enclosing(&[&fast_positions], self.radius)?;
        let mut fast_table = BucketTable::default();
        fast_table.rebuild(&among_fast, &fast_positions);
        let range_scan = super::detected_range_scan();
        let parts: Vec<Vec<(Vec<usize>, Vec<u32>)>> = fast
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut out: Vec<(Vec<usize>, Vec<u32>)> =
                    targets.iter().map(|_| (Vec::new(), Vec::new())).collect();
                let mut point = QueryPoint::default();
                let mut fast_point = QueryPoint::default();
                let mut scratch = QueryScratch::default();
                let (mut binned_near, mut near_now, mut fast_near) =
                    (Vec::new(), Vec::new(), Vec::new());
                for (k, &i) in chunk.iter().enumerate() {
                    let p = query[i as usize];
                    binned.query_point(p, &mut point);
                    for (&t, (counts, indices)) in targets.iter().zip(&mut out) {
                        let same_set = q == t;
                        let skip = if same_set { i } else { u32::MAX };
                        let mut found = 0;
                        sets[t].table.gather(
                            &widened,
                            p,
                            &point,
                            skip,
                            &mut scratch,
                            &mut binned_near,
                            &mut found,
                            &range_scan,
                        );
                        sets[t].table.sort_gathered(&mut binned_near[..found]);
                        if near_now.len() < found {
                            near_now.resize(found, 0);
                        }
                        let kept = keep_within(
                            p,
                            &binned_near[..found],
                            positions[t],
                            radius2,
                            &mut near_now,
                            0,
                        );
                        let start = indices.len();
                        if same_set {
                            // The slow ones (the fast come from their own grid), compacted in
                            // place.
                            let mut slow = 0;
                            for r in 0..kept {
                                let j = near_now[r];
                                near_now[slow] = j;
                                slow += usize::from(fast_slot[j as usize] == SLOW);
                            }
                            let mut found_fast = 0;
                            among_fast.query_point(p, &mut fast_point);
                            fast_table.gather(
                                &among_fast,
                                p,
                                &fast_point,
                                (c * CHUNK + k) as u32,
                                &mut scratch,
                                &mut fast_near,
                                &mut found_fast,
                                &range_scan,
                            );
                            let fast_found = &mut fast_near[..found_fast];
                            for u in fast_found.iter_mut() {
                                *u = fast[*u as usize];
                            }
                            fast_found.sort_unstable();
                            merge_union(&near_now[..slow], fast_found, indices);
                            let mut end = indices.len();
                            if let Some(filter) = &sets[q].filter {
                                end = remove_sorted(indices, start, end, filter.excluded(i));
                            }
                            indices.truncate(end);
                        } else {
                            indices.extend_from_slice(&near_now[..kept]);
                        }
                        counts.push(indices.len() - start);
                    }
                }
                out
            })
            .collect();
        Ok((0..targets.len())
            .map(|slot| {
                let mut offsets = Vec::with_capacity(fast.len() + 1);
                offsets.push(0);
                let mut indices = Vec::new();
                for part in &parts {
                    let (counts, found) = &part[slot];
                    for &c in counts {
                        offsets.push(offsets.last().copied().unwrap_or(0) + c);
                    }
                    indices.extend_from_slice(found);
                }
                NeighborList::from_parts(offsets, indices)
            })
            .collect())
    }

    /// `lists[q → t]` from the candidates and the fast particles' fresh lists `fresh` (see
    /// the module documentation). By the plan, `t` has fast particles only if `t == q`.
    fn merge_refreshed(&mut self, q: usize, t: usize, fresh: &NeighborList, positions: &[&[Vec3]]) {
        let n_sets = self.sets.len();
        let (query, target) = (positions[q], positions[t]);
        let same_set = q == t;
        let n_chunks = self.one_buffer_chunks(query.len());
        let fast = &self.fast[q];
        let fast_slot = &self.fast_slot[q];
        // The fast particles u whose fresh lists hold particle i, for each i of a
        // self-search (read for the slow ones only): the transpose of the fresh lists, in
        // parallel, its rows' fast slots mapped to the particles, ascending as `fast` is.
        let extras = &mut self.extras;
        if same_set {
            extras.transpose_from(fresh, query.len());
            extras.map_indices(|k| fast[k as usize]);
        }
        let extras = &self.extras;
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
                let rows = first..first + points.len();
                let added = |i: usize| -> &[u32] {
                    if same_set {
                        extras.neighbors(i)
                    } else {
                        &[]
                    }
                };
                // Room for every row at its longest: a fresh list, or all the candidates and
                // all the fast ones near it. One local slice, as in `filter_candidates`, so
                // the filter loop keeps its pointers in registers.
                let room: usize = rows
                    .clone()
                    .map(|i| match fast_slot[i] {
                        SLOW => candidates.neighbors(i).len() + added(i).len(),
                        k => fresh.neighbors(k as usize).len(),
                    })
                    .sum();
                if buffer.indices.len() < room {
                    buffer.indices.resize(room, 0);
                }
                let out = &mut buffer.indices[..room];
                let mut write = 0;
                let mut merged = Vec::new();
                for (i, &p) in rows.zip(points) {
                    let start = write;
                    if fast_slot[i] != SLOW {
                        let row = fresh.neighbors(fast_slot[i] as usize);
                        out[write..write + row.len()].copy_from_slice(row);
                        write += row.len();
                    } else {
                        let added = added(i);
                        write =
                            keep_within(p, candidates.neighbors(i), target, radius2, out, write);
                        // The fast ones near `i` that its candidates did not already give.
                        let kept = &out[start..write];
                        if added.iter().any(|u| kept.binary_search(u).is_err()) {
                            merged.clear();
                            merge_union(kept, added, &mut merged);
                            out[start..start + merged.len()].copy_from_slice(&merged);
                            write = start + merged.len();
                        }
                    }
                    buffer.counts.push((write - start) as u32);
                }
                buffer.used = write;
            });
        self.assemble_list(q, t, n_chunks, query.len());
    }
}

/// The two largest squared moves seen (0 when fewer). Order-independent, so a parallel
/// reduction gives the same result for any split.
#[derive(Debug, Clone, Copy, Default)]
struct Top2 {
    first: f32,
    second: f32,
}

impl Top2 {
    #[inline]
    fn with(self, value: f32) -> Self {
        // A NaN move (a non-finite position) counts as infinite: it forces the scan, which
        // reports the position.
        let value = if value.is_nan() { f32::INFINITY } else { value };
        if value > self.first {
            Self {
                first: value,
                second: self.first,
            }
        } else if value > self.second {
            Self {
                first: self.first,
                second: value,
            }
        } else {
            self
        }
    }

    fn merge(self, other: Self) -> Self {
        self.with(other.first).with(other.second)
    }
}

/// Particles per task of [`moves`].
const MOVES_CHUNK: usize = 4096;

/// The two largest squared moves from `reference` to `positions`, and the particles (ascending)
/// that moved `half` or more, or by a NaN (a non-finite position: not slow).
fn moves(positions: &[Vec3], reference: &[Vec3], half: f32) -> (Top2, Vec<u32>) {
    let parts: Vec<(Top2, Vec<u32>)> = positions
        .par_chunks(MOVES_CHUNK)
        .zip(reference.par_chunks(MOVES_CHUNK))
        .enumerate()
        .map(|(c, (positions, reference))| {
            let mut top = Top2::default();
            let mut fast = Vec::new();
            if unmoved(positions, reference) {
                // A static set's block (walls): no move to measure.
                return (top, fast);
            }
            for (k, (&a, &b)) in positions.iter().zip(reference).enumerate() {
                let moved2 = distance2(a, b);
                top = top.with(moved2);
                let moved = moved2.sqrt();
                if moved.is_nan() || moved >= half {
                    fast.push((c * MOVES_CHUNK + k) as u32);
                }
            }
            (top, fast)
        })
        .collect();
    let top = parts
        .iter()
        .fold(Top2::default(), |top, part| top.merge(part.0));
    let fast = parts.into_iter().flat_map(|part| part.1).collect();
    (top, fast)
}

/// Whether every position of the block is bit for bit its reference (so moved by 0): one
/// branch-free pass the compiler vectorises, tried only when the block's first particle has
/// not moved, so that a moving set's blocks pay one comparison each. A reference comes from a
/// scan, which fails on non-finite positions, so a block equal to it is finite.
fn unmoved(positions: &[Vec3], reference: &[Vec3]) -> bool {
    let same = |a: &Vec3, b: &Vec3| {
        (a.x.to_bits() == b.x.to_bits())
            & (a.y.to_bits() == b.y.to_bits())
            & (a.z.to_bits() == b.z.to_bits())
    };
    match (positions.first(), reference.first()) {
        (Some(a), Some(b)) if same(a, b) => positions
            .iter()
            .zip(reference)
            .fold(positions.len() == reference.len(), |all, (a, b)| {
                all & same(a, b)
            }),
        _ => false,
    }
}

/// The ascending union of the ascending `a` and `b`, appended to `out` (each value once).
fn merge_union(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    let mut a = a.iter().copied().peekable();
    for &y in b {
        while let Some(x) = a.next_if(|&x| x < y) {
            out.push(x);
        }
        a.next_if_eq(&y);
        out.push(y);
    }
    out.extend(a);
}

#[cfg(test)]
mod tests {
    use super::{moves, unmoved, MOVES_CHUNK};
    use glam::Vec3;

    /// A static set reads as unmoved block by block; one particle moved anywhere in a block
    /// (first or last) makes that block measured, and `moves` then finds exactly it.
    #[test]
    fn only_blocks_bit_for_bit_at_their_reference_skip_the_move_pass() {
        let n = 2 * MOVES_CHUNK + 7;
        let reference: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32 * 0.01, -(i as f32) * 0.02, 0.5))
            .collect();
        assert!(unmoved(&reference, &reference));
        let (top, fast) = moves(&reference, &reference, 0.01);
        assert_eq!((top.first, top.second, fast.len()), (0.0, 0.0, 0));
        for moved in [0, MOVES_CHUNK - 1, MOVES_CHUNK, n - 1] {
            let mut positions = reference.clone();
            positions[moved].y += 0.03;
            let block = moved / MOVES_CHUNK * MOVES_CHUNK;
            let end = (block + MOVES_CHUNK).min(n);
            assert!(!unmoved(&positions[block..end], &reference[block..end]));
            let (top, fast) = moves(&positions, &reference, 0.01);
            assert_eq!(fast, vec![moved as u32], "particle {moved}");
            // (y is up to 164 m: its f32 spacing there is 1.5e-5 m.)
            assert!((top.first.sqrt() - 0.03).abs() < 1e-4 && top.second == 0.0);
        }
        // A sign flip of zero is a change of bits but no move: measured, and not fast.
        let mut flipped = reference.clone();
        flipped[3].z = -0.0;
        let mut zero = reference.clone();
        zero[3].z = 0.0;
        assert!(!unmoved(&flipped, &zero));
        let (top, fast) = moves(&flipped, &zero, 0.01);
        assert_eq!((top.first, fast.len()), (0.0, 0));
    }
}
