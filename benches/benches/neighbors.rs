//! Neighbour-list build + query on jittered lattices (spacing h/2, ~33 neighbours each), stored
//! in cell order as a simulation keeps them, with and without the spring-aware pair filter;
//! every update rebins (the points move by an ulp between updates). With the Verlet skin: the
//! filter of its candidates, and the partial refresh of a few fast particles.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use springsph_benches::{jittered_lattice, lattice_springs};
use springsph_neighbors::{NeighborSearch, PairFilter, Permutation};
use std::time::Duration;

const RADIUS: f32 = 0.02;

/// The lattice reordered into the grid's cell order, with its springs remapped alike.
fn cell_ordered(side: usize) -> (Vec<Vec3>, Vec<(u32, u32)>) {
    let spacing = RADIUS / 2.0;
    let mut points = jittered_lattice(side, spacing);
    let springs = lattice_springs(&points, side, spacing, 1.5 * spacing);
    let mut search = NeighborSearch::new(RADIUS).unwrap();
    let s = search.add_set();
    search.update(&[&points]).unwrap();
    let perm: Permutation = search.cell_order(s).unwrap();
    perm.apply_all(&mut [&mut points]).unwrap();
    let mut flat: Vec<u32> = springs.iter().flat_map(|&(i, j)| [i, j]).collect();
    perm.remap_indices(&mut flat).unwrap();
    let springs = flat.chunks(2).map(|p| (p[0], p[1])).collect();
    (points, springs)
}

fn neighbors(c: &mut Criterion) {
    let mut group = c.benchmark_group("neighbors-build-query");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for side in [22usize, 47, 100] {
        let (points, springs) = cell_ordered(side);
        let n = points.len();
        // Updates alternate between the points and a copy with one point moved by an ulp, as
        // a moving set: the search keeps the bins of a set whose points did not move at all.
        let mut nudged = points.clone();
        nudged[n / 2].x = f32::from_bits(nudged[n / 2].x.to_bits() + 1);
        let sets = [points.clone(), nudged];
        let mut turn = 0usize;
        let mut next = move || {
            turn ^= 1;
            turn
        };
        group.throughput(Throughput::Elements(n as u64));
        {
            // The grid build alone (counting sort, no neighbour lists).
            let mut search = NeighborSearch::new(RADIUS).unwrap();
            search.add_set();
            search.update(&[&points]).unwrap();
            group.bench_with_input(BenchmarkId::new("grid-only", n), &sets, |b, sets| {
                b.iter(|| search.update(&[&sets[next()]]).unwrap())
            });
        }
        {
            // With a Verlet skin of 0.2 radius and moves far below it: every update filters
            // the candidate lists by the current distances and never rescans the grid.
            let mut search = NeighborSearch::new(RADIUS).unwrap();
            let s = search.add_set();
            search.enable_search(s, &[s]).unwrap();
            search.set_skin(0.2 * RADIUS).unwrap();
            search.update(&[&points]).unwrap();
            group.bench_with_input(BenchmarkId::new("skin-filter", n), &sets, |b, sets| {
                b.iter(|| search.update(&[&sets[next()]]).unwrap())
            });
        }
        {
            // With the skin and one particle in twenty moved 0.15 and 0.16 radius from the
            // last scan (past half the skin), the rest still: every update refreshes those
            // few and filters everyone else's candidates, without rescanning.
            let mut search = NeighborSearch::new(RADIUS).unwrap();
            let s = search.add_set();
            search.enable_search(s, &[s]).unwrap();
            search.set_skin(0.2 * RADIUS).unwrap();
            search.update(&[&points]).unwrap();
            let moved = |by: f32| {
                let mut moved = points.clone();
                for p in moved.iter_mut().step_by(20) {
                    p.x += by * RADIUS;
                }
                moved
            };
            let refreshed = [moved(0.15), moved(0.16)];
            group.bench_with_input(
                BenchmarkId::new("skin-refresh", n),
                &refreshed,
                |b, sets| b.iter(|| search.update(&[&sets[next()]]).unwrap()),
            );
            assert_eq!(
                search.counts().rebuilds,
                1,
                "the refresh bench never rescans"
            );
        }
        for filtered in [false, true] {
            let mut search = NeighborSearch::new(RADIUS).unwrap();
            let s = search.add_set();
            search.enable_search(s, &[s]).unwrap();
            if filtered {
                let filter = PairFilter::from_pairs(n, &springs).unwrap();
                search.set_pair_filter(s, Some(filter)).unwrap();
            }
            // Warm the buffers: a simulation reuses them step after step.
            search.update(&[&points]).unwrap();
            let label = if filtered {
                "spring-filter"
            } else {
                "no-filter"
            };
            group.bench_with_input(BenchmarkId::new(label, n), &sets, |b, sets| {
                b.iter(|| search.update(&[&sets[next()]]).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, neighbors);
criterion_main!(benches);
