//! `cropdust simulate --animate FILE.gif`: the release as frames over time (aircraft body,
//! parcels in flight, targets turning colour when first hit): the seed's aerial simulation
//! frames as a picture.

use std::path::Path;

use cropdust_core::aircraft::Kinematics;
use cropdust_core::{Design, Fate, ParcelRecord, Real};

use crate::cli_error::CliError;
use crate::evaluation::{HostEvaluator, sample_indices, targets_and_hits, trace_path};
use crate::plot::Animation;

/// The time each target is first hit: the earliest landing time (release + flight) of a scored
/// parcel within `reach` of it. Brute force over (hitting parcel, target) pairs.
pub fn first_hit_times<R: Real>(
    targets: &[[f64; 2]],
    recs: &[ParcelRecord<R>],
    reach: f64,
) -> Vec<Option<f64>> {
    let mut out = vec![None; targets.len()];
    for r in recs.iter().filter(|r| r.hit) {
        let t = r.release_time.to_f64() + r.flight_time.to_f64();
        let (x, y) = (r.landing[0].to_f64(), r.landing[1].to_f64());
        for (j, q) in targets.iter().enumerate() {
            if (x - q[0]).hypot(y - q[1]) <= reach {
                let cur: &mut Option<f64> = &mut out[j];
                if cur.is_none_or(|c| t < c) {
                    *cur = Some(t);
                }
            }
        }
    }
    out
}

/// Writes the animation of one evaluation (the evaluator holds its hit flags).
#[allow(clippy::too_many_arguments)]
pub fn write<R: Real>(
    p: &Path,
    ev: &HostEvaluator<R>,
    d: &Design<f64>,
    kin: &Kinematics<f64>,
    recs: &[ParcelRecord<R>],
    frames: u32,
    traced: u32,
    source: &str,
) -> Result<(), CliError> {
    if frames == 0 {
        return Err(CliError::input("--frames must be at least 1"));
    }
    let s = ev.scenario();
    let (targets, hit) = targets_and_hits(ev);
    let reach = s.beta.to_f64() * d.radius + s.target_radius.to_f64();
    let mut hit_time = first_hit_times(&targets, recs, reach);
    // The core's own verdict wins at the boundary (f32 rounding): a target it did not count is
    // never shown hit, one it counted is shown hit by the end.
    let t_end_land = recs
        .iter()
        .filter(|r| matches!(r.fate, Fate::Landed | Fate::Truncated))
        .map(|r| r.release_time.to_f64() + r.flight_time.to_f64())
        .fold(s.t_total.to_f64().max(d.t_f), f64::max);
    for (h, core_hit) in hit_time.iter_mut().zip(&hit) {
        match (*core_hit, h.is_some()) {
            (false, true) => *h = None,
            (true, false) => *h = Some(t_end_land),
            _ => {}
        }
    }
    let parcels = sample_indices(recs.len() as u32, traced)
        .into_iter()
        .map(|j| trace_path(ev, d, j))
        .collect::<Result<Vec<_>, _>>()?;
    let times: Vec<f64> = (0..frames)
        .map(|i| {
            if frames == 1 {
                t_end_land
            } else {
                t_end_land * i as f64 / (frames - 1) as f64
            }
        })
        .collect();
    let (offsets, lines) = crate::plot::aircraft_drawing(&s.geometry.cast::<f64>());
    let body = times
        .iter()
        .map(|&t| offsets.iter().map(|&o| kin.point(o, t)).collect())
        .collect();
    let anim = Animation {
        title: format!("cropdust: {source}"),
        times,
        body,
        lines,
        targets,
        target_hit_time: hit_time,
        parcels,
    };
    anim.write_gif(p, (1200, 600), 100)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_hits_take_the_earliest_landing() {
        let rec = |t: f32, x: f32, hit: bool| {
            let mut r = ParcelRecord::default();
            r.nozzle = 1;
            r.release_time = t;
            r.landing = [x, 0.0];
            r.flight_time = 1.0;
            r.hit = hit;
            r.radius = 0.1;
            r
        };
        let targets = [[0.0, 0.0], [10.0, 0.0], [100.0, 0.0]];
        let recs = [
            rec(2.0, 0.5, true),
            rec(1.0, 0.0, true),
            rec(0.0, 10.0, false),
        ];
        let h = first_hit_times(&targets, &recs, 1.0);
        assert_eq!(h, vec![Some(2.0), None, None]);
    }
}
