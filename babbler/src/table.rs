//! The affordance table of one object: the candidates the learner found,
//! the reliable ones among them (the table proper: those whose re-tests
//! reproduced the binding at least at the reliability threshold), and what
//! can be read from the table beyond the paper — how often each behavior
//! appears (prerequisites), whether the wrist frame alone detects every
//! entry (compression). Printed as the paper prints it; its files are in
//! [`crate::results`], its Markdown in [`crate::report`].

use std::collections::BTreeMap;

use affordance_world::{Behavior, behavior::format_sequence};

use crate::perception::Judgement;

/// The default reliability threshold: an entry's re-tests must bind at
/// least this often (docs/babbler.md).
pub const DEFAULT_MIN_REPRODUCTION: f64 = 0.8;

/// One learned sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The sequence, without the h0 that starts it.
    pub sequence: Vec<Behavior>,
    /// I1 of its last behavior per frame, when it first reproduced (m).
    pub invariants: Vec<f64>,
    /// I2 per frame at the same test (`None` where undefined).
    pub i2: Vec<Option<f64>>,
    /// Whether each frame moved at the object in that test.
    pub frame_moved: Vec<bool>,
    /// The frame in which the detection rule held in that test.
    pub binding_frame: Option<usize>,
    /// How many times babbling found it.
    pub times_found: u32,
    /// Simulated seconds into the budget when it was first found.
    pub found_at: f64,
    /// Re-tests that bound, of those run.
    pub reproduction: Option<(u32, u32)>,
    /// The familiar object whose table it was carried over from (tested
    /// before babbling), if it was.
    pub from_prior: Option<String>,
}

impl Entry {
    /// The sequence in the canonical long form.
    pub fn text(&self) -> String {
        format_sequence(&self.sequence)
    }

    /// The fraction of re-tests that bound.
    pub fn reproduction_rate(&self) -> Option<f64> {
        self.reproduction.map(|(b, n)| {
            if n == 0 {
                0.0
            } else {
                f64::from(b) / f64::from(n)
            }
        })
    }
}

/// The table of one object.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Frame names, in the order of every entry's invariants.
    pub frames: Vec<String>,
    /// Every candidate, in the order found; the reliable ones are the table.
    pub entries: Vec<Entry>,
    /// The reliability threshold: the re-test rate an entry needs.
    pub min_reproduction: f64,
}

impl Table {
    /// An empty table over these frames, with the default reliability threshold.
    pub fn new(frames: Vec<String>) -> Self {
        Table {
            frames,
            entries: Vec::new(),
            min_reproduction: DEFAULT_MIN_REPRODUCTION,
        }
    }

    /// Number of candidates, reliable or not.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no candidate was found.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Whether a candidate's re-tests reproduced it reliably.
    pub fn is_reliable(&self, e: &Entry) -> bool {
        e.reproduction_rate()
            .is_some_and(|r| r >= self.min_reproduction - 1e-12)
    }

    /// The affordance table proper: the reliable candidates.
    pub fn reliable(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(|e| self.is_reliable(e))
    }

    /// The candidates that are not (or not yet) reliable.
    pub fn unreliable(&self) -> impl Iterator<Item = &Entry> {
        self.entries.iter().filter(|e| !self.is_reliable(e))
    }

    /// Records a reproduced sequence with the judgement of its test: a new
    /// candidate, or one more finding of a known one (never a duplicate).
    pub fn record(&mut self, sequence: &[Behavior], j: &Judgement, at: f64) {
        if let Some(e) = self.entries.iter_mut().find(|e| e.sequence == sequence) {
            e.times_found += 1;
        } else {
            self.entries.push(Entry {
                sequence: sequence.to_vec(),
                invariants: j.invariants.clone(),
                i2: j.i2.clone(),
                frame_moved: j.frame_moved.clone(),
                binding_frame: j.binding_frame,
                times_found: 1,
                found_at: at,
                reproduction: None,
                from_prior: None,
            });
        }
    }

    fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f == name)
    }

    /// How many reliable entries each behavior appears in (each counted
    /// once per entry).
    pub fn behavior_counts(&self) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        for e in self.reliable() {
            let mut seen: Vec<String> = e.sequence.iter().map(|b| b.to_string()).collect();
            seen.sort();
            seen.dedup();
            for b in seen {
                *counts.entry(b).or_insert(0) += 1;
            }
        }
        counts
    }

    /// The behaviors every reliable entry contains (prerequisites of binding).
    pub fn shared_by_all(&self) -> Vec<String> {
        let n = self.reliable().count();
        if n == 0 {
            return Vec::new();
        }
        self.behavior_counts()
            .into_iter()
            .filter(|&(_, c)| c == n)
            .map(|(b, _)| b)
            .collect()
    }

    /// Whether I1 in frame `name` is below ε for every reliable entry.
    pub fn frame_detects_all(&self, name: &str, epsilon: f64) -> bool {
        let Some(i) = self.frame_index(name) else {
            return false;
        };
        self.reliable().all(|e| e.invariants[i] < epsilon)
    }

    /// Reliable entries whose I1 in `a` is at most that in `b`.
    pub fn count_at_most(&self, a: &str, b: &str) -> usize {
        match (self.frame_index(a), self.frame_index(b)) {
            (Some(i), Some(j)) => self
                .reliable()
                .filter(|e| e.invariants[i] <= e.invariants[j] + 1e-12)
                .count(),
            _ => 0,
        }
    }

    /// The table as the paper prints it (sequence without h0, I1 per frame
    /// in cm): the reliable entries, then a line on the other candidates.
    pub fn render(&self, object: &str) -> String {
        let width = self
            .reliable()
            .map(|e| e.text().len())
            .max()
            .unwrap_or(0)
            .max("Learned sequences".len() + object.len() + 3);
        let mut out = format!("{:<width$}", format!("Learned sequences ({object})"));
        for f in &self.frames {
            out.push_str(&format!("  {:>8}", format!("I1 {f}")));
        }
        out.push_str("  reproduced  found\n");
        for e in self.reliable() {
            out.push_str(&format!("{:<width$}", e.text()));
            for i in &e.invariants {
                // The value the JSON and the report hold (cm to 0.01), so all three agree.
                out.push_str(&format!("  {:>8.1}", round(i * 100.0)));
            }
            let rate = e
                .reproduction
                .map(|(b, n)| format!("{b}/{n}"))
                .unwrap_or_else(|| "-".into());
            out.push_str(&format!("  {rate:>10}  {:>5}\n", e.times_found));
        }
        if self.reliable().next().is_none() {
            out.push_str("(no reliable entries)\n");
        }
        let others = self.unreliable().count();
        out.push_str(&format!(
            "{} that did not reproduce reliably (below {:.0}% of their re-tests)\n",
            count_noun(others, "candidate"),
            self.min_reproduction * 100.0
        ));
        out
    }
}

/// Rounded to hundredths, as the tables keep a value in cm.
pub(crate) fn round(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// "1 candidate", "3 candidates".
pub fn count_noun(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use affordance_world::parse_sequence;

    pub(crate) fn seq(s: &str) -> Vec<Behavior> {
        parse_sequence(s).unwrap()
    }

    /// A judgement with these I1s, both frames moved at the object.
    pub(crate) fn judged(invariants: &[f64]) -> Judgement {
        Judgement {
            invariants: invariants.to_vec(),
            i2: invariants.iter().map(|i| Some(i / 0.05)).collect(),
            frame_moved: vec![true; invariants.len()],
            moved: true,
            gamma: true,
            binding_frame: Some(0),
        }
    }

    #[test]
    fn a_sequence_found_again_is_counted_not_duplicated() {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        t.record(&seq("b3(0) b7 b4(+20)"), &judged(&[0.01, 0.002]), 10.0);
        t.record(&seq("b3(0) b7 b4(+20)"), &judged(&[0.5, 0.5]), 20.0);
        t.record(&seq("b3(0) b7 b0(+20)"), &judged(&[0.001, 0.001]), 30.0);
        t.record(&seq("b0(+20)"), &judged(&[0.019, 0.03]), 40.0);
        assert_eq!(t.len(), 3);
        assert_eq!(t.entries[0].times_found, 2);
        assert_eq!(t.entries[0].invariants, [0.01, 0.002]);
        // Only re-tested candidates at or above the threshold are the table.
        assert_eq!(t.reliable().count(), 0);
        t.entries[0].reproduction = Some((5, 5));
        t.entries[1].reproduction = Some((4, 5));
        t.entries[2].reproduction = Some((3, 5));
        assert_eq!(t.reliable().count(), 2);
        assert_eq!(t.shared_by_all(), ["close-gripper", "touch-object(0)"]);
        assert!(t.frame_detects_all("wrist", 0.02));
        assert_eq!(t.count_at_most("wrist", "arm"), 2);
        let text = t.render("dumbbell");
        assert!(text.contains("touch-object(0) close-gripper lift-arm(+20)"));
        assert!(!text.contains("\nrotate-arm(+20)"), "{text}");
        assert!(
            text.contains("1 candidate that did not reproduce reliably"),
            "{text}"
        );
    }
}
