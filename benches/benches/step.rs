//! One whole coupled step (fluid with walls, a 30 × 30 membrane resting on it, the coupling)
//! at 10k, 100k and 500k fluid particles: how the step's cost grows with the fluid.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use springsph_coupling::{CoupledSimulation, CouplingParams};
use springsph_fluid::{sampling, Boundary, FluidParams, FluidSolver, FluidState, TimeStepPolicy};
use springsph_softbody::{shapes, BodyParams, BodyState, Integrator, SoftBody, Springs};
use std::time::Duration;

/// Spacing of the fluid (m).
const D: f32 = 0.01;

/// A water block of about `n` particles (2k × k × 2k lattice) in a tank twice as tall, with a
/// 30 × 30 membrane (l0 = d/2, implicit) just above the water's centre.
fn scene(n: usize) -> CoupledSimulation {
    let k = ((n as f64 / 4.0).cbrt().round() as usize).max(4);
    let size = Vec3::new(2.0 * k as f32 * D, k as f32 * D, 2.0 * k as f32 * D);
    let mut params = FluidParams::water(D);
    params.time_step = TimeStepPolicy::Fixed { dt: 1e-4 };
    let water = sampling::block(Vec3::ZERO, size, D).unwrap();
    let tank = Vec3::new(size.x, 2.0 * size.y, size.z);
    let walls = sampling::box_tank(Vec3::ZERO, tank, D, 2, false).unwrap();
    let mass = sampling::lattice_mass(&params).unwrap();
    let state = FluidState::new(water, mass, params.rest_density).unwrap();
    let boundary = Boundary::with_volume(walls, mass / params.rest_density).unwrap();
    let fluid = FluidSolver::new(params, state, boundary).unwrap();
    let l0 = 0.5 * D;
    let corner = Vec3::new(
        0.5 * size.x - 15.0 * l0,
        size.y + l0,
        0.5 * size.z - 15.0 * l0,
    );
    let points = shapes::sheet(corner, 30, 30, 1, l0).unwrap();
    let body_state = BodyState::new(points, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
    let springs = Springs::by_radius(body_state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
    let body = SoftBody::new(
        body_state,
        springs,
        BodyParams {
            integrator: Integrator::ImplicitEuler,
            ..BodyParams::default()
        },
    )
    .unwrap();
    CoupledSimulation::new(Some(fluid), Some(body), CouplingParams::default()).unwrap()
}

fn whole_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("whole-coupled-step");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for n in [10_000usize, 100_000, 500_000] {
        let mut sim = scene(n);
        let fluid = sim.fluid().map_or(0, |f| f.state().len()) as u64;
        // A few steps first, so that the measured ones see a settled neighbour layout.
        for _ in 0..3 {
            sim.step().unwrap();
        }
        group.throughput(Throughput::Elements(fluid));
        group.bench_function(BenchmarkId::from_parameter(fluid), |b| {
            b.iter(|| sim.step().unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, whole_step);
criterion_main!(benches);
