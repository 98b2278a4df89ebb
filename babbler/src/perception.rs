//! Perception (docs/babbler.md): body frames from three markers by Gram–Schmidt,
//! camera coordinates converted into a frame, the invariants I1 and I2 per
//! frame, "object moved", "frame moved at the object", and binding by the
//! detection rule `paper` or `follow`. Works on the flat observations the server
//! sends, laid out as its `Spec` says; knows nothing of the network.

use nalgebra::{Matrix3, Vector3};

/// The paper's ε: Γ = 1 when I1 < ε (m).
pub const DEFAULT_EPSILON: f64 = 0.02;
/// An object moved when some corner moved more than this between the first
/// and last samples of a behavior, in camera coordinates (m).
pub const DEFAULT_MOVED_THRESHOLD: f64 = 0.01;

/// Where things are in a flat observation, and the frames to judge in.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Offset of the first marker float.
    pub markers_offset: usize,
    /// Offset of the first corner float.
    pub corners_offset: usize,
    /// The tactile block: its offset and length (when the server has one).
    pub touch: Option<(usize, usize)>,
    /// Each frame: its name and the indices of its three markers (origin,
    /// x direction, plane).
    pub frames: Vec<(String, [usize; 3])>,
}

impl Layout {
    /// The layout a server publishes in its `Spec`.
    pub fn from_spec(spec: &affordance_proto::v1::Spec) -> Result<Self, String> {
        let block = |name: &str| {
            spec.layout
                .iter()
                .find(|b| b.name == name)
                .map(|b| b.offset as usize)
                .ok_or_else(|| format!("the server's spec has no {name:?} block"))
        };
        let frames = spec
            .frames
            .iter()
            .map(|f| match f.markers.as_slice() {
                [a, b, c] => Ok((f.name.clone(), [*a as usize, *b as usize, *c as usize])),
                _ => Err(format!("frame {:?} does not have three markers", f.name)),
            })
            .collect::<Result<_, _>>()?;
        let touch = spec
            .layout
            .iter()
            .find(|b| b.name == "touch")
            .map(|b| (b.offset as usize, b.length as usize));
        Ok(Layout {
            markers_offset: block("markers")?,
            corners_offset: block("corners")?,
            touch,
            frames,
        })
    }

    /// The frames' names, in order.
    pub fn frame_names(&self) -> Vec<String> {
        self.frames.iter().map(|(n, _)| n.clone()).collect()
    }

    fn point(values: &[f32], offset: usize, i: usize) -> Vector3<f64> {
        let at = offset + 3 * i;
        Vector3::new(
            f64::from(values[at]),
            f64::from(values[at + 1]),
            f64::from(values[at + 2]),
        )
    }

    /// Marker `i` of an observation, camera coordinates.
    pub fn marker(&self, values: &[f32], i: usize) -> Vector3<f64> {
        Self::point(values, self.markers_offset, i)
    }

    /// Corner `i` of an observation, camera coordinates.
    pub fn corner(&self, values: &[f32], i: usize) -> Vector3<f64> {
        Self::point(values, self.corners_offset, i)
    }
}

/// A body frame: origin and orthonormal axes (the columns), camera coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Origin (the first marker).
    pub origin: Vector3<f64>,
    /// Axes as columns: x towards the second marker, y in the plane of the
    /// third, z = x × y.
    pub axes: Matrix3<f64>,
}

impl Frame {
    /// The frame of three markers, by Gram–Schmidt; `None` when they are
    /// (nearly) collinear.
    pub fn from_markers(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> Option<Self> {
        let x = (b - a).try_normalize(1e-9)?;
        let ac = c - a;
        let y = (ac - x * x.dot(&ac)).try_normalize(1e-9)?;
        let z = x.cross(&y);
        Some(Frame {
            origin: a,
            axes: Matrix3::from_columns(&[x, y, z]),
        })
    }

    /// A camera-coordinate point in this frame.
    pub fn to_local(&self, p: Vector3<f64>) -> Vector3<f64> {
        self.axes.transpose() * (p - self.origin)
    }

    /// A point in this frame, back in camera coordinates.
    pub fn to_camera(&self, q: Vector3<f64>) -> Vector3<f64> {
        self.origin + self.axes * q
    }
}

/// I1 over points already in one frame: the mean over corners of the RMS
/// distance of each corner from its mean position (population), metres.
/// `points[s][c]` is corner `c` at sample `s`.
pub fn spread(points: &[Vec<Vector3<f64>>]) -> f64 {
    let n = points.len();
    let Some(first) = points.first() else {
        return 0.0;
    };
    let corners = first.len();
    if corners == 0 {
        return 0.0;
    }
    let mut total = 0.0;
    for c in 0..corners {
        let mean = points.iter().map(|s| s[c]).sum::<Vector3<f64>>() / n as f64;
        let var = points
            .iter()
            .map(|s| (s[c] - mean).norm_squared())
            .sum::<f64>()
            / n as f64;
        total += var.sqrt();
    }
    total / corners as f64
}

/// Which frames' Γ makes a binding (docs/babbler.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Detect {
    /// The paper's rule: the object moved and Γ = 1 in some frame that
    /// moved at the object.
    #[default]
    Paper,
    /// Also Γ2 = 1 (I2 below its threshold) in that same frame: the object
    /// followed the frame rather than stayed put beside it.
    Follow,
}

impl Detect {
    /// The rule's name, as typed on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Detect::Paper => "paper",
            Detect::Follow => "follow",
        }
    }
}

impl std::str::FromStr for Detect {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(Detect::Paper),
            "follow" => Ok(Detect::Follow),
            _ => Err(format!(
                "unknown detection rule {s:?}: expected paper or follow"
            )),
        }
    }
}

impl std::fmt::Display for Detect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What perception makes of one behavior's samples, frame by frame in the
/// layout's frame order.
#[derive(Clone, Debug, PartialEq)]
pub struct Judgement {
    /// I1 per frame (m).
    pub invariants: Vec<f64>,
    /// I2 per frame: I1 over S_j, the I1 a still object would have read;
    /// `None` where S_j is below [`MIN_STILL_SPREAD`].
    pub i2: Vec<Option<f64>>,
    /// Whether each frame moved at the object (docs/babbler.md).
    pub frame_moved: Vec<bool>,
    /// Whether some corner moved more than the threshold (camera coordinates).
    pub moved: bool,
    /// Γ: whether I1 < ε in some frame that moved at the object (Γ in a
    /// frame that did not move there does not count).
    pub gamma: bool,
    /// The first frame in which the detection rule holds, if any.
    pub binding_frame: Option<usize>,
}

impl Judgement {
    /// A behavior binds when the object moved and the detection rule holds
    /// in some frame that moved at the object.
    pub fn bound(&self) -> bool {
        self.binding_frame.is_some()
    }
}

impl Perception {
    /// Judges one behavior a world ran in process (its trajectory's
    /// observations, flattened as the server sends them).
    pub fn judge_result(&self, r: &affordance_world::StepResult, corner_count: usize) -> Judgement {
        let flat: Vec<Vec<f32>> = r.trajectory.iter().map(|s| s.observation.flat()).collect();
        let refs: Vec<&[f32]> = flat.iter().map(|v| v.as_slice()).collect();
        self.judge(&refs, corner_count)
    }
}

/// I2 is undefined when a still object would have spread less than this
/// in the frame (m): the frame hardly moved where the object is.
pub const MIN_STILL_SPREAD: f64 = 0.001;
/// Γ2 = 1 when I2 is below this (docs/babbler.md).
pub const DEFAULT_I2_THRESHOLD: f64 = 0.5;

/// Checks an I2 threshold: a finite number above 0. The error says what
/// is valid, after the value given.
pub fn check_i2_threshold(t: f64) -> Result<f64, String> {
    if t.is_finite() && t > 0.0 {
        Ok(t)
    } else {
        Err(format!(
            "{t}: give a finite number greater than 0 (default {DEFAULT_I2_THRESHOLD})"
        ))
    }
}

/// The perception of one object: the layout and the thresholds.
#[derive(Clone, Debug)]
pub struct Perception {
    /// Where things are in an observation.
    pub layout: Layout,
    /// ε (m).
    pub epsilon: f64,
    /// The "moved" threshold (m), for the object and for a frame at the object.
    pub moved_threshold: f64,
    /// Γ2 = 1 when I2 is below this.
    pub i2_threshold: f64,
    /// The detection rule.
    pub detect: Detect,
}

impl Perception {
    /// Perception with the paper's thresholds and detection rule.
    pub fn new(layout: Layout) -> Self {
        Perception {
            layout,
            epsilon: DEFAULT_EPSILON,
            moved_threshold: DEFAULT_MOVED_THRESHOLD,
            i2_threshold: DEFAULT_I2_THRESHOLD,
            detect: Detect::Paper,
        }
    }

    /// Judges the samples of one behavior (flat observations with
    /// `corner_count` used corners). Samples whose frame is degenerate are
    /// skipped for that frame.
    pub fn judge(&self, samples: &[&[f32]], corner_count: usize) -> Judgement {
        let l = &self.layout;
        let corners = |v: &[f32]| -> Vec<Vector3<f64>> {
            (0..corner_count).map(|i| l.corner(v, i)).collect()
        };
        let first: Vec<Vector3<f64>> = samples.first().map(|v| corners(v)).unwrap_or_default();
        let mut invariants = Vec::with_capacity(l.frames.len());
        let mut i2 = Vec::with_capacity(l.frames.len());
        let mut frame_moved = Vec::with_capacity(l.frames.len());
        for (_, [a, b, c]) in &l.frames {
            let framed: Vec<(Frame, &[f32])> = samples
                .iter()
                .filter_map(|v| {
                    let f = Frame::from_markers(l.marker(v, *a), l.marker(v, *b), l.marker(v, *c))?;
                    Some((f, *v))
                })
                .collect();
            let frames: Vec<Frame> = framed.iter().map(|(f, _)| *f).collect();
            let seen: Vec<Vec<Vector3<f64>>> = framed
                .iter()
                .map(|(f, v)| corners(v).into_iter().map(|p| f.to_local(p)).collect())
                .collect();
            let i1 = spread(&seen);
            // The first sample's corners held still in camera coordinates,
            // as the moving frame sees them.
            let still: Vec<Vec<Vector3<f64>>> = frames
                .iter()
                .map(|f| first.iter().map(|p| f.to_local(*p)).collect())
                .collect();
            let s = spread(&still);
            // The first sample's corners carried rigidly with the frame.
            let moved_here = still.first().is_some_and(|local0| {
                frames.iter().skip(1).any(|f| {
                    local0
                        .iter()
                        .zip(&first)
                        .any(|(q, p)| (f.to_camera(*q) - p).norm() > self.moved_threshold)
                })
            });
            invariants.push(i1);
            i2.push((s >= MIN_STILL_SPREAD).then(|| i1 / s));
            frame_moved.push(moved_here);
        }
        let moved = match (samples.first(), samples.last()) {
            (Some(first), Some(last)) => (0..corner_count)
                .any(|i| (l.corner(last, i) - l.corner(first, i)).norm() > self.moved_threshold),
            _ => false,
        };
        let gamma = (0..invariants.len()).any(|j| frame_moved[j] && invariants[j] < self.epsilon);
        let binding_frame = (0..invariants.len()).find(|&j| {
            moved
                && frame_moved[j]
                && invariants[j] < self.epsilon
                && match self.detect {
                    Detect::Paper => true,
                    Detect::Follow => i2[j].is_some_and(|r| r < self.i2_threshold),
                }
        });
        Judgement {
            invariants,
            i2,
            frame_moved,
            moved,
            gamma,
            binding_frame,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    /// A flat observation with the given markers and corners (others zero).
    fn obs(
        layout: &Layout,
        markers: &[(usize, Vector3<f64>)],
        corners: &[Vector3<f64>],
    ) -> Vec<f32> {
        let mut v = vec![0.0f32; 149];
        for (i, p) in markers {
            for k in 0..3 {
                v[layout.markers_offset + 3 * i + k] = p[k] as f32;
            }
        }
        for (i, p) in corners.iter().enumerate() {
            for k in 0..3 {
                v[layout.corners_offset + 3 * i + k] = p[k] as f32;
            }
        }
        v
    }

    fn one_frame_layout() -> Layout {
        Layout {
            markers_offset: 0,
            corners_offset: 77,
            touch: None,
            frames: vec![("f".into(), [0, 1, 2])],
        }
    }

    #[test]
    fn gram_schmidt_gives_an_orthonormal_right_handed_frame() {
        let f = Frame::from_markers(
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(3.0, 2.0, 3.0),
            Vector3::new(2.0, 5.0, 3.5),
        )
        .unwrap();
        let r = f.axes;
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!(Frame::from_markers(Vector3::zeros(), Vector3::x(), Vector3::x() * 2.0).is_none());
    }

    #[test]
    fn an_object_fixed_to_a_moving_frame_has_zero_spread() {
        let layout = one_frame_layout();
        let p = Perception::new(layout.clone());
        let body = [Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.2, 0.05)];
        let samples: Vec<Vec<f32>> = (0..20)
            .map(|s| {
                let t = s as f64 * 0.1;
                let rot = Rotation3::from_euler_angles(0.3 * t, -0.2 * t, 1.1 * t);
                let shift = Vector3::new(0.5 * t, -0.1 * t, 0.2);
                let m = [Vector3::zeros(), Vector3::x(), Vector3::y()].map(|m| rot * m + shift);
                let corners: Vec<_> = body.iter().map(|c| rot * c + shift).collect();
                obs(&layout, &[(0, m[0]), (1, m[1]), (2, m[2])], &corners)
            })
            .collect();
        let refs: Vec<&[f32]> = samples.iter().map(|v| v.as_slice()).collect();
        let j = p.judge(&refs, 2);
        assert!(j.invariants[0] < 1e-6, "{:?}", j.invariants);
        assert!(j.moved && j.gamma && j.bound());
    }

    #[test]
    fn a_still_object_seen_from_a_rotating_frame_has_its_known_spread() {
        // The frame turns a full circle about its z axis at the origin; a
        // still corner at distance d from the axis traces a circle of
        // radius d in the frame: RMS distance from its mean (the centre) = d.
        let layout = one_frame_layout();
        let p = Perception::new(layout.clone());
        let d = 0.05;
        let n = 36;
        let samples: Vec<Vec<f32>> = (0..n)
            .map(|s| {
                let a = s as f64 * std::f64::consts::TAU / n as f64;
                let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), a);
                let m = [Vector3::zeros(), rot * Vector3::x(), rot * Vector3::y()];
                obs(
                    &layout,
                    &[(0, m[0]), (1, m[1]), (2, m[2])],
                    &[Vector3::new(d, 0.0, 0.3)],
                )
            })
            .collect();
        let refs: Vec<&[f32]> = samples.iter().map(|v| v.as_slice()).collect();
        let j = p.judge(&refs, 1);
        assert!((j.invariants[0] - d).abs() < 1e-6, "{:?}", j.invariants);
        assert!(!j.moved, "a still object did not move");
        assert!(!j.bound());
    }

    #[test]
    fn moved_is_judged_in_camera_coordinates_between_first_and_last() {
        let layout = one_frame_layout();
        let p = Perception::new(layout.clone());
        let m = [(0, Vector3::zeros()), (1, Vector3::x()), (2, Vector3::y())];
        let a = obs(&layout, &m, &[Vector3::new(0.0, 0.0, 1.0)]);
        let b = obs(&layout, &m, &[Vector3::new(0.009, 0.0, 1.0)]);
        let c = obs(&layout, &m, &[Vector3::new(0.011, 0.0, 1.0)]);
        assert!(!p.judge(&[&a, &b], 1).moved);
        assert!(p.judge(&[&a, &c], 1).moved);
    }

    /// Samples of a frame translated along +x by `t · 10 cm` (t from 0
    /// to 1) with one corner that follows a fraction `follow` of that
    /// motion (0: stays put, 1: fixed to the frame).
    fn translating(layout: &Layout, follow: f64) -> Vec<Vec<f32>> {
        (0..21)
            .map(|s| {
                let shift = Vector3::new(0.1 * s as f64 / 20.0, 0.0, 0.0);
                let m = [Vector3::zeros(), Vector3::x(), Vector3::y()].map(|m| m + shift);
                let corner = Vector3::new(0.02, 0.03, 0.3) + shift * follow;
                obs(layout, &[(0, m[0]), (1, m[1]), (2, m[2])], &[corner])
            })
            .collect()
    }

    fn judge_with(p: &Perception, samples: &[Vec<f32>]) -> Judgement {
        let refs: Vec<&[f32]> = samples.iter().map(|v| v.as_slice()).collect();
        p.judge(&refs, 1)
    }

    #[test]
    fn i2_is_zero_for_an_object_fixed_to_a_moving_frame_and_one_for_a_still_one() {
        let layout = one_frame_layout();
        let mut p = Perception::new(layout.clone());
        let fixed = judge_with(&p, &translating(&layout, 1.0));
        assert!(fixed.frame_moved[0] && fixed.moved);
        assert!(fixed.i2[0].unwrap() < 1e-6, "{:?}", fixed.i2);
        assert!(fixed.bound());
        p.detect = Detect::Follow;
        assert!(judge_with(&p, &translating(&layout, 1.0)).bound());

        let still = judge_with(&p, &translating(&layout, 0.0));
        assert!(still.frame_moved[0] && !still.moved);
        assert!((still.i2[0].unwrap() - 1.0).abs() < 1e-6, "{:?}", still.i2);
        assert!(!still.bound());
    }

    #[test]
    fn a_half_following_object_binds_by_the_paper_rule_and_not_by_follow() {
        let layout = one_frame_layout();
        let mut p = Perception::new(layout.clone());
        // A still point seen from the translating frame spreads like the
        // frame's 21 evenly spaced positions: 10 cm · sqrt((n² − 1) / 12) / (n − 1).
        let s = 0.1 * ((21.0f64 * 21.0 - 1.0) / 12.0).sqrt() / 20.0;
        let j = judge_with(&p, &translating(&layout, 0.4));
        assert!(
            (j.invariants[0] - 0.6 * s).abs() < 1e-6,
            "{:?} vs {s}",
            j.invariants
        );
        assert!((j.i2[0].unwrap() - 0.6).abs() < 1e-6, "{:?}", j.i2);
        assert!(j.invariants[0] < p.epsilon && j.bound(), "{j:?}");
        p.detect = Detect::Follow;
        assert!(!judge_with(&p, &translating(&layout, 0.4)).bound());
        assert!(judge_with(&p, &translating(&layout, 0.6)).bound());
    }

    #[test]
    fn gamma_in_a_frame_that_stood_still_does_not_count() {
        // The frame stands still; the object slides 3 cm: it "moved", I1
        // in the still frame is its own small motion (under ε), but the
        // frame did not move at the object, so nothing binds; I2 is
        // undefined (a still object would read 0 in a still frame).
        let layout = one_frame_layout();
        let p = Perception::new(layout.clone());
        let m = [(0, Vector3::zeros()), (1, Vector3::x()), (2, Vector3::y())];
        let samples: Vec<Vec<f32>> = (0..11)
            .map(|s| obs(&layout, &m, &[Vector3::new(0.003 * s as f64, 0.0, 0.3)]))
            .collect();
        let j = judge_with(&p, &samples);
        assert!(j.moved && j.invariants[0] < p.epsilon, "{j:?}");
        assert!(!j.frame_moved[0] && !j.gamma);
        assert_eq!(j.i2[0], None);
        assert!(!j.bound());
    }

    #[test]
    fn a_frame_that_turns_in_place_moves_at_a_distant_object_not_at_its_origin() {
        // A 20° turn about the frame's own origin carries a point 5 cm away
        // by 1.7 cm (more than the 1 cm threshold) and one 2 cm away by
        // 0.7 cm (less).
        let layout = one_frame_layout();
        let p = Perception::new(layout.clone());
        let turn = |d: f64| -> Vec<Vec<f32>> {
            (0..11)
                .map(|s| {
                    let a = (20.0f64).to_radians() * s as f64 / 10.0;
                    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), a);
                    let m = [Vector3::zeros(), rot * Vector3::x(), rot * Vector3::y()];
                    obs(
                        &layout,
                        &[(0, m[0]), (1, m[1]), (2, m[2])],
                        &[Vector3::new(d, 0.0, 0.0)],
                    )
                })
                .collect()
        };
        assert!(judge_with(&p, &turn(0.05)).frame_moved[0]);
        assert!(!judge_with(&p, &turn(0.02)).frame_moved[0]);
    }

    #[test]
    fn detection_rules_parse_by_name() {
        assert_eq!("paper".parse::<Detect>(), Ok(Detect::Paper));
        assert_eq!("follow".parse::<Detect>(), Ok(Detect::Follow));
        assert!(
            "Follow"
                .parse::<Detect>()
                .unwrap_err()
                .contains("paper or follow")
        );
    }
}
