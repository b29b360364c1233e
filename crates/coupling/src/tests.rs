//! Tests of the coupling: length ratios, and momentum of a coupled fluid and body.

use super::*;
use glam::{DVec3, Vec3};
use proptest::prelude::*;
use springsph_fluid::{
    sampling, Boundary, FluidParams, FluidState, PressureSolver, TimeStepPolicy, WcsphKernels,
};
use springsph_softbody::{shapes, BodyParams, BodyState, Integrator};

/// A fixed-seed xorshift generator of numbers in [−0.5, 0.5).
fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    }
}

fn lattice(side: usize, l0: f32, seed: u64, jitter: f32) -> Vec<Vec3> {
    let mut rand = uniform(seed | 1);
    let mut points = shapes::box_lattice(Vec3::ZERO, side, side, side, l0).unwrap();
    for p in &mut points {
        *p += Vec3::new(rand(), rand(), rand()) * jitter * l0;
    }
    points
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn length_ratio_is_exactly_one_at_rest(side in 2usize..5, seed in any::<u64>(), radius in 1.1f32..2.5) {
        let points = lattice(side, 0.005, seed, 0.3);
        let springs = Springs::by_radius(&points, radius * 0.005, 30.0, 10.0).unwrap();
        for l in length_ratios(&springs, &points) {
            prop_assert_eq!(l, 1.0);
        }
    }

    #[test]
    fn length_ratio_density_falls_under_uniform_stretch(
        side in 2usize..5, seed in any::<u64>(), a in 1.0f32..3.0, b in 1.0f32..3.0,
    ) {
        let points = lattice(side, 0.005, seed, 0.3);
        let springs = Springs::by_radius(&points, 1.6 * 0.005, 30.0, 10.0).unwrap();
        let (small, large) = if a <= b { (a, b) } else { (b, a) };
        let scaled = |f: f32| -> Vec<f32> {
            let moved: Vec<Vec3> = points.iter().map(|p| *p * f).collect();
            length_ratios(&springs, &moved).into_iter().map(|l| l * l * l).collect()
        };
        for (x, y) in scaled(small).iter().zip(scaled(large)) {
            prop_assert!(y <= *x, "L_dens rose from {x} to {y} as the stretch grew");
        }
    }
}

/// A jittered blob of fluid with `sheets` body sheets round it (one under it, a second over
/// it), no gravity, random fluid velocities; WCSPH with the paper's kernels.
fn coupled(seed: u64, speed: f32, integrator: Integrator, sheets: usize) -> CoupledSimulation {
    coupled_with(seed, speed, integrator, sheets, 0)
}

/// The fluid solvers the momentum test runs: WCSPH with each of its kernel pairs, and IISPH.
fn solver_setup(params: &mut FluidParams, which: usize) {
    match which {
        0 => params.wcsph_kernels = WcsphKernels::Muller,
        1 => params.wcsph_kernels = WcsphKernels::CubicSpline,
        _ => params.solver = PressureSolver::iisph(),
    }
}

/// [`coupled`] with the fluid solver `which` of [`solver_setup`].
fn coupled_with(
    seed: u64,
    speed: f32,
    integrator: Integrator,
    sheets: usize,
    which: usize,
) -> CoupledSimulation {
    let d = 0.01;
    let mut fparams = FluidParams::water(d);
    solver_setup(&mut fparams, which);
    fparams.gravity = [0.0; 3];
    fparams.time_step = TimeStepPolicy::Fixed { dt: 2e-4 };
    let mass = sampling::lattice_mass(&fparams).unwrap();
    let blob = lattice(4, d, seed, 0.2);
    let mut fluid_state = FluidState::new(blob, mass, 1000.0).unwrap();
    let mut rand = uniform(seed.wrapping_mul(31) | 1);
    for v in fluid_state.velocities_mut() {
        *v = Vec3::new(rand(), rand(), rand()) * speed;
    }
    let fluid = FluidSolver::new(fparams, fluid_state, Boundary::empty()).unwrap();
    // Body sheets at half the fluid spacing: just under the blob, and just over it.
    let l0 = d / 2.0;
    let bodies = [-0.006f32, 0.036]
        .iter()
        .take(sheets)
        .map(|&y| {
            let sheet = shapes::sheet(Vec3::new(0.0, y, 0.0), 7, 7, 1, l0).unwrap();
            let state = BodyState::new(sheet, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
            let springs = Springs::by_radius(state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
            weightless(state, springs, integrator, l0)
        })
        .collect();
    CoupledSimulation::new(fluid, bodies, CouplingParams::default()).unwrap()
}

fn total_momentum(sim: &CoupledSimulation) -> (DVec3, f64) {
    let f = sim.fluid().state();
    let bodies = sim
        .bodies()
        .iter()
        .flat_map(|b| b.state().velocities().iter().zip(b.state().masses()));
    let mut p = DVec3::ZERO;
    let mut scale = 0.0;
    for (v, &m) in f.velocities().iter().zip(f.masses()).chain(bodies) {
        p += v.as_dvec3() * f64::from(m);
        scale += f64::from(m) * f64::from(v.length());
    }
    (p, scale)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn coupled_momentum_is_conserved(
        seed in any::<u64>(), speed in 0.05f32..0.5, implicit in any::<bool>(), sheets in 1usize..=2,
        which in 0usize..3,
    ) {
        let integrator = if implicit {
            Integrator::ImplicitEuler
        } else {
            Integrator::SymplecticEuler { max_substeps: 100_000 }
        };
        let mut sim = coupled_with(seed, speed, integrator, sheets, which);
        let (p0, mut scale) = total_momentum(&sim);
        for _ in 0..100 {
            sim.step().unwrap();
            scale = scale.max(total_momentum(&sim).1);
        }
        // The fluid and the body really interacted.
        for k in 0..sheets {
            let range = sim.body_range(k);
            prop_assert!(sim.fluid().partner_forces()[range].iter().any(|f| f.length() > 0.0)
                || sim.bodies()[k].state().velocities().iter().any(|v| v.length() > 0.0));
        }
        let drift = (total_momentum(&sim).0 - p0).length() / scale;
        prop_assert!(drift <= 1e-5, "coupled momentum drift {drift}");
    }
}

#[test]
fn a_fluid_alone_steps_and_bad_clamps_are_refused() {
    let params = FluidParams::water(0.02);
    let mass = sampling::lattice_mass(&params).unwrap();
    let fluid = || {
        let state = FluidState::new(vec![Vec3::ZERO, Vec3::X * 0.01], mass, 1000.0).unwrap();
        FluidSolver::new(params.clone(), state, Boundary::empty()).unwrap()
    };
    let mut sim = CoupledSimulation::new(fluid(), Vec::new(), CouplingParams::default()).unwrap();
    assert!(sim.step().unwrap() > 0.0);
    assert!(sim.bodies().is_empty());
    assert_eq!(sim.body_range(0), 0..0);
    let bad = CouplingParams {
        min_length_ratio_density: 2.0,
        ..CouplingParams::default()
    };
    assert!(CoupledSimulation::new(fluid(), Vec::new(), bad).is_err());
}

#[test]
fn a_restored_snapshot_replays_the_same_steps_bit_for_bit() {
    for integrator in [
        Integrator::ImplicitEuler,
        Integrator::SymplecticEuler { max_substeps: 1000 },
    ] {
        let mut sim = coupled(7, 0.3, integrator, 1);
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let snapshot = sim.snapshot();
        let run = |sim: &mut CoupledSimulation| {
            for _ in 0..10 {
                sim.step().unwrap();
            }
            (
                sim.fluid().state().positions().to_vec(),
                sim.bodies()[0].state().velocities().to_vec(),
                sim.time(),
            )
        };
        let first = run(&mut sim);
        // Restore into a fresh simulation built the same way.
        let mut fresh = coupled(7, 0.3, integrator, 1);
        fresh.restore(&snapshot).unwrap();
        assert_eq!(run(&mut fresh), first);
        // And into the same one, after it ran on.
        sim.restore(&snapshot).unwrap();
        assert_eq!(run(&mut sim), first);
    }
}

#[test]
fn a_snapshot_of_another_simulation_is_refused() {
    let mut sim = coupled(1, 0.1, Integrator::ImplicitEuler, 1);
    let mut snapshot = sim.snapshot();
    snapshot.fluid.positions.pop();
    assert!(sim.restore(&snapshot).is_err());
    let mut snapshot = sim.snapshot();
    snapshot.bodies.clear();
    assert!(sim.restore(&snapshot).is_err());
}

/// Two fluid particles a metre from the bodies of the contact tests, without gravity, at a
/// fixed step of 0.1 ms: the bodies' partner set needs a fluid, which must not touch them.
fn far_fluid() -> FluidSolver {
    let mut params = FluidParams::water(0.02);
    params.gravity = [0.0; 3];
    params.time_step = TimeStepPolicy::Fixed { dt: 1e-4 };
    let mass = sampling::lattice_mass(&params).unwrap();
    let far = vec![Vec3::splat(1.0), Vec3::splat(1.0) + Vec3::X * 0.02];
    let state = FluidState::new(far, mass, 1000.0).unwrap();
    FluidSolver::new(params, state, Boundary::empty()).unwrap()
}

/// A body without gravity, for the contact tests (Akinci volumes, contact distance `l0`).
fn weightless(state: BodyState, springs: Springs, integrator: Integrator, l0: f32) -> CoupledBody {
    let params = BodyParams {
        gravity: [0.0; 3],
        integrator,
    };
    CoupledBody::akinci(SoftBody::new(state, springs, params).unwrap(), l0)
}

/// Two one-particle bodies (l0 = 5 mm) closing head-on at `speed` each, far from a fluid of
/// two particles; the smallest distance between them over 0.04 s.
fn head_on(speed: f32, contact: bool) -> (f32, CoupledSimulation) {
    let fluid = far_fluid();
    let l0 = 0.005;
    let one = |x: f32, v: f32| {
        let mut state = BodyState::new(vec![Vec3::new(x, 0.0, 0.0)], 1e-4).unwrap();
        state.velocities_mut()[0] = Vec3::new(v, 0.0, 0.0);
        let springs = Springs::from_pairs(1, &[], vec![], vec![], vec![]).unwrap();
        weightless(state, springs, Integrator::ImplicitEuler, l0)
    };
    let coupling = CouplingParams {
        body_contact: contact,
        ..CouplingParams::default()
    };
    let mut sim =
        CoupledSimulation::new(fluid, vec![one(0.0, speed), one(0.012, -speed)], coupling).unwrap();
    let mut closest = f32::INFINITY;
    for _ in 0..400 {
        sim.step().unwrap();
        let (a, b) = (
            sim.bodies()[0].state().positions()[0],
            sim.bodies()[1].state().positions()[0],
        );
        closest = closest.min((a - b).length());
    }
    (closest, sim)
}

#[test]
fn bodies_that_no_spring_joins_touch_and_keep_their_momentum() {
    // Closing at 2 × 0.5 m/s, far below the sound speed: the contact's work from r_c to r_c/2
    // (7/24 μ c²) stops them before they come within half a spacing.
    let (closest, sim) = head_on(0.5, true);
    assert!(closest > 0.5 * 0.005, "came within {closest} m");
    let v = |k: usize| sim.bodies()[k].state().velocities()[0].x;
    // Equal masses, equal and opposite forces: they bounce back with opposite velocities.
    assert!(v(0) < 0.0 && v(1) > 0.0, "{} {}", v(0), v(1));
    assert!((v(0) + v(1)).abs() < 1e-6 * v(1).abs().max(1.0));
    // Of two bodies without springs every pair counts: the closest is their distance (from
    // the last step's lists, which hold them: they are within the support radius).
    let (a, b) = (
        sim.bodies()[0].state().positions()[0],
        sim.bodies()[1].state().positions()[0],
    );
    assert_eq!(sim.closest_contact(), (a - b).length());
    // Without contact they pass through each other.
    let (closest, _) = head_on(0.5, false);
    assert!(
        closest < 0.05 * 0.005,
        "without contact they stayed {closest} m apart"
    );
}

/// Two particles joined by a zero-stiffness spring, 1 mm apart (a fifth of their contact
/// distance), after one step, with the spring-aware search on or off.
fn compressed_pair(spring_aware_search: bool) -> CoupledSimulation {
    let fluid = far_fluid();
    let state = BodyState::new(vec![Vec3::ZERO, Vec3::new(0.001, 0.0, 0.0)], 1e-4).unwrap();
    let springs = Springs::by_radius(state.positions(), 0.0015, 0.0, 0.0).unwrap();
    let body = weightless(state, springs, Integrator::ImplicitEuler, 0.005);
    let coupling = CouplingParams {
        spring_aware_search,
        ..CouplingParams::default()
    };
    let mut sim = CoupledSimulation::new(fluid, vec![body], coupling).unwrap();
    sim.step().unwrap();
    sim
}

#[test]
fn spring_partners_never_touch_however_close() {
    // The spring-aware search keeps a compressed spring pair out of each other's contact
    // lists, so only the spring acts (Fig. 1): zero-stiffness springs, nothing moves them.
    let sim = compressed_pair(true);
    assert!(sim.bodies()[0]
        .state()
        .velocities()
        .iter()
        .all(|v| *v == Vec3::ZERO));
    assert_eq!(sim.closest_contact(), f32::INFINITY);
    // Without the filter the partners collide too: contact pushes them apart, equal and
    // opposite, on top of whatever their spring does.
    let sim = compressed_pair(false);
    let v = sim.bodies()[0].state().velocities();
    assert!(v[0].x < 0.0 && v[1].x > 0.0, "{v:?}");
    assert!((v[0].x + v[1].x).abs() <= 1e-6 * v[1].x);
    // Spring partners are no contact pairs of `closest_contact` either way.
    assert_eq!(sim.closest_contact(), f32::INFINITY);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    #[test]
    fn contact_between_bodies_keeps_the_momentum(
        seed in any::<u64>(), speed in 0.05f32..0.5, gap in 0.5f32..0.95, implicit in any::<bool>(),
    ) {
        // Two 7 × 7 sheets `gap` spacings apart (within each other's contact distance),
        // random velocities, a fluid a metre away: only springs and contact act.
        let l0 = 0.005;
        let integrator = if implicit {
            Integrator::ImplicitEuler
        } else {
            Integrator::SymplecticEuler { max_substeps: 100_000 }
        };
        let mut rand = uniform(seed | 1);
        let bodies = [0.0f32, gap * l0]
            .iter()
            .map(|&y| {
                let sheet = shapes::sheet(Vec3::new(0.0, y, 0.0), 7, 7, 1, l0).unwrap();
                let mut state = BodyState::new(sheet, shapes::particle_mass(1.1, l0).unwrap()).unwrap();
                for v in state.velocities_mut() {
                    *v = Vec3::new(rand(), rand(), rand()) * speed;
                }
                let springs = Springs::by_radius(state.positions(), 2.1 * l0, 30.0, 10.0).unwrap();
                weightless(state, springs, integrator, l0)
            })
            .collect();
        let mut sim = CoupledSimulation::new(far_fluid(), bodies, CouplingParams::default()).unwrap();
        let (p0, mut scale) = total_momentum(&sim);
        let mut closest = f32::INFINITY;
        for _ in 0..100 {
            sim.step().unwrap();
            scale = scale.max(total_momentum(&sim).1);
            closest = closest.min(sim.closest_contact());
        }
        // They were in contact: some pair came within a spacing.
        prop_assert!(closest < l0, "closest {closest}");
        let drift = (total_momentum(&sim).0 - p0).length() / scale;
        prop_assert!(drift <= 1e-5, "momentum drift {drift} with contact");
    }
}
