//! One whole coupled step of a built scene (fluid with walls, a 30 × 30 membrane resting on it)
//! at 10k, 100k and 500k fluid particles: how the step's cost grows with the fluid.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use springsph_fluid::TimeStepPolicy;
use springsph_scenes::{build, builtin, BodyShape, FixedParticles, Simulation};
use std::time::Duration;

/// Spacing of the fluid (m): the `membrane` scene's.
const D: f32 = 0.01;

/// The `membrane` scene grown to a water block of about `n` particles (2k × k × 2k lattice) in
/// a tank twice as tall, its 30 × 30 sheet (l0 = d/2, implicit, rim free) resting just above
/// the water's centre, at a fixed step of 0.1 ms.
fn scene(n: usize) -> Simulation {
    let k = ((n as f64 / 4.0).cbrt().round() as usize).max(4);
    let size = [2.0 * k as f32 * D, k as f32 * D, 2.0 * k as f32 * D];
    let mut scene = builtin("membrane").unwrap();
    scene.fluid.time_step = TimeStepPolicy::Fixed { dt: 1e-4 };
    scene.tank.max = [size[0], 2.0 * size[1], size[2]];
    scene.water.min = [0.0; 3];
    scene.water.max = size;
    let body = &mut scene.bodies[0];
    let l0 = body.spacing;
    body.shape = BodyShape::Sheet {
        min: [
            0.5 * size[0] - 15.0 * l0,
            size[1] + l0,
            0.5 * size[2] - 15.0 * l0,
        ],
        nx: 30,
        nz: 30,
        layers: 1,
    };
    body.fixed = FixedParticles::None;
    build(&scene).unwrap()
}

fn whole_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("whole-coupled-step");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for n in [10_000usize, 100_000, 500_000] {
        let mut sim = scene(n);
        let fluid = sim.fluid().state().len() as u64;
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
