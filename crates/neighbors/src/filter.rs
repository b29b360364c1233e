//! Excluded-pair lists: the spring-aware part of the search.

use crate::error::SearchError;

/// A symmetric set of excluded pairs within one point set, stored as CSR: for each particle,
/// the ascending list of particles it must never be a neighbour of (its spring partners).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PairFilter {
    offsets: Vec<usize>,
    indices: Vec<u32>,
}

impl PairFilter {
    /// Builds the filter for a set of `n` particles from unordered pairs. Both directions are
    /// excluded; duplicates and self-pairs are dropped.
    pub fn from_pairs(n: usize, pairs: &[(u32, u32)]) -> Result<Self, SearchError> {
        if n > u32::MAX as usize {
            return Err(SearchError::TooManyParticles(n));
        }
        let mut counts = vec![0usize; n + 1];
        for &(i, j) in pairs {
            if i as usize >= n || j as usize >= n {
                return Err(SearchError::PairOutOfRange {
                    i: i as usize,
                    j: j as usize,
                    len: n,
                });
            }
            if i != j {
                counts[i as usize + 1] += 1;
                counts[j as usize + 1] += 1;
            }
        }
        for k in 1..=n {
            counts[k] += counts[k - 1];
        }
        let mut indices = vec![0u32; counts[n]];
        let mut cursor = counts.clone();
        for &(i, j) in pairs {
            if i != j {
                indices[cursor[i as usize]] = j;
                cursor[i as usize] += 1;
                indices[cursor[j as usize]] = i;
                cursor[j as usize] += 1;
            }
        }
        // Sort and deduplicate each row, compacting in place.
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        let mut write = 0;
        for i in 0..n {
            let row = &mut indices[counts[i]..counts[i + 1]];
            row.sort_unstable();
            let mut last = None;
            for k in counts[i]..counts[i + 1] {
                let v = indices[k];
                if last != Some(v) {
                    indices[write] = v;
                    write += 1;
                    last = Some(v);
                }
            }
            offsets.push(write);
        }
        indices.truncate(write);
        Ok(Self { offsets, indices })
    }

    /// Builds the filter from a CSR adjacency (e.g. a spring network's), validating it and
    /// making it symmetric.
    pub fn from_csr(offsets: &[usize], indices: &[u32]) -> Result<Self, SearchError> {
        if offsets.first() != Some(&0) {
            return Err(SearchError::MalformedCsr("offsets must start with 0"));
        }
        if offsets.windows(2).any(|w| w[0] > w[1]) {
            return Err(SearchError::MalformedCsr("offsets must not decrease"));
        }
        if offsets.last() != Some(&indices.len()) {
            return Err(SearchError::MalformedCsr(
                "the last offset must equal the number of indices",
            ));
        }
        let n = offsets.len() - 1;
        let mut pairs = Vec::with_capacity(indices.len());
        for i in 0..n {
            for &j in &indices[offsets[i]..offsets[i + 1]] {
                pairs.push((i as u32, j));
            }
        }
        Self::from_pairs(n, &pairs)
    }

    /// Number of particles the filter is for.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the filter is for no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of excluded unordered pairs.
    pub fn pair_count(&self) -> usize {
        self.indices.len() / 2
    }

    /// The particles excluded for particle `i`, ascending (empty if out of range).
    #[inline]
    pub fn excluded(&self, i: u32) -> &[u32] {
        let i = i as usize;
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&s), Some(&e)) => &self.indices[s..e],
            _ => &[],
        }
    }

    /// Whether the pair `(i, j)` is excluded.
    pub fn contains(&self, i: u32, j: u32) -> bool {
        self.excluded(i).binary_search(&j).is_ok()
    }
}
