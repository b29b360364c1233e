//! Springs by connection radius, with a CSR adjacency.

use crate::error::check_non_negative;
use crate::error::check_positive;
use crate::error::BodyError;
use glam::Vec3;
use springsph_neighbors::NeighborSearch;

/// SoA springs with a per-particle CSR adjacency.
///
/// The adjacency lists, for each particle, its spring partners in ascending order together
/// with the index of the spring joining them: `partners(i)` and `spring_indices(i)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Springs {
    first: Vec<u32>,
    second: Vec<u32>,
    rest_lengths: Vec<f32>,
    stiffness: Vec<f32>,
    damping: Vec<f32>,
    offsets: Vec<usize>,
    partners: Vec<u32>,
    spring_of: Vec<u32>,
}

impl Springs {
    /// Springs joining every pair of `positions` closer than `connection_radius` (m), with rest
    /// lengths their current distances, stiffness `k` (N/m) and damping `d` (N·s/m).
    pub fn by_radius(
        positions: &[Vec3],
        connection_radius: f32,
        k: f32,
        d: f32,
    ) -> Result<Self, BodyError> {
        check_positive("connection_radius", connection_radius)?;
        let mut search = NeighborSearch::new(connection_radius)?;
        let set = search.add_set();
        search.enable_search(set, &[set])?;
        search.update(&[positions])?;
        let list = search.neighbors(set, set)?;
        let mut pairs = Vec::new();
        for i in 0..positions.len() {
            for &j in list.neighbors(i) {
                if (j as usize) > i {
                    pairs.push((i as u32, j));
                }
            }
        }
        let rest: Vec<f32> = pairs
            .iter()
            .map(|&(i, j)| (positions[i as usize] - positions[j as usize]).length())
            .collect();
        let n = pairs.len();
        Self::from_pairs(positions.len(), &pairs, rest, vec![k; n], vec![d; n])
    }

    /// Springs from explicit pairs `(i, j)` among `particles` particles.
    pub fn from_pairs(
        particles: usize,
        pairs: &[(u32, u32)],
        rest_lengths: Vec<f32>,
        stiffness: Vec<f32>,
        damping: Vec<f32>,
    ) -> Result<Self, BodyError> {
        let n = pairs.len();
        for (name, len) in [
            ("rest_lengths", rest_lengths.len()),
            ("stiffness", stiffness.len()),
            ("damping", damping.len()),
        ] {
            if len != n {
                return Err(BodyError::SizeMismatch {
                    name,
                    expected: n,
                    found: len,
                });
            }
        }
        for (&r, (&k, &d)) in rest_lengths.iter().zip(stiffness.iter().zip(&damping)) {
            check_non_negative("rest_length", r)?;
            check_non_negative("stiffness", k)?;
            check_non_negative("damping", d)?;
        }
        if let Some(&(i, j)) = pairs
            .iter()
            .find(|&&(i, j)| i as usize >= particles || j as usize >= particles || i == j)
        {
            return Err(BodyError::SizeMismatch {
                name: "spring endpoint (distinct, in range)",
                expected: particles,
                found: i.max(j) as usize,
            });
        }
        let mut springs = Self {
            first: pairs.iter().map(|p| p.0).collect(),
            second: pairs.iter().map(|p| p.1).collect(),
            rest_lengths,
            stiffness,
            damping,
            ..Self::default()
        };
        springs.build_adjacency(particles);
        Ok(springs)
    }

    fn build_adjacency(&mut self, particles: usize) {
        let mut rows: Vec<Vec<(u32, u32)>> = vec![Vec::new(); particles];
        for (s, (&i, &j)) in self.first.iter().zip(&self.second).enumerate() {
            rows[i as usize].push((j, s as u32));
            rows[j as usize].push((i, s as u32));
        }
        self.offsets = Vec::with_capacity(particles + 1);
        self.offsets.push(0);
        self.partners.clear();
        self.spring_of.clear();
        for mut row in rows {
            row.sort_unstable();
            for (q, s) in row {
                self.partners.push(q);
                self.spring_of.push(s);
            }
            self.offsets.push(self.partners.len());
        }
    }

    /// Number of springs.
    pub fn len(&self) -> usize {
        self.first.len()
    }
    /// True with no springs.
    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }
    /// Number of particles the adjacency is for.
    pub fn particle_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// First endpoints.
    pub fn first(&self) -> &[u32] {
        &self.first
    }
    /// Second endpoints.
    pub fn second(&self) -> &[u32] {
        &self.second
    }
    /// Rest lengths (m).
    pub fn rest_lengths(&self) -> &[f32] {
        &self.rest_lengths
    }
    /// Rest lengths, for actuation (e.g. a pulsing bell). Must stay ≥ 0.
    pub fn rest_lengths_mut(&mut self) -> &mut [f32] {
        &mut self.rest_lengths
    }
    /// Stiffness `k` per spring (N/m).
    pub fn stiffness(&self) -> &[f32] {
        &self.stiffness
    }
    /// Damping `d` per spring (N·s/m).
    pub fn damping(&self) -> &[f32] {
        &self.damping
    }
    /// CSR offsets of the adjacency (`particle_count() + 1` entries).
    pub fn adjacency_offsets(&self) -> &[usize] {
        &self.offsets
    }
    /// CSR partner indices of the adjacency, ascending per particle.
    pub fn adjacency(&self) -> &[u32] {
        &self.partners
    }
    /// Spring partners of particle `i`, ascending.
    pub fn partners(&self, i: usize) -> &[u32] {
        &self.partners[self.offsets[i]..self.offsets[i + 1]]
    }
    /// Indices of the springs joining `i` to each of [`partners`](Self::partners)`(i)`.
    pub fn spring_indices(&self, i: usize) -> &[u32] {
        &self.spring_of[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Largest `|x_i − x_j| / rest` over springs with a positive rest length (`None` with
    /// none).
    pub fn max_stretch(&self, positions: &[Vec3]) -> Option<f32> {
        (0..self.len())
            .filter(|&s| self.rest_lengths[s] > 0.0)
            .map(|s| {
                (positions[self.first[s] as usize] - positions[self.second[s] as usize]).length()
                    / self.rest_lengths[s]
            })
            .reduce(f32::max)
    }
}
