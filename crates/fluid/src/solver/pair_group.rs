//! One group of four fluid pairs ([`PairGroup`]) and what the fill of a row range of them
//! reads and writes, shared by the four-lane fill (`pair_groups`) and the eight-lane one
//! (`fill8`).

use super::kernel_set::ScaledCubic;
use glam::Vec4;
use springsph_kernels::Viscosity;
use springsph_neighbors::NeighborList;

/// Four pairs of one row: the neighbours' indices and `m_j ∇W_ij` by component (kg/m⁴).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(16))]
pub(crate) struct PairGroup {
    /// `m_j ∂W_ij/∂x`, `∂y`, `∂z` of the four pairs, one pair per lane.
    pub(crate) mass_gradient: [Vec4; 3],
    /// The four neighbours; a padding lane holds the row's own particle.
    pub(crate) neighbors: [u32; 4],
}

impl PairGroup {
    /// The four neighbours as `usize`.
    #[inline(always)]
    pub(crate) fn neighbors(&self) -> [usize; 4] {
        self.neighbors.map(|j| j as usize)
    }
}

/// What the pair groups' fill writes: the groups, their Laplacians and the rows' kernel sums
/// of a range of rows.
pub(crate) struct FillOut<'a> {
    pub(crate) groups: &'a mut [PairGroup],
    pub(crate) laplacians: &'a mut [Vec4],
    pub(crate) kernel_sums: &'a mut [f32],
}

impl FillOut<'_> {
    /// The outputs of the rows before `row` (whose first group is `group`) and of the rest.
    pub(crate) fn split_at(self, row: usize, group: usize) -> (Self, Self) {
        let (left_groups, right_groups) = self.groups.split_at_mut(group);
        let (left_laplacians, right_laplacians) = if self.laplacians.is_empty() {
            (&mut [][..], &mut [][..])
        } else {
            self.laplacians.split_at_mut(group)
        };
        let (left_sums, right_sums) = self.kernel_sums.split_at_mut(row);
        (
            FillOut {
                groups: left_groups,
                laplacians: left_laplacians,
                kernel_sums: left_sums,
            },
            FillOut {
                groups: right_groups,
                laplacians: right_laplacians,
                kernel_sums: right_sums,
            },
        )
    }
}

/// What the pair groups' fill reads: the kernels it evaluates at each pair's distance, the
/// packed `(x, m)` records, the list and the groups' row starts.
#[derive(Clone, Copy)]
pub(crate) struct FillIn<'a> {
    pub(crate) cubic: &'a ScaledCubic,
    /// `cubic`'s value at zero, the self term of a kernel sum.
    pub(crate) self_value: f32,
    pub(crate) viscosity: Option<&'a Viscosity>,
    pub(crate) records: &'a [Vec4],
    pub(crate) list: &'a NeighborList,
    pub(crate) starts: &'a [usize],
}
