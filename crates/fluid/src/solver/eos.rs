//! The equation of state (paper eq. 4, or Tait) and its inverse.

use crate::params::{EquationOfState, FluidParams};

/// The state equation with per-particle rest density.
#[inline(always)]
pub(crate) fn pressure(params: &FluidParams, density: f32, rest_density: f32) -> f32 {
    let c2 = params.sound_speed * params.sound_speed;
    let p = match params.equation_of_state {
        EquationOfState::Linear => c2 * (density - rest_density),
        EquationOfState::Tait => {
            let ratio = density / rest_density;
            let r2 = ratio * ratio;
            let r7 = r2 * r2 * r2 * ratio;
            rest_density * c2 / 7.0 * (r7 - 1.0)
        }
    };
    if params.clamp_negative_pressure {
        p.max(0.0)
    } else {
        p
    }
}

/// The inverse of the state equation (unclamped branch): the density at pressure `p`.
#[inline(always)]
pub(crate) fn density_for_pressure(params: &FluidParams, p: f32, rest_density: f32) -> f32 {
    let c2 = params.sound_speed * params.sound_speed;
    match params.equation_of_state {
        EquationOfState::Linear => rest_density + p / c2,
        EquationOfState::Tait => {
            rest_density
                * (1.0 + 7.0 * p / (rest_density * c2))
                    .max(0.0)
                    .powf(1.0 / 7.0)
        }
    }
}
