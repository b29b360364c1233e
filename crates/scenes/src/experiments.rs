//! Published experimental data the scenes are compared against.
//!
//! `data/dam_break_front.csv` is a copy of `shared/validation/dam_break_front.csv`: the
//! surge-front position of a collapsing water column, `Z = (front x − wall x)/L` against
//! `T = t √(2g/L)`, from Koshizuka & Oka 1996 (series `KO`, L = 0.146 m) and Martin & Moyce
//! 1952 (series `MM`, a = 2.25 in).
//!
//! `data/antoci2007_gate_tip.csv` is a copy of `shared/validation/antoci2007_gate_tip.csv`:
//! the displacement of the free end of a rubber gate under a released water column (Antoci,
//! Gallati & Sibilla 2007), series `dx` (horizontal, downstream positive) and `dy` (vertical,
//! upward positive), in metres against seconds.
//!
//! `data/lobovsky2014_sensor2.csv` is a copy of `shared/validation/lobovsky2014_sensor2.csv`:
//! the pressure on the downstream wall of a dam break (H = 0.3 m) 15 mm above the floor, the
//! 2.5 %, median and 97.5 % curves of about 100 repeats (Lobovsky et al. 2014), as
//! `p* = p/(ρ g H)` against `t* = t √(g/H)`.

/// The dam-break front data as `(series, T, Z)`.
pub fn dam_break_front() -> Vec<(String, f64, f64)> {
    parse_series(include_str!("../data/dam_break_front.csv"))
}

/// The gate-tip data as `(series, t (s), displacement (m))`.
pub fn gate_tip() -> Vec<(String, f64, f64)> {
    parse_series(include_str!("../data/antoci2007_gate_tip.csv"))
}

fn parse_series(text: &str) -> Vec<(String, f64, f64)> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("series"))
        .filter_map(|l| {
            let mut f = l.split(',');
            let series = f.next()?.trim().to_string();
            let t = f.next()?.trim().parse().ok()?;
            let z = f.next()?.trim().parse().ok()?;
            Some((series, t, z))
        })
        .collect()
}

/// RMS of `sim − exp` (m) of a simulated `(t, displacement)` curve (ascending t) against the
/// gate-tip points of `series` that fall within the simulated range, linearly interpolated;
/// with the number of points compared (`NaN` and 0 with none).
pub fn gate_tip_rms_error(curve: &[[f64; 2]], series: &str) -> (f64, usize) {
    let mut sum = 0.0;
    let mut count = 0;
    for (s, t, value) in gate_tip() {
        if s != series {
            continue;
        }
        if let Some(sim) = interpolate(curve, t) {
            sum += (sim - value).powi(2);
            count += 1;
        }
    }
    if count == 0 {
        (f64::NAN, 0)
    } else {
        ((sum / count as f64).sqrt(), count)
    }
}

/// One sample of the Lobovsky et al. 2014 sensor's percentile curves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureBand {
    /// `t √(g/H)`.
    pub t_star: f64,
    /// 2.5 % percentile of `p/(ρ g H)`.
    pub p2_5: f64,
    /// Median.
    pub median: f64,
    /// 97.5 % percentile.
    pub p97_5: f64,
}

/// The Lobovsky et al. 2014 sensor's curves, in time order.
pub fn lobovsky_sensor2() -> Vec<PressureBand> {
    include_str!("../data/lobovsky2014_sensor2.csv")
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|c| c.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .ok()?;
            (v.len() == 4).then(|| PressureBand {
                t_star: v[0],
                p2_5: v[1],
                median: v[2],
                p97_5: v[3],
            })
        })
        .collect()
}

/// The first `t*` at which a `(t*, p*)` curve exceeds `threshold`, interpolated linearly
/// between the samples around it; `None` if it never does.
pub fn first_exceedance(curve: &[(f64, f64)], threshold: f64) -> Option<f64> {
    let k = curve.iter().position(|p| p.1 > threshold)?;
    if k == 0 {
        return Some(curve[0].0);
    }
    let (a, b) = (curve[k - 1], curve[k]);
    Some(a.0 + (threshold - a.1) / (b.1 - a.1) * (b.0 - a.0))
}

/// The mean of a `(t*, p*)` curve over `[from, to]`, each sample weighted by the time it
/// stands for (the trapezoidal rule over the samples inside); `None` with fewer than two.
pub fn window_mean(curve: &[(f64, f64)], from: f64, to: f64) -> Option<f64> {
    let inside: Vec<(f64, f64)> = curve
        .iter()
        .copied()
        .filter(|p| p.0 >= from && p.0 <= to)
        .collect();
    let span = inside.last()?.0 - inside.first()?.0;
    if inside.len() < 2 || span <= 0.0 {
        return None;
    }
    let area: f64 = inside
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    Some(area / span)
}

/// Linear interpolation of a simulated `(T, Z)` curve (ascending T) at `t`; `None` outside it.
pub fn interpolate(curve: &[[f64; 2]], t: f64) -> Option<f64> {
    let k = curve.partition_point(|p| p[0] < t);
    if k == 0 {
        return (curve.first()?[0] == t).then(|| curve[0][1]);
    }
    let (a, b) = (curve[k - 1], *curve.get(k)?);
    let w = (t - a[0]) / (b[0] - a[0]);
    Some(a[1] + w * (b[1] - a[1]))
}

/// Root-mean-square relative error `√(mean ((Z_sim − Z_exp)/Z_exp)²)` of a simulated front
/// curve against the experimental points of `series` (`None`: all series) that fall within
/// the simulated range; with the number of points compared.
pub fn front_rms_error(curve: &[[f64; 2]], series: Option<&str>) -> (f64, usize) {
    let mut sum = 0.0;
    let mut count = 0;
    for (s, t, z) in dam_break_front() {
        if series.is_some_and(|want| want != s) {
            continue;
        }
        if let Some(sim) = interpolate(curve, t) {
            sum += ((sim - z) / z).powi(2);
            count += 1;
        }
    }
    if count == 0 {
        (f64::NAN, 0)
    } else {
        ((sum / count as f64).sqrt(), count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_data_parses_into_both_series() {
        let data = dam_break_front();
        assert_eq!(data.iter().filter(|d| d.0 == "KO").count(), 9);
        assert_eq!(data.iter().filter(|d| d.0 == "MM").count(), 15);
    }

    #[test]
    fn the_gate_data_parses_and_scores_zero_against_itself() {
        let data = gate_tip();
        assert_eq!(data.iter().filter(|d| d.0 == "dx").count(), 9);
        assert_eq!(data.iter().filter(|d| d.0 == "dy").count(), 10);
        let curve = |series: &str| -> Vec<[f64; 2]> {
            data.iter()
                .filter(|d| d.0 == series)
                .map(|d| [d.1, d.2])
                .collect()
        };
        let (rms, n) = gate_tip_rms_error(&curve("dx"), "dx");
        assert_eq!(n, 9);
        assert!(rms < 1e-12);
        // 5 mm too far everywhere scores 5 mm.
        let off: Vec<[f64; 2]> = curve("dy").iter().map(|p| [p[0], p[1] + 0.005]).collect();
        assert!((gate_tip_rms_error(&off, "dy").0 - 0.005).abs() < 1e-12);
    }

    #[test]
    fn the_lobovsky_curves_parse_and_give_their_impact_and_mean() {
        let data = lobovsky_sensor2();
        assert_eq!(data.len(), 2501);
        assert!(data
            .iter()
            .all(|b| b.p2_5 <= b.median && b.median <= b.p97_5));
        let median: Vec<(f64, f64)> = data.iter().map(|b| (b.t_star, b.median)).collect();
        let impact = first_exceedance(&median, 0.2).unwrap();
        assert!((2.43..2.47).contains(&impact), "{impact}");
        let mean = window_mean(&median, 3.5, 5.5).unwrap();
        assert!((0.55..0.63).contains(&mean), "{mean}");
        assert_eq!(first_exceedance(&[(0.0, 0.0), (1.0, 1.0)], 0.5), Some(0.5));
        assert_eq!(window_mean(&[(0.0, 0.0), (2.0, 2.0)], 0.0, 2.0), Some(1.0));
    }

    #[test]
    fn the_experiments_themselves_score_zero_against_themselves() {
        let ko: Vec<[f64; 2]> = dam_break_front()
            .into_iter()
            .filter(|d| d.0 == "KO")
            .map(|d| [d.1, d.2])
            .collect();
        let (rms, n) = front_rms_error(&ko, Some("KO"));
        assert_eq!(n, 9);
        assert!(rms < 1e-12);
        // A curve 10 % ahead everywhere scores 10 %.
        let ahead: Vec<[f64; 2]> = ko.iter().map(|p| [p[0], p[1] * 1.1]).collect();
        assert!((front_rms_error(&ahead, Some("KO")).0 - 0.1).abs() < 1e-9);
    }
}
