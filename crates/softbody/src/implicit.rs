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

use crate::{BodyError, BodyState, Springs};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use glam::{DMat3, DVec3, Vec3};

/// The sparsity pattern and symbolic factorisation for one topology.
#[derive(Debug)]
struct Pattern {
    /// Spring endpoints and fixed flags the pattern was built for.
    first: Vec<u32>,
    second: Vec<u32>,
    fixed: Vec<bool>,
    /// Free particle → block index (`u32::MAX` for fixed ones).
    dof: Vec<u32>,
    free: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    llt: SymbolicLlt<usize>,
}

/// Caches the pattern between steps.
#[derive(Debug, Default)]
pub(crate) struct ImplicitSolver {
    pattern: Option<Pattern>,
    values: Vec<f64>,
    diagonal: Vec<DMat3>,
    rhs: Vec<DVec3>,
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
        let mut pairs = Vec::new();
        for a in 0..free {
            for r in 0..3 {
                for c in 0..=r {
                    pairs.push(Pair::new(3 * a + r, 3 * a + c));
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
                    pairs.push(Pair::new(3 * hi + r, 3 * lo + c));
                }
            }
        }
        let (symbolic, argsort) =
            SymbolicSparseColMat::try_new_from_indices(3 * free, 3 * free, &pairs)
                .map_err(solver_error)?;
        let llt = SymbolicLlt::try_new(symbolic.as_ref(), Side::Lower).map_err(solver_error)?;
        Ok(Self {
            first: springs.first().to_vec(),
            second: springs.second().to_vec(),
            fixed: state.fixed.clone(),
            dof,
            free,
            symbolic,
            argsort,
            llt,
        })
    }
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
        let pattern = self.pattern.as_ref().expect("pattern was just built");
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
        // Values in the order of the pattern's pairs: diagonal blocks first, then off-diagonal
        // blocks of springs between free particles.
        self.values.clear();
        self.values.resize(6 * free, 0.0);
        let mut off_blocks: Vec<(DMat3, usize)> = Vec::new();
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
                off_blocks.push((-block, s));
            }
        }
        for (a, block) in self.diagonal.iter().enumerate() {
            let mut k = 6 * a;
            for r in 0..3 {
                for c in 0..=r {
                    self.values[k] = block.col(c)[r];
                    k += 1;
                }
            }
        }
        for (block, _) in &off_blocks {
            for r in 0..3 {
                for c in 0..3 {
                    self.values.push(block.col(c)[r]);
                }
            }
        }
        let matrix = SparseColMat::new_from_argsort(
            pattern.symbolic.clone(),
            &pattern.argsort,
            &self.values,
        )
        .map_err(solver_error)?;
        let llt = Llt::try_new_with_symbolic(pattern.llt.clone(), matrix.as_ref(), Side::Lower)
            .map_err(solver_error)?;
        let mut rhs = Mat::<f64>::zeros(3 * free, 1);
        for (a, b) in self.rhs.iter().enumerate() {
            for c in 0..3 {
                rhs[(3 * a + c, 0)] = b[c];
            }
        }
        llt.solve_in_place(rhs.as_mut());
        for (i, &d) in pattern.dof.iter().enumerate() {
            if d == u32::MAX {
                continue;
            }
            let a = d as usize;
            let dv = DVec3::new(rhs[(3 * a, 0)], rhs[(3 * a + 1, 0)], rhs[(3 * a + 2, 0)]);
            let v = state.velocities[i].as_dvec3() + dv;
            state.velocities[i] = v.as_vec3();
            state.positions[i] = (state.positions[i].as_dvec3() + v * h).as_vec3();
        }
        Ok(())
    }
}
