//! Linearly implicit backward Euler (Baraff & Witkin 1998) with faer's sparse Cholesky.
//!
//! One step solves `(M − h D − h² K) Δv = h (f + h K v)` for the free particles, then
//! `v += Δv`, `x += h v`. For a spring with unit direction `n`, length `L` and rest `L0`, the
//! force Jacobians are `K = −S`, `D = −C` on the diagonal blocks of its two ends (and `+S`, `+C`
//! off the diagonal) with
//! `S = k [max(0, 1 − L0/L) (I − n nᵀ) + n nᵀ]` and `C = d n nᵀ`.
//! Dropping the transverse term of compressed springs (`1 − L0/L < 0`, Choi & Ko 2002) makes
//! `S` positive semidefinite, so the system matrix is symmetric positive definite for any step,
//! as Cholesky needs. The velocity dependence of `n` in the damper is neglected, as usual.
//! The symbolic factorisation is reused while the springs' endpoints and the fixed flags stay
//! the same.

use crate::error::BodyError;
use crate::springs::Springs;
use crate::state::BodyState;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};
use glam::{DMat3, DVec3, Vec3};

/// Free degrees of freedom from which the factorisation runs on the thread pool; below it the
/// pool's wake-ups cost more than they save. Measured: an 8 × 6 × 8 lattice, 1,152 unknowns,
/// took 9.3 ms per step through faer's high-level solver on the two-thread pool and 5.5 ms on
/// this path sequentially; the threshold itself is a guess between that and the 16³ lattice
/// (12,288 unknowns), not a measured crossover.
const PARALLEL_MIN_DOFS: usize = 12_000;

/// The sparsity pattern and symbolic factorisation for one topology, with the buffers of the
/// numeric factorisation and the solve (nothing is allocated per step).
struct Pattern {
    /// Spring endpoints and fixed flags the pattern was built for.
    first: Vec<u32>,
    second: Vec<u32>,
    fixed: Vec<bool>,
    /// Free particle → block index (`u32::MAX` for fixed ones).
    dof: Vec<u32>,
    free: usize,
    /// Lower triangle of the system matrix, compressed columns.
    matrix: SymbolicSparseColMat<usize>,
    /// Slot in the matrix's values of each entry in assembly order (the lower triangles of
    /// the diagonal blocks, then the off-diagonal blocks of springs between free particles).
    slots: Vec<usize>,
    cholesky: SymbolicCholesky<usize>,
    factor_values: Vec<f64>,
    workspace: MemBuffer,
    par: Par,
}

impl std::fmt::Debug for Pattern {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pattern")
            .field("free", &self.free)
            .field("springs", &self.first.len())
            .field("factor_values", &self.factor_values.len())
            .field("par", &self.par)
            .finish_non_exhaustive()
    }
}

fn solver_error(e: impl std::fmt::Debug) -> BodyError {
    BodyError::Solver(format!("{e:?}"))
}

impl Pattern {
    fn matches(&self, state: &BodyState, springs: &Springs) -> bool {
        self.first == springs.first()
            && self.second == springs.second()
            && self.fixed == state.fixed
    }

    fn build(state: &BodyState, springs: &Springs) -> Result<Self, BodyError> {
        let mut dof = vec![u32::MAX; state.len()];
        let mut free = 0usize;
        for (d, &fixed) in dof.iter_mut().zip(&state.fixed) {
            if !fixed {
                *d = free as u32;
                free += 1;
            }
        }
        // (row, column) of every entry in assembly order; row >= column.
        let mut entries: Vec<(usize, usize)> = Vec::new();
        for a in 0..free {
            for r in 0..3 {
                for c in 0..=r {
                    entries.push((3 * a + r, 3 * a + c));
                }
            }
        }
        for (&i, &j) in springs.first().iter().zip(springs.second()) {
            let (a, b) = (dof[i as usize], dof[j as usize]);
            if a == u32::MAX || b == u32::MAX {
                continue;
            }
            let (hi, lo) = (a.max(b) as usize, a.min(b) as usize);
            for r in 0..3 {
                for c in 0..3 {
                    entries.push((3 * hi + r, 3 * lo + c));
                }
            }
        }
        let n = 3 * free;
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_unstable_by_key(|&k| (entries[k].1, entries[k].0));
        if order.windows(2).any(|w| entries[w[0]] == entries[w[1]]) {
            return Err(BodyError::Solver(
                "two springs join the same pair of particles".into(),
            ));
        }
        let mut col_ptr = vec![0usize; n + 1];
        for &(_, c) in &entries {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let mut slots = vec![0usize; entries.len()];
        let mut row_idx = Vec::with_capacity(entries.len());
        for (slot, &k) in order.iter().enumerate() {
            slots[k] = slot;
            row_idx.push(entries[k].0);
        }
        let matrix = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let cholesky = factorize_symbolic_cholesky(
            matrix.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .map_err(solver_error)?;
        let par = if n >= PARALLEL_MIN_DOFS {
            Par::rayon(0)
        } else {
            Par::Seq
        };
        let workspace = MemBuffer::try_new(StackReq::any_of(&[
            cholesky.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            cholesky.solve_in_place_scratch::<f64>(1, par),
        ]))
        .map_err(solver_error)?;
        Ok(Self {
            first: springs.first().to_vec(),
            second: springs.second().to_vec(),
            fixed: state.fixed.clone(),
            dof,
            free,
            factor_values: vec![0.0; cholesky.len_val()],
            matrix,
            slots,
            cholesky,
            workspace,
            par,
        })
    }
}

/// Caches the pattern between steps.
#[derive(Debug, Default)]
pub(crate) struct ImplicitSolver {
    pattern: Option<Pattern>,
    /// Matrix values in assembly order, then in column order.
    assembled: Vec<f64>,
    values: Vec<f64>,
    diagonal: Vec<DMat3>,
    rhs: Vec<DVec3>,
    solution: Vec<f64>,
}

/// The blocks `S` and `C` of one spring (see the module docs).
fn spring_blocks(r: DVec3, rest: f64, k: f64, d: f64) -> (DMat3, DMat3) {
    let length = r.length();
    if length <= f64::from(f32::MIN_POSITIVE) {
        // Coincident ends: no direction; keep the axial stiffness isotropic.
        return (DMat3::from_diagonal(DVec3::splat(k)), DMat3::ZERO);
    }
    let n = r / length;
    let nn = DMat3::from_cols(n * n.x, n * n.y, n * n.z);
    let transverse = (1.0 - rest / length).max(0.0);
    let s = (DMat3::IDENTITY - nn) * (k * transverse) + nn * k;
    (s, nn * d)
}

impl ImplicitSolver {
    pub(crate) fn step(
        &mut self,
        state: &mut BodyState,
        springs: &Springs,
        forces: &[Vec3],
        h: f64,
    ) -> Result<(), BodyError> {
        if !self
            .pattern
            .as_ref()
            .is_some_and(|p| p.matches(state, springs))
        {
            self.pattern = Some(Pattern::build(state, springs)?);
        }
        let pattern = self.pattern.as_mut().expect("pattern was just built");
        let free = pattern.free;
        if free == 0 {
            return Ok(());
        }
        self.diagonal.clear();
        self.rhs.clear();
        for (i, &d) in pattern.dof.iter().enumerate() {
            if d != u32::MAX {
                let m = f64::from(state.masses[i]);
                self.diagonal.push(DMat3::from_diagonal(DVec3::splat(m)));
                self.rhs.push(forces[i].as_dvec3() * h);
            }
        }
        // Values in assembly order: diagonal blocks first, then off-diagonal blocks of springs
        // between free particles.
        self.assembled.clear();
        self.assembled.resize(6 * free, 0.0);
        for s in 0..springs.len() {
            let (i, j) = (springs.first()[s] as usize, springs.second()[s] as usize);
            let r = state.positions[i].as_dvec3() - state.positions[j].as_dvec3();
            let (stiff, damp) = spring_blocks(
                r,
                f64::from(springs.rest_lengths()[s]),
                f64::from(springs.stiffness()[s]),
                f64::from(springs.damping()[s]),
            );
            let block = damp * h + stiff * (h * h);
            let relative = state.velocities[i].as_dvec3() - state.velocities[j].as_dvec3();
            // h² K v on each end: K v = −S (v_i − v_j) at i, +S (v_i − v_j) at j.
            let kv = stiff * relative * (h * h);
            let (a, b) = (pattern.dof[i], pattern.dof[j]);
            if a != u32::MAX {
                self.diagonal[a as usize] += block;
                self.rhs[a as usize] -= kv;
            }
            if b != u32::MAX {
                self.diagonal[b as usize] += block;
                self.rhs[b as usize] += kv;
            }
            if a != u32::MAX && b != u32::MAX {
                for r in 0..3 {
                    for c in 0..3 {
                        self.assembled.push(-block.col(c)[r]);
                    }
                }
            }
        }
        for (a, block) in self.diagonal.iter().enumerate() {
            let mut k = 6 * a;
            for r in 0..3 {
                for c in 0..=r {
                    self.assembled[k] = block.col(c)[r];
                    k += 1;
                }
            }
        }
        self.values.resize(self.assembled.len(), 0.0);
        for (&v, &slot) in self.assembled.iter().zip(&pattern.slots) {
            self.values[slot] = v;
        }
        let matrix = SparseColMatRef::new(pattern.matrix.as_ref(), &self.values);
        let stack = MemStack::new(&mut pattern.workspace);
        let llt = pattern
            .cholesky
            .factorize_numeric_llt(
                &mut pattern.factor_values,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                pattern.par,
                stack,
                Default::default(),
            )
            .map_err(solver_error)?;
        self.solution.clear();
        self.solution
            .extend(self.rhs.iter().flat_map(|b| b.to_array()));
        let rhs = MatMut::from_column_major_slice_mut(&mut self.solution, 3 * free, 1);
        llt.solve_in_place_with_conj(
            Conj::No,
            rhs,
            pattern.par,
            MemStack::new(&mut pattern.workspace),
        );
        for (i, &d) in pattern.dof.iter().enumerate() {
            if d == u32::MAX {
                continue;
            }
            let a = 3 * d as usize;
            let dv = DVec3::from_slice(&self.solution[a..a + 3]);
            let v = state.velocities[i].as_dvec3() + dv;
            state.velocities[i] = v.as_vec3();
            state.positions[i] = (state.positions[i].as_dvec3() + v * h).as_vec3();
        }
        Ok(())
    }
}
