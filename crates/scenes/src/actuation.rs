//! Actuation: what a scene does to its body over time. Today the jellyfish's pulse, ring
//! springs whose rest lengths shorten and relax periodically.

use crate::model::PulseSettings;
use glam::Vec3;

/// The bell's ring muscles: which springs shorten, and by how much, over a pulse.
#[derive(Debug, Clone, PartialEq)]
pub struct Pulse {
    settings: PulseSettings,
    base_rest_lengths: Vec<f32>,
    /// `a² ρ/R` per spring: circumferential alignment squared, times the midpoint's distance
    /// from the axis over the radius (the margin contracts most, the apex not at all).
    weights: Vec<f32>,
}

impl Pulse {
    /// For springs `(first, second)` over rest positions of a bell about `centre`
    /// (axis +y) of radius `radius`.
    pub fn new(
        settings: PulseSettings,
        positions: &[Vec3],
        first: &[u32],
        second: &[u32],
        rest_lengths: &[f32],
        centre: Vec3,
        radius: f32,
    ) -> Self {
        let weights = first
            .iter()
            .zip(second)
            .map(|(&i, &j)| {
                let (a, b) = (positions[i as usize], positions[j as usize]);
                let mid = 0.5 * (a + b) - centre;
                let around = Vec3::new(mid.z, 0.0, -mid.x);
                let along = (b - a).normalize_or_zero();
                let horizontal = around.length();
                if horizontal <= f32::EPSILON * radius {
                    return 0.0;
                }
                let cosine = along.dot(around / horizontal);
                cosine * cosine * (horizontal / radius).min(1.0)
            })
            .collect();
        Self {
            settings,
            base_rest_lengths: rest_lengths.to_vec(),
            weights,
        }
    }

    /// The activation `w(t)` in [0, 1].
    pub fn activation(&self, time: f64) -> f64 {
        let s = &self.settings;
        let phase = (time / s.period).rem_euclid(1.0);
        let f = s.contract_fraction;
        if phase < f {
            0.5 * (1.0 - (std::f64::consts::PI * phase / f).cos())
        } else {
            0.5 * (1.0 + (std::f64::consts::PI * (phase - f) / (1.0 - f)).cos())
        }
    }

    /// Writes the rest lengths of time `time` into `rest_lengths`.
    pub fn apply(&self, time: f64, rest_lengths: &mut [f32]) {
        let w = self.activation(time) as f32 * self.settings.contraction;
        for ((r, &base), &weight) in rest_lengths
            .iter_mut()
            .zip(&self.base_rest_lengths)
            .zip(&self.weights)
        {
            *r = base * (1.0 - w * weight);
        }
    }

    /// Completed pulses by time `time`.
    pub fn completed(&self, time: f64) -> u64 {
        (time / self.settings.period + 1e-9).floor() as u64
    }

    /// The period (s).
    pub fn period(&self) -> f64 {
        self.settings.period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_contracts_quickly_and_relaxes_slowly() {
        let settings = PulseSettings {
            period: 1.0,
            contraction: 0.2,
            contract_fraction: 0.25,
        };
        let points = [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
        let pulse = Pulse::new(
            settings,
            &points,
            &[0],
            &[1],
            &[2f32.sqrt()],
            Vec3::ZERO,
            1.0,
        );
        assert_eq!(pulse.activation(0.0), 0.0);
        assert!((pulse.activation(0.25) - 1.0).abs() < 1e-12);
        assert!((pulse.activation(0.625) - 0.5).abs() < 1e-12);
        let mut rest = [0.0f32];
        pulse.apply(0.25, &mut rest);
        // The chord from (1,0,0) to (0,0,1) is circumferential (a = 1) at ρ/R = 1/√2.
        let expected = 2f32.sqrt() * (1.0 - 0.2 * std::f32::consts::FRAC_1_SQRT_2);
        assert!((rest[0] - expected).abs() < 1e-6, "{}", rest[0]);
        assert_eq!(pulse.completed(2.5), 2);
    }
}
