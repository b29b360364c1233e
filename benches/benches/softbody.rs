//! Mass-spring body costs: the explicit spring + damper force pass (springs per second), and
//! one linearly implicit step (assembly + sparse Cholesky + solve) against body size.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use springsph_softbody::{shapes, BodyParams, BodyState, Integrator, SoftBody, Springs};
use std::time::Duration;

/// A cubic lattice body of `side³` particles, spacing 5 mm, the paper's membrane springs
/// (k = 30 N/m, d = 10 N·s/m) to every particle within 2.1 l0 (32 per interior particle).
fn lattice_body(side: usize, integrator: Integrator) -> SoftBody {
    let l0 = 0.005;
    let points = shapes::box_lattice(Vec3::ZERO, side, side, side, l0).unwrap();
    let state = BodyState::new(points, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
    let springs = Springs::by_radius(state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
    SoftBody::new(
        state,
        springs,
        BodyParams {
            integrator,
            ..BodyParams::default()
        },
    )
    .unwrap()
}

fn forces(c: &mut Criterion) {
    let mut group = c.benchmark_group("softbody-spring-forces");
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(1));
    for side in [10usize, 22, 46] {
        let mut body = lattice_body(side, Integrator::ImplicitEuler);
        // Throughput counts springs: each is evaluated once, then gathered by both ends.
        let springs = body.springs().len() as u64;
        group.throughput(Throughput::Elements(springs));
        group.bench_function(
            BenchmarkId::new("per-spring-then-gather", body.state().len()),
            |b| b.iter(|| body.compute_forces()),
        );
    }
    group.finish();
}

fn implicit_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("softbody-implicit-step");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for side in [5usize, 10, 16] {
        let mut body = lattice_body(side, Integrator::ImplicitEuler);
        body.step(1e-3).unwrap(); // symbolic factorisation, reused afterwards
        group.throughput(Throughput::Elements(body.state().len() as u64));
        group.bench_function(BenchmarkId::new("dt=1ms", body.state().len()), |b| {
            b.iter(|| body.step(1e-3).unwrap())
        });
    }
    // Membranes (the paper's Fig. 2 body): two-dimensional, so the Cholesky factor stays sparse.
    for side in [30usize, 60] {
        let l0 = 0.005;
        let points = shapes::sheet(Vec3::ZERO, side, side, 1, l0).unwrap();
        let state = BodyState::new(points, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
        let springs = Springs::by_radius(state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
        let params = BodyParams {
            integrator: Integrator::ImplicitEuler,
            ..BodyParams::default()
        };
        let mut body = SoftBody::new(state, springs, params).unwrap();
        body.step(1e-3).unwrap();
        group.throughput(Throughput::Elements(body.state().len() as u64));
        group.bench_function(BenchmarkId::new("sheet-dt=1ms", body.state().len()), |b| {
            b.iter(|| body.step(1e-3).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, forces, implicit_step);
criterion_main!(benches);
