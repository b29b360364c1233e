//! CSR neighbour lists.

use crate::chunks::ChunkSet;
use crate::chunks::CHUNK;
use rayon::prelude::*;

/// Neighbour lists in compressed-sparse-row form: the neighbours of query particle `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, ascending, as indices into the target set.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NeighborList {
    offsets: Vec<usize>,
    indices: Vec<u32>,
}

impl NeighborList {
    /// Builds a list from CSR arrays (used by the brute-force oracle and tests).
    pub(crate) fn from_rows(rows: Vec<Vec<u32>>) -> Self {
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        offsets.push(0);
        let mut indices = Vec::new();
        for row in rows {
            indices.extend_from_slice(&row);
            offsets.push(indices.len());
        }
        Self { offsets, indices }
    }

    /// A list from CSR arrays (`offsets` from 0, ascending, ending at `indices.len()`).
    pub(crate) fn from_parts(offsets: Vec<usize>, indices: Vec<u32>) -> Self {
        debug_assert_eq!(offsets.first(), Some(&0));
        debug_assert_eq!(offsets.last(), Some(&indices.len()));
        Self { offsets, indices }
    }

    /// Number of query particles.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when there are no query particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbours of query particle `i` (empty if `i` is out of range).
    #[inline]
    pub fn neighbors(&self, i: usize) -> &[u32] {
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&s), Some(&e)) => &self.indices[s..e],
            _ => &[],
        }
    }

    /// The CSR offsets (`len() + 1` entries, starting at 0).
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// The CSR indices, all rows concatenated.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Replaces every neighbour index `j` by `f(j)`, in parallel (an increasing `f` keeps the
    /// rows ascending).
    pub(crate) fn map_indices(&mut self, f: impl Fn(u32) -> u32 + Sync) {
        self.indices.par_iter_mut().for_each(|j| *j = f(*j));
    }

    /// Total number of (query, neighbour) pairs.
    pub fn pair_count(&self) -> usize {
        self.indices.len()
    }

    /// Concatenates per-chunk results into CSR, reusing this list's buffers and `starts`
    /// (scratch for where each chunk's pairs begin). Each chunk writes its own rows' offsets,
    /// in parallel, from the total of the chunks before it; the sums are integer, so the
    /// result does not depend on the split.
    pub(crate) fn assemble(
        &mut self,
        chunks: &[ChunkSet],
        slot: usize,
        n: usize,
        starts: &mut Vec<usize>,
    ) {
        self.offsets.resize(n + 1, 0);
        self.offsets[0] = 0;
        let mut total = 0usize;
        starts.clear();
        starts.extend(chunks.iter().map(|chunk| {
            let first = total;
            total += chunk.buffers[slot].used;
            first
        }));
        self.offsets[1..]
            .par_chunks_mut(CHUNK)
            .zip(chunks.par_iter().zip(starts.par_iter()))
            .for_each(|(rows, (chunk, &first))| {
                let mut running = first;
                for (end, &count) in rows.iter_mut().zip(&chunk.buffers[slot].counts) {
                    running += count as usize;
                    *end = running;
                }
            });
        self.indices.resize(total, 0);
        copy_chunks(&mut self.indices, chunks, slot, &self.offsets, 0);
    }

    /// Makes this list the transpose of `source` (whose targets are this list's `rows` query
    /// particles): row `t` holds every `i` with `t` among `source`'s neighbours of `i`, in
    /// ascending order. A counting sort, O(pairs + rows), reusing this list's buffers.
    pub(crate) fn transpose_from(&mut self, source: &NeighborList, rows: usize) {
        self.transpose_with(source, rows, None);
    }

    /// Makes this list the symmetric completion of `forward`, a self-search's lists in which
    /// each pair appears once, in the row of one of its two particles (rows ascending): row
    /// `i` becomes `forward`'s row `i` merged with every `j` whose `forward` row holds `i`, in
    /// ascending order.
    pub(crate) fn symmetrize_from(&mut self, forward: &NeighborList) {
        self.transpose_with(forward, forward.len(), Some(forward));
    }

    /// The transpose of `source` into `rows` rows, each followed by (and merged with, where
    /// they overlap) the same row of `own`, if given. The rows are split into one block per
    /// thread; each block reads the chunks of `source` that reach it (in cell order, about its
    /// own and the next) and writes only its own rows, so the result does not depend on the
    /// split. Each row's transposed entries come out ascending, as `source` is read in order.
    fn transpose_with(&mut self, source: &NeighborList, rows: usize, own: Option<&NeighborList>) {
        let own_len = |i: usize| own.map_or(0, |own| own.neighbors(i).len());
        let blocks = rayon::current_num_threads().clamp(1, 64);
        let block_rows = rows.div_ceil(blocks).max(1);
        let sources = source.len();
        // The smallest and largest target of each chunk of `source`'s rows: each row's first
        // and last entries, the rows being ascending.
        let reach: Vec<(u32, u32)> = (0..sources.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let span = c * CHUNK..((c + 1) * CHUNK).min(sources);
                span.fold((u32::MAX, 0), |(lo, hi), j| match source.neighbors(j) {
                    [] => (lo, hi),
                    [first, .., last] => (lo.min(*first), hi.max(*last)),
                    [only] => (lo.min(*only), hi.max(*only)),
                })
            })
            .collect();
        // The chunks of source rows that reach rows `first..last`, in order.
        let reaching = |first: usize, last: usize| {
            reach
                .iter()
                .enumerate()
                .filter(move |&(_, &(lo, hi))| {
                    lo != u32::MAX && (lo as usize) < last && (hi as usize) >= first
                })
                .map(move |(c, _)| c * CHUNK..((c + 1) * CHUNK).min(sources))
        };
        self.offsets.clear();
        self.offsets.resize(rows + 1, 0);
        // Each row's count (transposed + own), at its end offset.
        self.offsets[1..]
            .par_chunks_mut(block_rows)
            .enumerate()
            .for_each(|(b, counts)| {
                let first = b * block_rows;
                for span in reaching(first, first + counts.len()) {
                    let entries =
                        &source.indices[source.offsets[span.start]..source.offsets[span.end]];
                    for &t in entries {
                        if let Some(count) = counts.get_mut((t as usize).wrapping_sub(first)) {
                            *count += 1;
                        }
                    }
                }
                for (k, count) in counts.iter_mut().enumerate() {
                    *count += own_len(first + k);
                }
            });
        prefix_sum(&mut self.offsets);
        self.indices.resize(self.offsets[rows], 0);
        let offsets = &self.offsets;
        row_blocks(&mut self.indices, offsets, block_rows)
            .into_par_iter()
            .for_each(|(first, last, part)| {
                let base = offsets[first];
                // The next free slot of each of the block's rows, relative to the block.
                let mut next: Vec<usize> = offsets[first..last].iter().map(|&o| o - base).collect();
                for span in reaching(first, last) {
                    for j in span {
                        let row = &source.indices[source.offsets[j]..source.offsets[j + 1]];
                        for &t in row {
                            if let Some(slot) = next.get_mut((t as usize).wrapping_sub(first)) {
                                part[*slot] = j as u32;
                                *slot += 1;
                            }
                        }
                    }
                }
                let Some(own) = own else { return };
                let mut added = Vec::new();
                for (k, &mid) in next.iter().enumerate() {
                    let i = first + k;
                    let (start, end) = (offsets[i] - base, offsets[i + 1] - base);
                    let row = own.neighbors(i);
                    part[mid..end].copy_from_slice(row);
                    if mid > start && mid < end && part[mid - 1] > part[mid] {
                        added.clear();
                        added.extend_from_slice(&part[start..mid]);
                        merge_ascending(&added, row, &mut part[start..end]);
                    }
                }
            });
    }
}

/// Writes the ascending merge of the ascending `a` and `b` (`out.len()` entries in all) to `out`.
fn merge_ascending(a: &[u32], b: &[u32], out: &mut [u32]) {
    let (mut i, mut j) = (0, 0);
    let mut k = 0;
    // While both have entries, the pick is a select and the cursors advance by it (no
    // branch to mispredict); then the rest of the one left.
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        let take_a = x < y;
        out[k] = if take_a { x } else { y };
        i += usize::from(take_a);
        j += usize::from(!take_a);
        k += 1;
    }
    let rest = if i < a.len() { &a[i..] } else { &b[j..] };
    out[k..].copy_from_slice(rest);
}

/// Turns counts at each row's end offset (`offsets[0] == 0`) into CSR offsets.
fn prefix_sum(offsets: &mut [usize]) {
    for t in 1..offsets.len() {
        offsets[t] += offsets[t - 1];
    }
}

/// `indices` split at `offsets` into blocks of `block_rows` rows: `(first row, one past the
/// last, the block's entries)`, for the blocks' parallel fills.
fn row_blocks<'a>(
    indices: &'a mut [u32],
    offsets: &[usize],
    block_rows: usize,
) -> Vec<(usize, usize, &'a mut [u32])> {
    let rows = offsets.len() - 1;
    let mut parts = Vec::with_capacity(rows.div_ceil(block_rows));
    let mut rest = indices;
    for first in (0..rows).step_by(block_rows) {
        let last = (first + block_rows).min(rows);
        let (part, tail) = rest.split_at_mut(offsets[last] - offsets[first]);
        parts.push((first, last, part));
        rest = tail;
    }
    parts
}

/// Copies `chunks` (the first of which is chunk number `first`) into `dst`, splitting the work
/// recursively with `rayon::join` so the copy runs in parallel without any allocation.
fn copy_chunks(dst: &mut [u32], chunks: &[ChunkSet], slot: usize, offsets: &[usize], first: usize) {
    if chunks.len() <= 8 {
        let mut at = 0;
        for chunk in chunks {
            let buffer = &chunk.buffers[slot];
            dst[at..at + buffer.used].copy_from_slice(&buffer.indices[..buffer.used]);
            at += buffer.used;
        }
        return;
    }
    let mid = chunks.len() / 2;
    let split = offsets[(first + mid) * CHUNK] - offsets[first * CHUNK];
    let (left, right) = dst.split_at_mut(split);
    let (left_chunks, right_chunks) = chunks.split_at(mid);
    rayon::join(
        || copy_chunks(left, left_chunks, slot, offsets, first),
        || copy_chunks(right, right_chunks, slot, offsets, first + mid),
    );
}

#[cfg(test)]
mod merge_tests {
    use super::merge_ascending;

    #[test]
    fn merging_two_ascending_rows_gives_their_ascending_union() {
        let cases: [(&[u32], &[u32]); 5] = [
            (&[], &[]),
            (&[1, 4, 9], &[]),
            (&[], &[2, 3]),
            (&[1, 4, 9], &[0, 2, 3, 10, 11]),
            (&[5, 6, 7], &[1, 2]),
        ];
        for (a, b) in cases {
            let mut expected: Vec<u32> = a.iter().chain(b).copied().collect();
            expected.sort_unstable();
            let mut out = vec![u32::MAX; a.len() + b.len()];
            merge_ascending(a, b, &mut out);
            assert_eq!(out, expected, "{a:?} with {b:?}");
        }
    }
}
