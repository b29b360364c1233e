//! Tests of the implicit incompressible solver (IISPH).

use super::*;
use glam::Vec3;
use proptest::prelude::*;

fn iisph(max_density_error: f32) -> PressureSolver {
    PressureSolver::Iisph {
        max_density_error,
        max_iterations: 200,
        relaxation: 0.5,
        spectral_radius: DEFAULT_SPECTRAL_RADIUS,
        warm_start: DEFAULT_WARM_START,
    }
}

/// A still column of water `height` tall in a closed tank, d = 2 cm, IISPH at a fixed step.
fn column(height: f32, dt: f32, rest_density_scale: f32) -> FluidSolver {
    column_with(height, dt, rest_density_scale, iisph(0.0005))
}

/// [`column`] with the given solver.
fn column_with(
    height: f32,
    dt: f32,
    rest_density_scale: f32,
    solver: PressureSolver,
) -> FluidSolver {
    let mut params = FluidParams::water(0.02);
    params.solver = solver;
    params.time_step = TimeStepPolicy::Fixed { dt };
    let d = params.particle_spacing;
    let fluid = sampling::block(Vec3::ZERO, Vec3::new(0.12, height, 0.12), d).unwrap();
    let mass = sampling::lattice_mass(&params).unwrap();
    let mut state = FluidState::new(fluid, mass, params.rest_density).unwrap();
    for r in state.rest_densities_mut() {
        *r *= rest_density_scale;
    }
    let walls = sampling::box_tank(Vec3::ZERO, Vec3::new(0.12, 0.4, 0.12), d, 2, false).unwrap();
    let boundary = Boundary::with_volume(walls, mass / params.rest_density).unwrap();
    FluidSolver::new(params, state, boundary).unwrap()
}

fn mean_height(solver: &FluidSolver) -> f64 {
    let p = solver.state().positions();
    p.iter().map(|x| f64::from(x.y)).sum::<f64>() / p.len() as f64
}

#[test]
fn a_resting_column_stays_incompressible_and_in_the_tank() {
    // A lattice column settles (WCSPH does the same): damping, the scenes' settling aid,
    // lets it come to rest.
    let mut solver = column(0.2, 0.004, 1.0);
    solver.set_velocity_damping(10.0).unwrap();
    let mut iterations = 0;
    while solver.time() < 0.6 {
        iterations += solver.step().unwrap().pressure_iterations;
    }
    assert!(
        iterations >= 2 * solver.steps() as u32,
        "at least two iterations a step"
    );
    let diagnostics = solver.diagnostics();
    // The solver's own measure, met each step (before the last update), and no particle left.
    assert!(
        diagnostics.mean_density_error < 0.003,
        "mean compression {}",
        diagnostics.mean_density_error
    );
    // Settling a lattice column leaves some motion under either solver (measured at 0.6 s
    // with this damping: IISPH at 4 ms max 0.14 m/s, median 0.035; WCSPH at 0.2 ms max
    // 0.08 m/s): a bound that a blow-up or a leak would break.
    assert!(
        diagnostics.max_speed < 0.3,
        "max speed {}",
        diagnostics.max_speed
    );
    // Hydrostatic pressure at the bottom: ρ0 g H, within 15 % (mirrored-pressure walls).
    let s = solver.state();
    let bottom: Vec<f32> = (0..s.len())
        .filter(|&i| s.positions()[i].y < 0.02)
        .map(|i| s.pressures()[i])
        .collect();
    let mean = bottom.iter().sum::<f32>() / bottom.len() as f32;
    let expected = 1000.0 * 9.81 * (0.2 - 0.01);
    assert!(
        (mean / expected - 1.0).abs() < 0.15,
        "bottom pressure {mean} Pa, expected {expected}"
    );
    for p in solver.state().positions() {
        assert!(
            p.cmpgt(Vec3::splat(-0.01)).all() && p.y < 0.25,
            "escaped to {p}"
        );
    }
}

#[test]
fn per_particle_rest_density_is_the_target() {
    // The same particles told to be 10 % denser at rest settle into 1/1.1 of the volume: the
    // column (whose footprint the tank fixes) sinks to about 91 % of its height. (Told to be
    // lighter, they would start compressed, and the solver would remove that in one step:
    // an explosion, not a test.)
    let settle = |scale: f32| {
        let mut solver = column(0.16, 0.002, scale);
        solver.set_velocity_damping(10.0).unwrap();
        while solver.time() < 0.6 {
            solver.step().unwrap();
        }
        mean_height(&solver)
    };
    let (normal, dense) = (settle(1.0), settle(1.1));
    let ratio = dense / normal;
    assert!((ratio - 1.0 / 1.1).abs() < 0.03, "height ratio {ratio}");
}

/// Runs a 0.3 m column (15 particles deep, the slow modes plain Jacobi struggles with) from
/// rest for `steps` steps of 4 ms at a tight tolerance, returning the iterations taken and
/// the mean compression after the last step.
fn deep_column_iterations(spectral_radius: f32, steps: usize) -> (u32, f64) {
    let solver = PressureSolver::Iisph {
        max_density_error: 0.0002,
        max_iterations: 400,
        relaxation: 0.5,
        spectral_radius,
        warm_start: DEFAULT_WARM_START,
    };
    let mut solver = column_with(0.3, 0.004, 1.0, solver);
    solver.set_velocity_damping(10.0).unwrap();
    let mut iterations = 0;
    for _ in 0..steps {
        iterations += solver.step().unwrap().pressure_iterations;
    }
    (iterations, solver.diagnostics().mean_density_error)
}

#[test]
fn chebyshev_acceleration_needs_fewer_iterations_for_the_same_tolerance() {
    let (plain, plain_error) = deep_column_iterations(0.0, 40);
    let (accelerated, accelerated_error) = deep_column_iterations(DEFAULT_SPECTRAL_RADIUS, 40);
    // Both meet the tolerance of 0.02 % (the solver's measure is the prediction before the
    // last update, the diagnostics the state after the step), the accelerated one in under
    // half the iterations (measured: 1044 against 3088 over the 40 steps).
    assert!(
        plain_error < 0.0005 && accelerated_error < 0.0005,
        "{plain_error} {accelerated_error}"
    );
    assert!(
        2 * accelerated < plain,
        "{accelerated} iterations with Chebyshev against {plain} without"
    );
}

#[test]
fn chebyshev_weights_rise_to_the_optimal_over_relaxation() {
    let radius = 0.9f32;
    let mut weights = solver::ChebyshevWeights::new(radius);
    assert_eq!(weights.next_weight(), 1.0);
    assert_eq!(weights.next_weight(), 1.0);
    assert_eq!(weights.next_weight(), 2.0 / (2.0 - radius * radius));
    let mut last = 0.0;
    for _ in 0..60 {
        last = weights.next_weight();
    }
    let optimal = 2.0 / (1.0 + (1.0 - radius * radius).sqrt());
    assert!((last - optimal).abs() < 1e-5, "{last} against {optimal}");
    weights.restart();
    assert_eq!(weights.next_weight(), 1.0);
    assert_eq!(weights.next_weight(), 1.0);
    assert!(weights.next_weight() > 1.0);
    let mut off = solver::ChebyshevWeights::new(0.0);
    assert!((0..5).all(|_| off.next_weight() == 1.0));
}

#[test]
fn bad_solver_parameters_are_errors() {
    let mut p = FluidParams::water(0.01);
    for bad in [
        PressureSolver::Iisph {
            max_density_error: 0.0,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 1.5,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 0,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 1.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: 1.0,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: -0.1,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: f32::NAN,
            warm_start: DEFAULT_WARM_START,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: 1.5,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: -0.1,
        },
        PressureSolver::Iisph {
            max_density_error: 0.001,
            max_iterations: 10,
            relaxation: 0.5,
            spectral_radius: DEFAULT_SPECTRAL_RADIUS,
            warm_start: f32::NAN,
        },
    ] {
        p.solver = bad;
        assert!(p.validate().is_err(), "{bad:?} accepted");
    }
}

/// A free jittered blob without gravity or walls, IISPH.
fn free_blob(seed: u64, speed: f32, threads_reorder: u32) -> FluidSolver {
    let mut params = FluidParams::water(0.01);
    params.solver = iisph(0.001);
    params.gravity = [0.0; 3];
    params.viscosity = 0.01;
    params.reorder_interval = threads_reorder;
    params.time_step = TimeStepPolicy::Fixed { dt: 1e-3 };
    let mut state = 1u64.wrapping_add(seed) | 1;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    };
    let d = params.particle_spacing;
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    for z in 0..7 {
        for y in 0..7 {
            for x in 0..7 {
                let base = Vec3::new(x as f32, y as f32, z as f32) * (0.9 * d);
                positions.push(base + Vec3::new(rand(), rand(), rand()) * 0.3 * d);
                velocities.push(Vec3::new(rand(), rand(), rand()) * 2.0 * speed);
            }
        }
    }
    let mass = sampling::lattice_mass(&params).unwrap();
    let mut fluid = FluidState::new(positions, mass, params.rest_density).unwrap();
    fluid.velocities_mut().copy_from_slice(&velocities);
    FluidSolver::new(params, fluid, Boundary::empty()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Pair forces `m_i m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij` are antisymmetric, so a compressed
    /// blob flying apart under its solved pressures keeps its momentum.
    #[test]
    fn iisph_conserves_linear_momentum(seed in any::<u64>(), speed in 0.01f32..0.5) {
        let mut solver = free_blob(seed, speed, 32);
        let p0 = solver.diagnostics().momentum;
        let mut scale = crate::tests::momentum_scale(&solver);
        let mut pressured = false;
        for _ in 0..30 {
            solver.step().unwrap();
            pressured |= solver.state().pressures().iter().any(|&p| p > 0.0);
            scale = scale.max(crate::tests::momentum_scale(&solver));
        }
        prop_assert!(pressured, "the blob starts compressed: some pressure must be solved");
        let drift = (solver.diagnostics().momentum - p0).length() / scale;
        prop_assert!(drift <= 1e-5, "relative momentum drift {drift}");
    }
}

#[test]
fn an_iisph_run_is_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut solver = free_blob(3, 0.3, 5);
            for _ in 0..20 {
                solver.step().unwrap();
            }
            solver.state().clone()
        })
    };
    assert_eq!(run(1), run(2));
}
