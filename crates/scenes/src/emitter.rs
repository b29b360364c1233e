//! Poured fluid: an emitter adds a layer of particles across its nozzle every
//! `spacing / speed` seconds while it pours.

use crate::model::EmitterSettings;
use glam::Vec3;

/// A nozzle's layer of particle offsets and how many layers it has poured.
#[derive(Debug, Clone, PartialEq)]
pub struct Emitter {
    settings: EmitterSettings,
    /// Unit direction of the jet.
    direction: Vec3,
    /// Offsets of one layer's particles from the nozzle's centre (m), across the jet.
    layer: Vec<Vec3>,
    /// Seconds between layers: one spacing of travel.
    interval: f64,
}

impl Emitter {
    /// The emitter of `settings` for a fluid of spacing `spacing` (m). `settings` are
    /// validated ([`crate::Scene::validate`]).
    pub fn new(settings: &EmitterSettings, spacing: f32) -> Self {
        let direction = Vec3::from_array(settings.direction).normalize_or(Vec3::NEG_Y);
        // Two unit vectors across the jet.
        let helper = if direction.x.abs() < 0.9 {
            Vec3::X
        } else {
            Vec3::Y
        };
        let u = direction.cross(helper).normalize();
        let v = direction.cross(u);
        let reach = (settings.radius / spacing).floor() as i32;
        let mut layer = Vec::new();
        for a in -reach..=reach {
            for b in -reach..=reach {
                let offset = u * (a as f32 * spacing) + v * (b as f32 * spacing);
                if offset.length() <= settings.radius {
                    layer.push(offset);
                }
            }
        }
        Self {
            settings: settings.clone(),
            direction,
            layer,
            interval: f64::from(spacing) / f64::from(settings.speed),
        }
    }

    /// Particles in one layer.
    pub fn layer_len(&self) -> usize {
        self.layer.len()
    }

    /// Layers poured by time `time` (s): one at `start`, then one every interval before `stop`
    /// (times within 10⁻⁴ of an interval of a layer's count as it, so that the `f32`
    /// spacing's rounding neither adds a layer at `stop` nor drops one).
    pub fn layers_by(&self, time: f64) -> u64 {
        let s = &self.settings;
        if time < s.start {
            return 0;
        }
        let total = ((s.stop - s.start) / self.interval - 1e-4).ceil().max(0.0) as u64;
        let due = ((time - s.start) / self.interval + 1e-4).floor() as u64 + 1;
        due.min(total)
    }

    /// The layers due at `time` after `poured` of them: their positions (each moved along the
    /// jet by the time since it was due) and velocities, appended to the two vectors.
    pub fn due(
        &self,
        time: f64,
        poured: u64,
        positions: &mut Vec<Vec3>,
        velocities: &mut Vec<Vec3>,
    ) {
        let centre = Vec3::from_array(self.settings.position);
        let velocity = self.direction * self.settings.speed;
        for k in poured..self.layers_by(time) {
            let due_at = self.settings.start + k as f64 * self.interval;
            let travelled = velocity * (time - due_at) as f32;
            positions.extend(self.layer.iter().map(|o| centre + *o + travelled));
            velocities.extend(std::iter::repeat_n(velocity, self.layer.len()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nozzle_pours_a_disc_of_particles_every_spacing_of_travel() {
        let settings = EmitterSettings {
            position: [0.0, 1.0, 0.0],
            direction: [0.0, -2.0, 0.0],
            speed: 1.0,
            radius: 0.025,
            start: 0.1,
            stop: 0.2,
        };
        let e = Emitter::new(&settings, 0.01);
        // Lattice points of spacing 1 cm within 2.5 cm of the centre: 21.
        assert_eq!(e.layer_len(), 21);
        assert_eq!(e.layers_by(0.05), 0);
        assert_eq!(e.layers_by(0.1), 1);
        // One layer per 10 ms from 0.1 s up to (not at) 0.2 s: ten.
        assert_eq!(e.layers_by(0.2), 10);
        assert_eq!(e.layers_by(5.0), 10);
        let (mut p, mut v) = (Vec::new(), Vec::new());
        e.due(0.125, 1, &mut p, &mut v);
        assert_eq!(p.len(), 2 * 21);
        assert!(v.iter().all(|v| *v == Vec3::new(0.0, -1.0, 0.0)));
        // The layer due at 0.11 s has travelled 15 mm down by 0.125 s, the one at 0.12 s 5 mm.
        assert!((p[0].y - (1.0 - 0.015)).abs() < 1e-6 && (p[21].y - (1.0 - 0.005)).abs() < 1e-6);
    }
}
