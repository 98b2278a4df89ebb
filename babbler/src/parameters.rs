//! Behavior parameters while babbling (`learn --parameters`): the paper's
//! discrete values, or values drawn from ranges around them — the paper's
//! future work, "interpolation between behavioral parameters ... (e.g.,
//! finding intermediate grasp points)" — and entries that differ only in
//! nearby parameters merged into intervals for the report.
//!
//! Under `continuous`, the walk still draws one of the 13 slots of the
//! action table uniformly (or as its strategy says), so the behaviors come
//! as often as under `discrete`; the slot's parameter is then drawn
//! uniformly on a 0.1 grid from the slot's range ([`ranges`]), so that the
//! printed value is the exact value and a test sequence replays it exactly.

use affordance_world::{ACTIONS, Behavior, BehaviorKind};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// How babbling draws parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Parameters {
    /// The paper's values (±20°, −10/0/+10 cm, +20 cm, 0 cm).
    #[default]
    Discrete,
    /// A value from the slot's range, on a 0.1 grid.
    Continuous,
}

impl Parameters {
    /// The name typed on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Parameters::Discrete => "discrete",
            Parameters::Continuous => "continuous",
        }
    }
}

impl std::str::FromStr for Parameters {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "discrete" => Ok(Parameters::Discrete),
            "continuous" => Ok(Parameters::Continuous),
            _ => Err(format!(
                "unknown parameters {s:?}: expected discrete or continuous"
            )),
        }
    }
}

impl std::fmt::Display for Parameters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One slot's range under `continuous`, in tenths of the unit (inclusive).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlotRange {
    /// The slot's discrete action, as the action table has it.
    pub action: String,
    /// The lowest value drawn.
    pub min: f64,
    /// The highest value drawn.
    pub max: f64,
    /// Its unit.
    pub unit: String,
}

/// The range of action slot `i` (1..=13) in tenths, or `None` for a
/// parameterless behavior. Rotations by ±20° draw 10..30° on their side;
/// touch-object's three slots split −15..15 cm in thirds around −10, 0 and
/// +10; lift-arm(+20) draws 15..25 cm; lower-arm(0) 0..5 cm.
fn tenths(i: usize) -> Option<(i32, i32)> {
    let b = ACTIONS[i];
    match b.kind {
        BehaviorKind::RotateArm | BehaviorKind::RotateWrist | BehaviorKind::PitchWrist => {
            Some(if b.parameter > 0.0 {
                (100, 300)
            } else {
                (-300, -100)
            })
        }
        BehaviorKind::TouchObject => Some(match b.parameter {
            p if p < 0.0 => (-150, -51),
            p if p > 0.0 => (51, 150),
            _ => (-50, 50),
        }),
        BehaviorKind::LiftArm => Some((150, 250)),
        BehaviorKind::LowerArm => Some((0, 50)),
        _ => None,
    }
}

/// Every slot's range, as the table's provenance publishes it.
pub fn ranges() -> Vec<SlotRange> {
    (1..ACTIONS.len())
        .filter_map(|i| {
            let (lo, hi) = tenths(i)?;
            Some(SlotRange {
                action: ACTIONS[i].to_string(),
                min: f64::from(lo) / 10.0,
                max: f64::from(hi) / 10.0,
                unit: ACTIONS[i].kind.spec().unit.unwrap_or("").to_string(),
            })
        })
        .collect()
}

/// The behavior of slot `i` under `parameters` (no number is drawn under
/// `discrete`).
pub fn draw(parameters: Parameters, i: usize, rng: &mut impl Rng) -> Behavior {
    let b = ACTIONS[i];
    match (parameters, tenths(i)) {
        (Parameters::Continuous, Some((lo, hi))) => Behavior {
            kind: b.kind,
            parameter: f64::from(rng.random_range(lo..=hi)) / 10.0,
        },
        _ => b,
    }
}

/// Parameters within this many centimetres are merged in the report (half
/// a finger's width).
pub const MERGE_CM: f64 = 1.0;
/// Angles within this many degrees are merged in the report.
pub const MERGE_DEG: f64 = 5.0;

fn tolerance(kind: BehaviorKind) -> f64 {
    match kind.spec().unit {
        Some("deg") => MERGE_DEG,
        _ => MERGE_CM,
    }
}

/// Entries whose sequences have the same behaviors in the same order and
/// parameters that chain within the tolerances ([`MERGE_CM`],
/// [`MERGE_DEG`]) at every position: each group as a sequence of
/// intervals (`touch-object(+4.1..+6.5) close-gripper lift-arm(+20)`) and
/// the indices of the sequences it holds, the largest first.
pub fn merge_nearby(sequences: &[Vec<Behavior>]) -> Vec<(String, Vec<usize>)> {
    // Single linkage: two sequences are neighbours when alike at every
    // position; groups are the connected sets.
    let n = sequences.len();
    let near = |a: &[Behavior], b: &[Behavior]| {
        a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| {
                x.kind == y.kind
                    && (!x.kind.has_parameter()
                        || (x.parameter - y.parameter).abs() <= tolerance(x.kind) + 1e-9)
            })
    };
    let mut group: Vec<usize> = (0..n).collect();
    fn root(g: &mut [usize], mut i: usize) -> usize {
        while g[i] != i {
            g[i] = g[g[i]];
            i = g[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            if near(&sequences[i], &sequences[j]) {
                let (a, b) = (root(&mut group, i), root(&mut group, j));
                group[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for i in 0..n {
        let r = root(&mut group, i);
        match groups.iter_mut().find(|(g, _)| *g == r) {
            Some((_, members)) => members.push(i),
            None => groups.push((r, vec![i])),
        }
    }
    let mut out: Vec<(String, Vec<usize>)> = groups
        .into_iter()
        .map(|(_, members)| {
            let first = &sequences[members[0]];
            let text: Vec<String> = (0..first.len())
                .map(|k| {
                    let b = first[k];
                    if !b.kind.has_parameter() {
                        return b.to_string();
                    }
                    let values = members.iter().map(|&m| sequences[m][k].parameter);
                    let lo = values.clone().fold(f64::INFINITY, f64::min);
                    let hi = values.fold(f64::NEG_INFINITY, f64::max);
                    let name = b.kind.spec().name;
                    let fmt = affordance_world::behavior::format_parameter;
                    if lo == hi {
                        format!("{name}({})", fmt(lo))
                    } else {
                        format!("{name}({}..{})", fmt(lo), fmt(hi))
                    }
                })
                .collect();
            (text.join(" "), members)
        })
        .collect();
    out.sort_by(|a, b| b.1.len().cmp(&a.1.len()).then(a.0.cmp(&b.0)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use affordance_world::parse_sequence;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn continuous_values_lie_on_the_grid_inside_their_slot_and_print_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (i, action) in ACTIONS.iter().enumerate().skip(1) {
            for _ in 0..200 {
                let b = draw(Parameters::Continuous, i, &mut rng);
                assert_eq!(b.kind, action.kind);
                b.validate().unwrap();
                if let Some((lo, hi)) = tenths(i) {
                    let t = b.parameter * 10.0;
                    assert!((t - t.round()).abs() < 1e-9, "{b}");
                    assert!(t.round() as i32 >= lo && t.round() as i32 <= hi, "{b}");
                }
                // What is printed is parsed back to the same value.
                let again = parse_sequence(&b.to_string()).unwrap();
                assert_eq!(again, [b], "{b}");
            }
            assert_eq!(draw(Parameters::Discrete, i, &mut rng), *action);
        }
        // touch-object's slots cover -15..15 without overlapping.
        let touch: Vec<(f64, f64)> = ranges()
            .iter()
            .filter(|r| r.action.starts_with("touch-object"))
            .map(|r| (r.min, r.max))
            .collect();
        assert_eq!(touch, [(-15.0, -5.1), (-5.0, 5.0), (5.1, 15.0)]);
    }

    #[test]
    fn nearby_entries_merge_into_intervals() {
        let seqs: Vec<Vec<Behavior>> = [
            "touch-object(+4.1) close-gripper lift-arm(+20)",
            "touch-object(+5) close-gripper lift-arm(+20.5)",
            "touch-object(+6) close-gripper lift-arm(+19.5)",
            "touch-object(+9) close-gripper lift-arm(+20)",
            "touch-object(+4.1) close-gripper rotate-arm(+20)",
        ]
        .iter()
        .map(|s| parse_sequence(s).unwrap())
        .collect();
        let merged = merge_nearby(&seqs);
        assert_eq!(
            merged,
            [
                (
                    "touch-object(+4.1..+6) close-gripper lift-arm(+19.5..+20.5)".to_string(),
                    vec![0, 1, 2]
                ),
                (
                    "touch-object(+4.1) close-gripper rotate-arm(+20)".to_string(),
                    vec![4]
                ),
                (
                    "touch-object(+9) close-gripper lift-arm(+20)".to_string(),
                    vec![3]
                ),
            ]
        );
    }
}
