//! Unit and property tests of the fluid step.

use super::*;
use glam::{DVec3, Vec3};
use proptest::prelude::*;

fn jittered_blob(side: usize, spacing: f32, seed: u64, speed: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut state = seed | 1;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    };
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    for z in 0..side {
        for y in 0..side {
            for x in 0..side {
                let base = Vec3::new(x as f32, y as f32, z as f32) * spacing;
                positions.push(base + Vec3::new(rand(), rand(), rand()) * 0.4 * spacing);
                velocities.push(Vec3::new(rand(), rand(), rand()) * 2.0 * speed);
            }
        }
    }
    (positions, velocities)
}

fn free_blob_solver(seed: u64, speed: f32, viscosity: f32) -> FluidSolver {
    blob_solver_with_reorder(seed, speed, viscosity, 32)
}

fn blob_solver_with_reorder(seed: u64, speed: f32, viscosity: f32, reorder: u32) -> FluidSolver {
    blob_solver_with(seed, speed, viscosity, reorder, WcsphKernels::Muller)
}

/// A free jittered blob (no gravity, no walls) with random velocities, stepped by WCSPH with
/// `kernels`.
fn blob_solver_with(
    seed: u64,
    speed: f32,
    viscosity: f32,
    reorder: u32,
    kernels: WcsphKernels,
) -> FluidSolver {
    let mut params = FluidParams::water(0.01);
    params.wcsph_kernels = kernels;
    params.reorder_interval = reorder;
    params.gravity = [0.0; 3];
    params.viscosity = viscosity;
    params.time_step = TimeStepPolicy::Fixed { dt: 1e-4 };
    let mass = sampling::lattice_mass(&params).unwrap();
    let (positions, velocities) = jittered_blob(6, 0.01, seed, speed);
    let mut state = FluidState::new(positions, mass, params.rest_density).unwrap();
    state.velocities_mut().copy_from_slice(&velocities);
    FluidSolver::new(params, state, Boundary::empty()).unwrap()
}

pub(crate) fn momentum_scale(solver: &FluidSolver) -> f64 {
    let s = solver.state();
    (0..s.len())
        .map(|i| f64::from(s.masses()[i]) * f64::from(s.velocities()[i].length()))
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn linear_momentum_is_conserved_without_gravity_and_walls(
        seed in any::<u64>(), speed in 0.01f32..1.0, cubic in any::<bool>(),
    ) {
        let kernels = if cubic { WcsphKernels::CubicSpline } else { WcsphKernels::Muller };
        let mut solver = blob_solver_with(seed, speed, 0.01, 32, kernels);
        let p0 = solver.diagnostics().momentum;
        let mut scale = momentum_scale(&solver);
        for _ in 0..100 {
            solver.step().unwrap();
            scale = scale.max(momentum_scale(&solver));
        }
        let drift = (solver.diagnostics().momentum - p0).length() / scale;
        prop_assert!(drift <= 1e-5, "relative momentum drift {drift}");
    }

    #[test]
    fn angular_momentum_is_conserved_without_viscosity(
        seed in any::<u64>(), speed in 0.01f32..1.0, cubic in any::<bool>(),
    ) {
        let kernels = if cubic { WcsphKernels::CubicSpline } else { WcsphKernels::Muller };
        let mut solver = blob_solver_with(seed, speed, 0.0, 32, kernels);
        let l0 = solver.angular_momentum();
        // Scale: Σ m |x| |v|, the largest the angular momentum could be.
        let scale = |s: &FluidSolver| -> f64 {
            let st = s.state();
            (0..st.len()).map(|i| f64::from(st.masses()[i]) * f64::from(st.positions()[i].length()) * f64::from(st.velocities()[i].length())).sum()
        };
        let mut biggest = scale(&solver);
        for _ in 0..100 {
            solver.step().unwrap();
            biggest = biggest.max(scale(&solver));
        }
        let drift = (solver.angular_momentum() - l0).length() / biggest;
        prop_assert!(drift <= 1e-5, "relative angular momentum drift {drift}");
    }
}

#[test]
fn lattice_mass_gives_rest_density_inside_a_block() {
    // With either kernel pair: the masses are calibrated on poly6, and the cubic spline is
    // scaled to sum a lattice as poly6 does.
    for kernels in [WcsphKernels::Muller, WcsphKernels::CubicSpline] {
        let mut params = FluidParams::water(0.01);
        params.wcsph_kernels = kernels;
        let mass = sampling::lattice_mass(&params).unwrap();
        let block = sampling::block(Vec3::ZERO, Vec3::splat(0.1), 0.01).unwrap();
        let centre = block
            .iter()
            .position(|p| (*p - Vec3::splat(0.055)).length() < 1e-4)
            .unwrap();
        let state = FluidState::new(block, mass, params.rest_density).unwrap();
        let mut params0 = params.clone();
        params0.gravity = [0.0; 3];
        params0.time_step = TimeStepPolicy::Fixed { dt: 1e-9 };
        let mut solver = FluidSolver::new(params0, state, Boundary::empty()).unwrap();
        solver.step().unwrap();
        let rho = solver.state().densities()[centre];
        assert!(
            (rho - 1000.0).abs() < 0.01,
            "{kernels:?}: interior density {rho}"
        );
    }
}

#[test]
fn walls_hold_water_in_a_closed_tank() {
    // A column dropped in a closed tank splashes around but no particle leaves: none crosses
    // the centres of the first wall layer, d/2 behind the wall's surface.
    let params = FluidParams::water(0.02);
    let d = params.particle_spacing;
    let fluid = sampling::block(Vec3::ZERO, Vec3::new(0.1, 0.2, 0.1), d).unwrap();
    let mass = sampling::lattice_mass(&params).unwrap();
    let state = FluidState::new(fluid, mass, params.rest_density).unwrap();
    let (lo, hi) = (Vec3::ZERO, Vec3::new(0.3, 0.3, 0.1));
    let walls = sampling::box_tank(lo, hi, d, 2, false).unwrap();
    let boundary = Boundary::with_volume(walls, mass / params.rest_density).unwrap();
    let mut solver = FluidSolver::new(params, state, boundary).unwrap();
    while solver.time() < 0.5 {
        solver.step().unwrap();
    }
    let (lo, hi) = (lo - Vec3::splat(d / 2.0), hi + Vec3::splat(d / 2.0));
    for p in solver.state().positions() {
        assert!(p.cmpgt(lo).all() && p.cmplt(hi).all(), "escaped to {p}");
    }
}

#[test]
fn a_run_is_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut solver = blob_solver_with_reorder(7, 0.5, 0.01, 5);
            let mut cubic = blob_solver_with(7, 0.5, 0.01, 5, WcsphKernels::CubicSpline);
            for _ in 0..40 {
                solver.step().unwrap();
                cubic.step().unwrap();
            }
            (solver.state().clone(), cubic.state().clone())
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_parameters_are_errors() {
    let mut p = FluidParams::water(0.01);
    p.support_radius = 0.005;
    assert!(matches!(
        p.validate(),
        Err(FluidError::InvalidParameter {
            name: "support_radius",
            ..
        })
    ));
    let mut p = FluidParams::water(0.01);
    p.time_step = TimeStepPolicy::Fixed { dt: -1.0 };
    assert!(p.validate().is_err());
    assert!(FluidState::new(vec![Vec3::ZERO], 0.0, 1000.0).is_err());
    assert!(sampling::block(Vec3::ONE, Vec3::ZERO, 0.1).is_err());
    assert!(FluidParams::water(f32::NAN).validate().is_err());
}

#[test]
fn a_nan_injected_into_the_state_is_reported() {
    let mut solver = free_blob_solver(3, 0.1, 0.01);
    solver.state_mut().velocities_mut()[5] = Vec3::NAN;
    let err = solver.step().unwrap_err();
    assert!(matches!(err, FluidError::Diverged { .. }), "{err}");
}

#[test]
fn momentum_of_a_still_fluid_is_zero() {
    let solver = free_blob_solver(1, 0.0, 0.01);
    assert_eq!(solver.diagnostics().momentum, DVec3::ZERO);
}

#[derive(Clone, Copy)]
enum Walls {
    None,
    LatticeTwoLayers,
    AkinciOneLayer,
}

fn resting_block_max_speed(walls: Walls, steps: usize) -> f64 {
    let mut params = FluidParams::water(0.01);
    params.gravity = [0.0; 3];
    let d = params.particle_spacing;
    let (lo, hi) = (Vec3::ZERO, Vec3::new(0.1, 0.1, 0.1));
    let mass = sampling::lattice_mass(&params).unwrap();
    let state = FluidState::new(sampling::block(lo, hi, d).unwrap(), mass, 1000.0).unwrap();
    let boundary = match walls {
        Walls::None => Boundary::empty(),
        Walls::LatticeTwoLayers => Boundary::with_volume(
            sampling::box_tank(lo, hi, d, 2, false).unwrap(),
            mass / params.rest_density,
        )
        .unwrap(),
        Walls::AkinciOneLayer => Boundary::new(
            sampling::box_tank(lo, hi, d, 1, false).unwrap(),
            params.support_radius,
        )
        .unwrap(),
    };
    let mut solver = FluidSolver::new(params, state, boundary).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..steps {
        solver.step().unwrap();
        worst = worst.max(solver.diagnostics().max_speed);
    }
    worst
}

#[test]
fn a_resting_block_without_gravity_stays_at_rest() {
    let free = resting_block_max_speed(Walls::None, 200);
    assert!(free < 1e-3, "free block reached {free} m/s");
    let walled = resting_block_max_speed(Walls::LatticeTwoLayers, 200);
    assert!(walled < 1e-3, "block in a full tank reached {walled} m/s");
    // Single-layer Akinci walls are stable but not at rest: see the `Boundary` docs.
    let akinci = resting_block_max_speed(Walls::AkinciOneLayer, 200);
    assert!(
        akinci.is_finite() && akinci > walled,
        "Akinci one layer: {akinci} m/s"
    );
}

/// Water 0.1 m on a side at spacing 0.01 m, with gravity and nothing to stand on.
fn free_falling_block() -> FluidSolver {
    let params = FluidParams::water(0.01);
    let mass = sampling::lattice_mass(&params).unwrap();
    let block = sampling::block(Vec3::ZERO, Vec3::splat(0.1), 0.01).unwrap();
    let state = FluidState::new(block, mass, 1000.0).unwrap();
    FluidSolver::new(params, state, Boundary::empty()).unwrap()
}

#[test]
fn a_free_falling_block_falls_as_one() {
    let mut solver = free_falling_block();
    while solver.time() < 0.1 {
        solver.step().unwrap();
    }
    let expected = 9.81 * solver.time();
    for v in solver.state().velocities() {
        assert!(
            (f64::from(v.length()) - expected).abs() < 1e-3 * expected,
            "{v} vs free fall {expected}"
        );
    }
}

#[test]
fn a_free_falling_block_trades_potential_for_kinetic_energy() {
    let mut solver = free_falling_block();
    let start = solver.diagnostics();
    // Σ m (−g·x) by hand: the block's centre is at 0.05 m, so E_p = M g 0.05.
    let total_mass: f64 = solver.state().masses().iter().map(|&m| f64::from(m)).sum();
    let by_hand = total_mass * 9.81 * 0.05;
    assert!(
        (start.potential_energy - by_hand).abs() < 1e-5 * by_hand,
        "{} against {by_hand}",
        start.potential_energy
    );
    let mut largest_dt = 0.0f64;
    while solver.time() < 0.1 {
        largest_dt = largest_dt.max(f64::from(solver.step().unwrap().dt));
    }
    let now = solver.diagnostics();
    // Semi-implicit Euler moves each particle by g t_k Δt_k in step k (t_k: the step's end),
    // so the block falls Σ g t_k Δt_k against the exact ∫ g t dt: its mechanical energy falls
    // by `M g² Σ Δt_k²/2 ≤ KE Δt_max / t`, no more; a sign error in either energy would miss
    // by 2 KE.
    let gained = (now.kinetic_energy + now.potential_energy)
        - (start.kinetic_energy + start.potential_energy);
    let bound = now.kinetic_energy * largest_dt / solver.time();
    assert!(
        gained.abs() <= bound,
        "mechanical energy changed by {gained} J, bound {bound} J"
    );
    assert!(now.kinetic_energy > 0.0 && now.potential_energy < start.potential_energy);
}

/// The step's own largest speed is the largest `|v|` of the velocities it left, bit for bit,
/// with WCSPH and IISPH, and a restore recomputes it from the restored velocities.
#[test]
fn the_last_steps_max_speed_is_the_largest_speed_it_left() {
    let largest = |solver: &FluidSolver| {
        solver
            .state()
            .velocities()
            .iter()
            .map(|v| v.length())
            .fold(0.0f32, f32::max)
    };
    for iisph in [false, true] {
        let mut solver = free_blob_solver(11, 0.5, 0.01);
        if iisph {
            let mut params = solver.params().clone();
            params.solver = PressureSolver::iisph();
            solver = FluidSolver::new(params, solver.state().clone(), Boundary::empty()).unwrap();
        }
        assert_eq!(solver.last_step_max_speed(), 0.0);
        let snapshot = solver.snapshot();
        for _ in 0..5 {
            solver.step().unwrap();
            let speed = solver.last_step_max_speed();
            assert!(speed > 0.0);
            assert_eq!(
                speed.to_bits(),
                largest(&solver).to_bits(),
                "iisph: {iisph}"
            );
        }
        solver.restore(&snapshot).unwrap();
        assert_eq!(
            solver.last_step_max_speed().to_bits(),
            largest(&solver).to_bits()
        );
    }
}
