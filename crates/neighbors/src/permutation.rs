//! Reordering permutations applied to all of a set's SoA arrays at once.

use crate::error::SearchError;
use crate::points::first_non_finite;
use glam::Vec3;
use rayon::prelude::*;

/// An array that can be reordered by a [`Permutation`] (implemented for `Vec<T>`, `T: Copy + Send +
/// Sync`).
pub trait Permute {
    /// Number of elements.
    fn element_count(&self) -> usize;
    /// Reorders so that new element `k` is old element `new_to_old[k]`. The length has been
    /// checked by the caller.
    fn permute(&mut self, new_to_old: &[u32]);
}

impl<T: Copy + Send + Sync> Permute for Vec<T> {
    fn element_count(&self) -> usize {
        self.len()
    }

    /// In parallel from 4096 elements on (the same result either way).
    fn permute(&mut self, new_to_old: &[u32]) {
        let reordered: Vec<T> = if new_to_old.len() < PARALLEL_PERMUTE {
            new_to_old.iter().map(|&old| self[old as usize]).collect()
        } else {
            let source = &*self;
            new_to_old
                .par_iter()
                .map(|&old| source[old as usize])
                .collect()
        };
        *self = reordered;
    }
}

/// Elements from which a `Vec`'s [`Permute::permute`] gathers in parallel.
const PARALLEL_PERMUTE: usize = 4096;

/// A permutation of `0..n`: new position `k` holds old element `new_to_old()[k]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Permutation {
    new_to_old: Vec<u32>,
    old_to_new: Vec<u32>,
}

impl Permutation {
    /// The identity on `n` elements.
    pub fn identity(n: usize) -> Result<Self, SearchError> {
        if n > u32::MAX as usize {
            return Err(SearchError::TooManyParticles(n));
        }
        let ids: Vec<u32> = (0..n as u32).collect();
        Ok(Self {
            new_to_old: ids.clone(),
            old_to_new: ids,
        })
    }

    /// Builds a permutation from its new → old array, checking that it is one.
    pub fn from_new_to_old(new_to_old: Vec<u32>) -> Result<Self, SearchError> {
        let n = new_to_old.len();
        if n > u32::MAX as usize {
            return Err(SearchError::TooManyParticles(n));
        }
        let mut old_to_new = vec![u32::MAX; n];
        for (new, &old) in new_to_old.iter().enumerate() {
            let slot = old_to_new
                .get_mut(old as usize)
                .ok_or(SearchError::NotAPermutation(old as usize))?;
            if *slot != u32::MAX {
                return Err(SearchError::NotAPermutation(old as usize));
            }
            *slot = new as u32;
        }
        Ok(Self {
            new_to_old,
            old_to_new,
        })
    }

    /// The permutation sorting `positions` along a Morton (Z-order) curve of cells of edge
    /// `cell_size` (m); ties keep their order. Coordinates beyond 2²¹ cells from the minimum
    /// corner are clamped, which only affects locality, not validity.
    pub fn morton(positions: &[Vec3], cell_size: f32) -> Result<Self, SearchError> {
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(SearchError::InvalidRadius(cell_size));
        }
        if let Some(index) = first_non_finite(positions) {
            return Err(SearchError::NonFinitePosition {
                set: 0,
                index,
                position: positions[index].to_array(),
            });
        }
        if positions.len() > u32::MAX as usize {
            return Err(SearchError::TooManyParticles(positions.len()));
        }
        let lo = positions
            .iter()
            .fold(Vec3::splat(f32::INFINITY), |l, &p| l.min(p));
        let inv = 1.0 / f64::from(cell_size);
        let max_coord = f64::from((1u32 << 21) - 1);
        let mut keyed: Vec<(u64, u32)> = positions
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let mut key = 0u64;
                for axis in 0..3 {
                    let c = ((f64::from(p[axis]) - f64::from(lo[axis])) * inv)
                        .floor()
                        .clamp(0.0, max_coord) as u64;
                    key |= spread_bits(c) << axis;
                }
                (key, i as u32)
            })
            .collect();
        keyed.sort_unstable();
        Self::from_new_to_old(keyed.into_iter().map(|(_, i)| i).collect())
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.new_to_old.len()
    }

    /// True for the permutation of nothing.
    pub fn is_empty(&self) -> bool {
        self.new_to_old.is_empty()
    }

    /// New position → old position.
    pub fn new_to_old(&self) -> &[u32] {
        &self.new_to_old
    }

    /// Old position → new position.
    pub fn old_to_new(&self) -> &[u32] {
        &self.old_to_new
    }

    /// Whether this permutation changes nothing.
    pub fn is_identity(&self) -> bool {
        self.new_to_old
            .iter()
            .enumerate()
            .all(|(k, &o)| k == o as usize)
    }

    /// Reorders every array in `arrays`. All lengths are checked first, so on error nothing
    /// has been changed.
    pub fn apply_all(&self, arrays: &mut [&mut dyn Permute]) -> Result<(), SearchError> {
        for a in arrays.iter() {
            if a.element_count() != self.len() {
                return Err(SearchError::SizeMismatch {
                    expected: self.len(),
                    found: a.element_count(),
                });
            }
        }
        for a in arrays.iter_mut() {
            a.permute(&self.new_to_old);
        }
        Ok(())
    }

    /// Rewrites stored particle indices (e.g. spring endpoints) from old to new positions.
    /// All indices are checked first, so on error nothing has been changed.
    pub fn remap_indices(&self, indices: &mut [u32]) -> Result<(), SearchError> {
        if let Some(&bad) = indices
            .iter()
            .find(|&&i| i as usize >= self.old_to_new.len())
        {
            return Err(SearchError::PairOutOfRange {
                i: bad as usize,
                j: bad as usize,
                len: self.len(),
            });
        }
        for i in indices.iter_mut() {
            *i = self.old_to_new[*i as usize];
        }
        Ok(())
    }
}

/// Spreads the low 21 bits of `v` so that bit k lands on bit 3k.
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_array_is_permuted_in_parallel_as_a_short_one_is_one_by_one() {
        // A scrambling of 3 · PARALLEL_PERMUTE + 7 elements (7919 is prime to it).
        let n = 3 * PARALLEL_PERMUTE + 7;
        let new_to_old: Vec<u32> = (0..n).map(|k| ((k * 7919) % n) as u32).collect();
        let perm = Permutation::from_new_to_old(new_to_old.clone()).unwrap();
        let mut values: Vec<u64> = (0..n as u64).map(|v| v * v).collect();
        perm.apply_all(&mut [&mut values]).unwrap();
        assert!(values
            .iter()
            .zip(&new_to_old)
            .all(|(&v, &old)| v == u64::from(old) * u64::from(old)));
        let mut short: Vec<u64> = (0..5).collect();
        Permutation::from_new_to_old(vec![4, 3, 2, 1, 0])
            .unwrap()
            .apply_all(&mut [&mut short])
            .unwrap();
        assert_eq!(short, [4, 3, 2, 1, 0]);
    }
}
