//! Affordance maps: the binding rate of a sequence at every value of one
//! behavior's parameter (`touch-object(-15..15 step 1)`, then
//! `close-gripper lift-arm(+20)`), each value tried from h0 and fresh
//! placements as candidates are re-tested. Knows nothing of the network:
//! the sweep's text, its values, and the intervals of a map.

use affordance_world::behavior::BEHAVIORS;
use affordance_world::{Behavior, BehaviorKind};
use serde::{Deserialize, Serialize};

/// The most values one sweep may have.
pub const MAX_POINTS: usize = 1001;
/// The finest step of a sweep (the values are kept to 10⁻⁶).
pub const MIN_STEP: f64 = 1e-3;

/// A parameter swept over a range.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The behavior whose parameter is swept.
    pub kind: BehaviorKind,
    /// The values, in order (on the grid `from + i·step`, rounded to 10⁻⁶).
    pub values: Vec<f64>,
}

/// `name(A..B step S)` (or `name(A..B)`, step 1), the behavior by its long
/// name or short id, A ≤ B within its range, S > 0.
pub fn parse_sweep(text: &str) -> Result<Sweep, String> {
    let t = text.trim();
    let (name, rest) = t.split_once('(').ok_or_else(|| {
        format!("{t:?}: write the sweep as name(A..B step S), e.g. touch-object(-15..15 step 1)")
    })?;
    let inner = rest
        .strip_suffix(')')
        .ok_or_else(|| format!("{t:?}: the sweep ends with ')'"))?;
    let spec = BEHAVIORS
        .iter()
        .find(|s| s.name == name.trim() || s.short == name.trim())
        .ok_or_else(|| format!("{:?} is not a behavior", name.trim()))?;
    let Some(unit) = spec.unit else {
        return Err(format!("{} takes no parameter to sweep", spec.name));
    };
    let (range, step) = match inner.split_once("step") {
        Some((r, s)) => (r.trim(), s.trim()),
        None => (inner.trim(), "1"),
    };
    let (a, b) = range
        .split_once("..")
        .filter(|(_, b)| !b.starts_with('.'))
        .ok_or_else(|| format!("{t:?}: give the range as A..B"))?;
    let number = |s: &str, what: &str| -> Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{t:?}: the {what} {:?} is not a finite number", s.trim()))
    };
    let (from, to, step) = (
        number(a, "start")?,
        number(b, "end")?,
        number(step, "step")?,
    );
    let [lo, hi] = spec.range;
    if from > to || from < lo || to > hi {
        return Err(format!(
            "{t:?}: the range must run upwards within {}'s {lo}..{hi} {unit}",
            spec.name
        ));
    }
    if step < MIN_STEP {
        return Err(format!("{t:?}: the step must be at least {MIN_STEP}"));
    }
    let count = ((to - from) / step + 1e-9).floor() + 1.0;
    if count > MAX_POINTS as f64 {
        return Err(format!("{t:?}: {count} values, at most {MAX_POINTS}"));
    }
    // On the grid to the micrometre's millionth, never -0.
    let values = (0..count as usize)
        .map(|i| ((from + i as f64 * step) * 1e6).round() / 1e6 + 0.0)
        .collect();
    Ok(Sweep {
        kind: spec.kind,
        values,
    })
}

impl Sweep {
    /// The behavior at each value.
    pub fn behaviors(&self) -> Result<Vec<Behavior>, String> {
        self.values
            .iter()
            .map(|&v| Behavior::new(self.kind, v).map_err(|e| e.to_string()))
            .collect()
    }
}

/// One value of a map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapPoint {
    /// The parameter's value.
    pub parameter: f64,
    /// The fraction of tries that bound.
    pub rate: f64,
    /// Tries that had a setup (h0 completed, the object in reach).
    pub tries: u32,
}

/// The intervals of the parameter where the rate reaches `at_least` over at
/// least `min_tries` tries, as `[first, last]` values of runs of
/// consecutive points.
pub fn intervals(points: &[MapPoint], at_least: f64, min_tries: u32) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut open = false;
    for p in points {
        if p.tries >= min_tries.max(1) && p.rate >= at_least - 1e-12 {
            match (open, out.last_mut()) {
                (true, Some(last)) => last[1] = p.parameter,
                _ => out.push([p.parameter, p.parameter]),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweep_lists_its_values_on_its_grid_and_bad_sweeps_say_why() {
        let s = parse_sweep("touch-object(-15..15 step 1)").unwrap();
        assert_eq!(s.kind, BehaviorKind::TouchObject);
        assert_eq!(s.values.len(), 31);
        assert_eq!((s.values[0], s.values[30]), (-15.0, 15.0));
        let fine = parse_sweep("b3(-1..1 step 0.1)").unwrap();
        assert_eq!(fine.values.len(), 21);
        assert_eq!(fine.values[3], -0.7);
        let zero = parse_sweep("touch-object(-0.9..0.9 step 0.3)")
            .unwrap()
            .values[3];
        assert!(zero == 0.0 && zero.is_sign_positive(), "{zero}");
        assert_eq!(
            parse_sweep("touch-object(0..2)").unwrap().values,
            [0.0, 1.0, 2.0]
        );
        for (bad, says) in [
            ("touch-object(-20..15 step 1)", "within"),
            ("touch-object(5..-5)", "upwards"),
            ("touch-object(0..5 step 0)", "at least"),
            ("touch-object(0..5 step nan)", "finite"),
            ("close-gripper(0..1)", "no parameter"),
            ("hammer(0..1)", "not a behavior"),
            ("touch-object 0..1", "name(A..B"),
            ("touch-object(-15..15 step 0.00001)", "at least"),
            ("touch-object(-15..15 step 1e-300)", "at least"),
            ("touch-object(-15...15)", "A..B"),
            ("touch-object(-15..15 step 0.001)", "at most"),
        ] {
            let e = parse_sweep(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn intervals_are_runs_of_points_at_the_rate() {
        let p = |parameter: f64, rate: f64| MapPoint {
            parameter,
            rate,
            tries: 5,
        };
        let map = [
            p(-2.0, 0.0),
            p(-1.0, 1.0),
            p(0.0, 0.8),
            p(1.0, 0.2),
            p(2.0, 1.0),
        ];
        assert_eq!(intervals(&map, 0.8, 3), vec![[-1.0, 0.0], [2.0, 2.0]]);
        assert!(intervals(&map[..1], 0.8, 3).is_empty());
        // A point with too few tries that had a setup does not count.
        let thin = [
            p(-1.0, 1.0),
            MapPoint {
                tries: 1,
                ..p(0.0, 1.0)
            },
            p(1.0, 1.0),
        ];
        assert_eq!(intervals(&thin, 0.8, 3), vec![[-1.0, -1.0], [1.0, 1.0]]);
    }
}
