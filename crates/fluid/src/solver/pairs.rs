//! Pair forms shared by the fluid, wall and partner passes, so that mixed pairs are exactly
//! opposite.

use glam::{Vec3, Vec4};

/// The pair factor of the pressure force for particle `i`: Müller (eq. 5)
/// `(m_j/ρ_j)(p_i + p_j)/(2ρ_i)` or symmetric `m_j (p_i/ρ_i² + p_j/ρ_j²)`; the acceleration is
/// `−Σ_j factor · ∇W_ij`. Shared by the fluid and partner passes, so mixed pairs are exactly
/// opposite.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PressurePair {
    muller: bool,
    p: f32,
    inv_rho: f32,
    p_over_rho2: f32,
}

impl PressurePair {
    #[inline(always)]
    pub(crate) fn new(muller: bool, p: f32, rho: f32) -> Self {
        let inv_rho = 1.0 / rho;
        Self {
            muller,
            p,
            inv_rho,
            p_over_rho2: p * inv_rho * inv_rho,
        }
    }

    #[inline(always)]
    pub(crate) fn factor(&self, m_j: f32, rho_j: f32, p_j: f32) -> f32 {
        if self.muller {
            m_j / rho_j * (self.p + p_j) * (0.5 * self.inv_rho)
        } else {
            m_j * (self.p_over_rho2 + p_j / (rho_j * rho_j))
        }
    }

    /// [`factor`](Self::factor) of four neighbours, lane by lane bit-for-bit.
    #[inline(always)]
    pub(crate) fn factor4(&self, m_j: Vec4, rho_j: Vec4, p_j: Vec4) -> Vec4 {
        if self.muller {
            m_j / rho_j * (Vec4::splat(self.p) + p_j) * Vec4::splat(0.5 * self.inv_rho)
        } else {
            m_j * (Vec4::splat(self.p_over_rho2) + p_j / (rho_j * rho_j))
        }
    }
}

/// [`wall_contact_term`] of four wall particles at squared distances `r2`, as the factor of
/// `r` per lane: lane by lane bit-for-bit the one-pair form.
#[inline(always)]
pub(crate) fn wall_contact_factor4(r2: Vec4, d: f32, volume: Vec4) -> Vec4 {
    let dist = springsph_kernels::sqrt_x4(r2);
    let gap = Vec4::ONE - dist / Vec4::splat(d);
    let factor = volume * gap * gap / dist;
    let inside = dist.cmplt(Vec4::splat(d)) & dist.cmpgt(Vec4::ZERO);
    Vec4::select(inside, factor, Vec4::ZERO)
}

/// The wall contact term of one wall particle at `r = x − x_b`: `V_b (1 − |r|/d)² r̂` inside
/// one spacing `d`, zero beyond (scaled by `stiffness · c²/d⁴` by the caller).
#[inline(always)]
pub(crate) fn wall_contact_term(r: Vec3, d: f32, volume: f32) -> Vec3 {
    let dist = r.length();
    if dist < d && dist > 0.0 {
        let gap = 1.0 - dist / d;
        r * (volume * gap * gap / dist)
    } else {
        Vec3::ZERO
    }
}
