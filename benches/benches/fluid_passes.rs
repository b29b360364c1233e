//! WCSPH's two pair passes (poly6 density; spiky pressure force and Müller viscosity), computed
//! two ways on box-drop's water block (30³ particles, spacing 0.05 m, support 0.1 m):
//!
//! - **over stored lists**: the neighbour lists of a [`NeighborSearch`] update, as the solver
//!   does (`search/update` is what a step without the Verlet skin pays for them);
//! - **straight from cell ranges** (issue 19's suggestion): the particles sorted into cell
//!   order every step (`cells/sort`), then every pass scans the 9 rows of 3 cells around each
//!   particle, eight candidates at a time, with kernels that vanish outside the support so no
//!   list is stored;
//! - **lists built from cell ranges** (`cells/build-lists`): the same scan writing exact lists,
//!   which the list passes then read.
//!
//! The passes here are written plainly, alike for both layouts (the solver's own are in
//! `springsph-fluid`); the figures are in docs/performance.md.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use rayon::prelude::*;
use springsph_benches::jittered_lattice;
use springsph_kernels::{
    KernelGradient, KernelLaplacian, Poly6, SmoothingKernel, Spiky, Viscosity,
};
use springsph_neighbors::{NeighborList, NeighborSearch};
use std::hint::black_box;
use wide::{f32x8, CmpGe, CmpGt, CmpLt};

/// Fluid spacing (m) and support radius (m): box-drop's.
const D: f32 = 0.05;
const H: f32 = 0.1;
/// Particles per chunk of a parallel pass.
const CHUNK: usize = 256;

/// The kernels' coefficients `C` (Müller et al. 2003), read off `springsph-kernels`' own
/// kernels so the bench's passes evaluate the same functions, and the viscosity.
struct Coefficients {
    /// Poly6, `W = C (h² − r²)³` (m⁻⁹).
    poly6: f32,
    /// Spiky gradient, `∇W = C (h − r)² r̂` (m⁻⁶, negative).
    spiky: f32,
    /// Viscosity Laplacian, `∇²W = C (h − r)` (m⁻⁶).
    viscosity: f32,
    /// Dynamic viscosity μ (Pa·s).
    mu: f32,
}

impl Coefficients {
    fn new() -> Self {
        let (poly6, spiky, viscosity) = (
            Poly6::new(H).unwrap(),
            Spiky::new(H).unwrap(),
            Viscosity::new(H).unwrap(),
        );
        // W(0) = C h⁶; the spiky factor at r = h/2 is C (h/2)² / (h/2) = C h / 2; ∇²W(0) = C h.
        Self {
            poly6: poly6.value_r2(0.0) / (H * H * H * H * H * H),
            spiky: 2.0 * spiky.gradient_factor_r2(0.25 * H * H) / H,
            viscosity: viscosity.laplacian_r2(0.0) / H,
            mu: 0.1,
        }
    }
}

/// A grid of cells about one support radius wide over the block, x fastest, with one empty
/// layer all round so every particle's 27 cells exist; `starts[c]..starts[c + 1]` are cell `c`'s
/// particles in sorted order.
struct Cells {
    dims: [usize; 3],
    starts: Vec<u32>,
    /// Sorted position → original index.
    order: Vec<u32>,
    /// Each sorted particle's cell.
    cell: Vec<u32>,
}

impl Cells {
    /// Bins by counting sort (stable), on the lattice of cell faces the search uses (cells
    /// `h (1 + 10⁻⁴)` wide through whole multiples of that from the origin, coordinates in
    /// `f64`), so the sorted order is the search's own `cell_order_of`.
    fn sort(positions: &[Vec3]) -> Self {
        let cell = f64::from(H) * (1.0 + 1e-4);
        let inv_cell = 1.0 / cell;
        let lo = positions
            .iter()
            .fold(Vec3::splat(f32::MAX), |a, &p| a.min(p));
        let hi = positions
            .iter()
            .fold(Vec3::splat(f32::MIN), |a, &p| a.max(p));
        let origin = lo
            .to_array()
            .map(|l| (f64::from(l) * inv_cell).floor() * cell - cell);
        let dims: [usize; 3] =
            std::array::from_fn(|k| ((f64::from(hi[k]) - origin[k]) * inv_cell) as usize + 2);
        let cell_of = |p: Vec3| {
            let c: [usize; 3] =
                std::array::from_fn(|k| ((f64::from(p[k]) - origin[k]) * inv_cell) as usize);
            (c[0] + dims[0] * (c[1] + dims[1] * c[2])) as u32
        };
        let cells: Vec<u32> = positions.par_iter().map(|&p| cell_of(p)).collect();
        let mut starts = vec![0u32; dims[0] * dims[1] * dims[2] + 1];
        for &c in &cells {
            starts[c as usize + 1] += 1;
        }
        for k in 1..starts.len() {
            starts[k] += starts[k - 1];
        }
        let mut next = starts.clone();
        let mut order = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            order[next[c as usize] as usize] = i as u32;
            next[c as usize] += 1;
        }
        let cell = order.par_iter().map(|&i| cells[i as usize]).collect();
        Self {
            dims,
            starts,
            order,
            cell,
        }
    }

    /// The 9 rows of 3 cells around `cell`, as ranges of sorted particles.
    fn rows(&self, cell: u32) -> [(usize, usize); 9] {
        let [nx, ny, _] = self.dims;
        let c = cell as usize;
        let (x, y, z) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let mut rows = [(0, 0); 9];
        for (k, row) in rows.iter_mut().enumerate() {
            let first = x - 1 + nx * (y + k % 3 - 1 + ny * (z + k / 3 - 1));
            *row = (self.starts[first] as usize, self.starts[first + 3] as usize);
        }
        rows
    }
}

/// The particles' data in structure-of-arrays form (sorted order for the cell passes).
struct Particles {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    vx: Vec<f32>,
    vy: Vec<f32>,
    vz: Vec<f32>,
    mass: Vec<f32>,
    density: Vec<f32>,
    /// `p / ρ²` (linear state equation, c = 40 m/s).
    pressure_term: Vec<f32>,
}

impl Particles {
    fn new(positions: &[Vec3], velocities: &[Vec3], order: &[u32]) -> Self {
        fn pick(order: &[u32], values: &[Vec3], axis: usize) -> Vec<f32> {
            order
                .par_iter()
                .map(|&i| values[i as usize][axis])
                .collect()
        }
        let n = order.len();
        Self {
            x: pick(order, positions, 0),
            y: pick(order, positions, 1),
            z: pick(order, positions, 2),
            vx: pick(order, velocities, 0),
            vy: pick(order, velocities, 1),
            vz: pick(order, velocities, 2),
            mass: vec![1000.0 * D * D * D; n],
            density: vec![0.0; n],
            pressure_term: vec![0.0; n],
        }
    }

    fn position(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }

    fn set_pressures(&mut self) {
        for (term, &rho) in self.pressure_term.iter_mut().zip(&self.density) {
            *term = 1600.0 * (rho - 1000.0).max(0.0) / (rho * rho);
        }
    }
}

fn load(values: &[f32], k: usize) -> f32x8 {
    let mut lanes = [0.0f32; 8];
    lanes.copy_from_slice(&values[k..k + 8]);
    f32x8::from(lanes)
}

/// The group of eight sorted particles that covers `j..end` from `j` on (`n` in all, `n ≥ 8`):
/// its first index, and a mask of the lanes inside `j..end`. A whole group needs no mask; a
/// last, shorter one reads past the row (masked off), or starts before `j` at the arrays' end.
fn window(j: usize, end: usize, n: usize) -> (usize, f32x8) {
    const LANE: f32x8 = f32x8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    if j + 8 <= end {
        return (j, f32x8::splat(f32::from_bits(u32::MAX)));
    }
    let at = j.min(n - 8);
    let from = f32x8::splat((j - at) as f32);
    let to = f32x8::splat((end - at) as f32);
    (at, LANE.cmp_ge(from) & LANE.cmp_lt(to))
}

/// Density from cell ranges: `ρ_i = Σ_j m_j C (h² − r²)³` over every candidate, clamped at
/// zero outside the support (the particle itself included, as eq. 3 has it).
fn cell_densities(cells: &Cells, p: &mut Particles) {
    let c = Coefficients::new();
    let h2 = f32x8::splat(H * H);
    let (x, y, z, m) = (&p.x, &p.y, &p.z, &p.mass);
    let n = x.len();
    p.density
        .par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(chunk, out)| {
            for (k, rho) in out.iter_mut().enumerate() {
                let i = chunk * CHUNK + k;
                let (xi, yi, zi) = (f32x8::splat(x[i]), f32x8::splat(y[i]), f32x8::splat(z[i]));
                let mut sum = f32x8::ZERO;
                for (start, end) in cells.rows(cells.cell[i]) {
                    let mut j = start;
                    while j < end {
                        let (at, keep) = window(j, end, n);
                        let dx = xi - load(x, at);
                        let dy = yi - load(y, at);
                        let dz = zi - load(z, at);
                        let q = (h2 - (dx * dx + dy * dy + dz * dz)).max(f32x8::ZERO);
                        sum += (load(m, at) & keep) * q * q * q;
                        j += 8;
                    }
                }
                *rho = c.poly6 * sum.reduce_add();
            }
        });
}

/// Pressure and viscosity accelerations from cell ranges, `r > 0` and `r < h` by masks.
fn cell_forces(cells: &Cells, p: &Particles, out: &mut [Vec3]) {
    let c = Coefficients::new();
    let (h, h2) = (f32x8::splat(H), f32x8::splat(H * H));
    let n = p.x.len();
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(chunk, out)| {
            for (k, acceleration) in out.iter_mut().enumerate() {
                let i = chunk * CHUNK + k;
                let splat = |v: &[f32]| f32x8::splat(v[i]);
                let (xi, yi, zi) = (splat(&p.x), splat(&p.y), splat(&p.z));
                let (vxi, vyi, vzi) = (splat(&p.vx), splat(&p.vy), splat(&p.vz));
                let pi = splat(&p.pressure_term);
                let mut sums = [f32x8::ZERO; 6];
                for (start, end) in cells.rows(cells.cell[i]) {
                    let mut j = start;
                    while j < end {
                        let (at, window) = window(j, end, n);
                        let dx = xi - load(&p.x, at);
                        let dy = yi - load(&p.y, at);
                        let dz = zi - load(&p.z, at);
                        let r2 = dx * dx + dy * dy + dz * dz;
                        let inside = r2.cmp_lt(h2) & r2.cmp_gt(f32x8::ZERO);
                        let keep = window & inside;
                        let r = r2.max(f32x8::splat(1e-12)).sqrt();
                        let q = (h - r).max(f32x8::ZERO);
                        let mj = load(&p.mass, at) & keep;
                        let f =
                            mj * (pi + load(&p.pressure_term, at)) * f32x8::splat(c.spiky) * q * q
                                / r;
                        let v = mj / load(&p.density, at) * f32x8::splat(c.viscosity) * q;
                        sums[0] += f * dx;
                        sums[1] += f * dy;
                        sums[2] += f * dz;
                        sums[3] += v * (load(&p.vx, at) - vxi);
                        sums[4] += v * (load(&p.vy, at) - vyi);
                        sums[5] += v * (load(&p.vz, at) - vzi);
                        j += 8;
                    }
                }
                let s = sums.map(|s| s.reduce_add());
                *acceleration = Vec3::new(s[0], s[1], s[2]) + c.mu * Vec3::new(s[3], s[4], s[5]);
            }
        });
}

/// Density over stored lists (the particle itself added).
fn list_densities(lists: &NeighborList, p: &mut Particles) {
    let c = Coefficients::new();
    let h2 = H * H;
    let (x, y, z, m) = (&p.x, &p.y, &p.z, &p.mass);
    p.density.par_iter_mut().enumerate().for_each(|(i, rho)| {
        let xi = Vec3::new(x[i], y[i], z[i]);
        let mut sum = m[i] * h2 * h2 * h2;
        for &j in lists.neighbors(i) {
            let j = j as usize;
            let q = h2 - (xi - Vec3::new(x[j], y[j], z[j])).length_squared();
            sum += m[j] * q * q * q;
        }
        *rho = c.poly6 * sum;
    });
}

/// Pressure and viscosity accelerations over stored lists.
fn list_forces(lists: &NeighborList, p: &Particles, out: &mut [Vec3]) {
    let c = Coefficients::new();
    out.par_iter_mut()
        .enumerate()
        .for_each(|(i, acceleration)| {
            let xi = p.position(i);
            let vi = Vec3::new(p.vx[i], p.vy[i], p.vz[i]);
            let (mut pressure, mut viscous) = (Vec3::ZERO, Vec3::ZERO);
            for &j in lists.neighbors(i) {
                let j = j as usize;
                let d = xi - p.position(j);
                let r = d.length();
                let q = H - r;
                let mj = p.mass[j];
                pressure +=
                    d * (mj * (p.pressure_term[i] + p.pressure_term[j]) * c.spiky * q * q / r);
                let vj = Vec3::new(p.vx[j], p.vy[j], p.vz[j]);
                viscous += (vj - vi) * (mj / p.density[j] * c.viscosity * q);
            }
            *acceleration = pressure + c.mu * viscous;
        });
}

/// Exact lists from cell ranges (`r < h`, the particle itself left out), as counts and
/// indices per chunk.
fn cell_lists(cells: &Cells, p: &Particles, chunks: &mut [(Vec<u32>, Vec<u32>)]) {
    let h2 = f32x8::splat(H * H);
    let n = p.x.len();
    chunks
        .par_iter_mut()
        .enumerate()
        .for_each(|(chunk, (indices, counts))| {
            indices.clear();
            counts.clear();
            for i in chunk * CHUNK..((chunk + 1) * CHUNK).min(n) {
                let before = indices.len();
                let (xi, yi, zi) = (
                    f32x8::splat(p.x[i]),
                    f32x8::splat(p.y[i]),
                    f32x8::splat(p.z[i]),
                );
                for (start, end) in cells.rows(cells.cell[i]) {
                    let mut j = start;
                    while j < end {
                        let at = j.min(n - 8);
                        let dx = xi - load(&p.x, at);
                        let dy = yi - load(&p.y, at);
                        let dz = zi - load(&p.z, at);
                        let mut bits = (dx * dx + dy * dy + dz * dz).cmp_lt(h2).move_mask() as u32;
                        while bits != 0 {
                            let s = at + bits.trailing_zeros() as usize;
                            bits &= bits - 1;
                            if s >= j && s < end && s != i {
                                indices.push(s as u32);
                            }
                        }
                        j += 8;
                    }
                }
                counts.push((indices.len() - before) as u32);
            }
        });
}

/// The two layouts sum in different orders: they agree to a few `f32` roundings of the
/// largest value.
fn assert_close(what: &str, a: &[f32], b: &[f32]) {
    let scale = a.iter().fold(0.0f32, |m, &v| m.max(v.abs()));
    for (i, (&x, &y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-5 * scale,
            "{what} of particle {i}: {x} over lists, {y} from cell ranges"
        );
    }
}

fn passes(c: &mut Criterion) {
    let side = 30;
    let positions = jittered_lattice(side, D);
    let velocities: Vec<Vec3> = jittered_lattice(side, D)
        .iter()
        .zip(&positions)
        .map(|(a, b)| (*a - *b) * 20.0)
        .collect();
    let n = positions.len();
    let cells = Cells::sort(&positions);
    let search_order = springsph_neighbors::cell_order_of(&positions, H).unwrap();
    assert_eq!(
        cells.order,
        search_order.new_to_old(),
        "not the search's cell order"
    );
    let mut sorted = Particles::new(&positions, &velocities, &cells.order);
    let sorted_positions: Vec<Vec3> = (0..n).map(|i| sorted.position(i)).collect();
    let mut search = NeighborSearch::new(H).unwrap();
    let fluid = search.add_set();
    search.enable_search(fluid, &[fluid]).unwrap();
    search.update(&[&sorted_positions]).unwrap();
    let mut accelerations = vec![Vec3::ZERO; n];
    let mut chunks = vec![(Vec::new(), Vec::new()); n.div_ceil(CHUNK)];

    // Both layouts compute the same thing: checked before anything is timed.
    cell_lists(&cells, &sorted, &mut chunks);
    let built: Vec<u32> = chunks
        .iter()
        .flat_map(|(indices, _)| indices.clone())
        .collect();
    let lists = search.neighbors(fluid, fluid).unwrap().clone();
    assert_eq!(
        built,
        lists.indices(),
        "lists from cell ranges differ from the search's"
    );
    list_densities(&lists, &mut sorted);
    let from_lists = sorted.density.clone();
    cell_densities(&cells, &mut sorted);
    assert_close("density", &from_lists, &sorted.density);
    sorted.set_pressures();
    list_forces(&lists, &sorted, &mut accelerations);
    let from_lists: Vec<f32> = accelerations.iter().map(|a| a.length()).collect();
    cell_forces(&cells, &sorted, &mut accelerations);
    let from_cells: Vec<f32> = accelerations.iter().map(|a| a.length()).collect();
    assert_close("acceleration", &from_lists, &from_cells);

    let mut group = c.benchmark_group("wcsph-passes");
    group.sample_size(30);
    group.bench_function("search/update", |b| {
        b.iter(|| search.update(&[black_box(&sorted_positions)]).unwrap())
    });
    group.bench_function("cells/sort", |b| {
        b.iter(|| {
            let cells = Cells::sort(black_box(&positions));
            black_box(Particles::new(&positions, &velocities, &cells.order))
        })
    });
    group.bench_function("cells/build-lists", |b| {
        b.iter(|| cell_lists(&cells, &sorted, &mut chunks))
    });
    group.bench_function("lists/density", |b| {
        b.iter(|| list_densities(&lists, &mut sorted))
    });
    group.bench_function("cells/density", |b| {
        b.iter(|| cell_densities(&cells, &mut sorted))
    });
    group.bench_function("lists/forces", |b| {
        b.iter(|| list_forces(&lists, &sorted, &mut accelerations))
    });
    group.bench_function("cells/forces", |b| {
        b.iter(|| cell_forces(&cells, &sorted, &mut accelerations))
    });
    group.finish();
}

criterion_group!(benches, passes);
criterion_main!(benches);
