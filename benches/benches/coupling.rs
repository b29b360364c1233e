//! What the coupling layer costs: a fluid-only scene stepped through `CoupledSimulation`
//! against the same fluid stepped by `FluidSolver` directly (they should cost the same: no
//! partner set is registered without a body), and one coupled step with a membrane.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use springsph_coupling::{CoupledBody, CoupledSimulation, CouplingParams};
use springsph_fluid::{sampling, Boundary, FluidParams, FluidSolver, FluidState, TimeStepPolicy};
use springsph_softbody::{shapes, BodyParams, BodyState, Integrator, SoftBody, Springs};
use std::time::Duration;

/// Water 0.1 m deep in a 0.2 m × 0.2 m tank (d = 1 cm: 4,000 fluid particles), fixed step.
fn tank() -> FluidSolver {
    let d = 0.01;
    let mut params = FluidParams::water(d);
    params.time_step = TimeStepPolicy::Fixed { dt: 2e-4 };
    let water = sampling::block(Vec3::ZERO, Vec3::new(0.2, 0.1, 0.2), d).unwrap();
    let walls = sampling::box_tank(Vec3::ZERO, Vec3::new(0.2, 0.2, 0.2), d, 2, false).unwrap();
    let mass = sampling::lattice_mass(&params).unwrap();
    let state = FluidState::new(water, mass, params.rest_density).unwrap();
    let boundary = Boundary::with_volume(walls, mass / params.rest_density).unwrap();
    FluidSolver::new(params, state, boundary).unwrap()
}

/// A 30 × 30 membrane (l0 = 5 mm) of the paper's Fig. 2 springs just above the water.
fn membrane() -> SoftBody {
    let l0 = 0.005;
    let points = shapes::sheet(Vec3::new(0.025, 0.11, 0.025), 30, 30, 1, l0).unwrap();
    let state = BodyState::new(points, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
    let springs = Springs::by_radius(state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
    let params = BodyParams {
        integrator: Integrator::ImplicitEuler,
        ..BodyParams::default()
    };
    SoftBody::new(state, springs, params).unwrap()
}

fn fluid_only(c: &mut Criterion) {
    let mut group = c.benchmark_group("coupling-overhead");
    group.sample_size(20);
    group.warm_up_time(Duration::from_secs(1));
    let mut direct = tank();
    let n = direct.state().len() as u64;
    group.throughput(Throughput::Elements(n));
    group.bench_function(BenchmarkId::new("fluid-solver-step", n), |b| {
        b.iter(|| direct.step().unwrap())
    });
    let mut coupled =
        CoupledSimulation::new(tank(), Vec::new(), CouplingParams::default()).unwrap();
    group.bench_function(BenchmarkId::new("coupled-step-fluid-only", n), |b| {
        b.iter(|| coupled.step().unwrap())
    });
    let mut with_body = CoupledSimulation::new(
        tank(),
        vec![CoupledBody::akinci(membrane(), 0.005)],
        CouplingParams::default(),
    )
    .unwrap();
    group.bench_function(BenchmarkId::new("coupled-step-with-membrane-900", n), |b| {
        b.iter(|| with_body.step().unwrap())
    });
    group.finish();
}

criterion_group!(benches, fluid_only);
criterion_main!(benches);
