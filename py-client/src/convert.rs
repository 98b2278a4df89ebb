//! Between the wire and Python: observations, placements, the detection
//! rule, the behavior asked for, the specification as Python values, and a
//! Step's answer judged by perception.

use crate::errors::{Cause, Failure};
use affordance_proto::v1;
use affordance_world::{ACTIONS, Behavior, parse_sequence};
use babbler::perception::{Detect, Judgement, Perception};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pub(crate) fn observation_parts(
    o: Option<v1::Observation>,
) -> Result<(Vec<f32>, u32, f64), Failure> {
    let o = o.ok_or_else(|| Failure::new(Cause::Other, "the server sent no observation"))?;
    Ok((o.values, o.corner_count, o.sim_time))
}

pub(crate) fn placement(p: Option<(f64, f64, f64)>) -> Result<Option<v1::Placement>, Failure> {
    match p {
        None => Ok(None),
        Some((x, y, yaw)) if x.is_finite() && y.is_finite() && yaw.is_finite() => {
            Ok(Some(v1::Placement { x, y, yaw }))
        }
        Some(p) => Err(Failure::invalid(format!(
            "placement {p:?}: x, y (m) and yaw (rad) must be finite numbers"
        ))),
    }
}

/// The detection rule and the I2 threshold of a client (docs/babbler.md).
pub(crate) fn detection(detect: &str, i2_threshold: f64) -> Result<(Detect, f64), Failure> {
    let rule = detect.parse::<Detect>().map_err(|_| {
        Failure::invalid(format!(
            "detect={detect:?}: choose \"paper\" (the object moved and I1 < ε in a frame that moved at it) or \"follow\" (also I2 < i2_threshold in that frame)"
        ))
    })?;
    let i2_threshold = babbler::perception::check_i2_threshold(i2_threshold)
        .map_err(|e| Failure::invalid(format!("i2_threshold={e}")))?;
    Ok((rule, i2_threshold))
}

/// The behavior to run: a discrete action index or a behavior's text
/// (`"rotate-arm(+12.5)"`, `"b0(+12.5)"`), exactly one of them.
pub(crate) fn chosen_behavior(
    action: Option<i64>,
    behavior: Option<&str>,
) -> Result<Behavior, Failure> {
    match (action, behavior) {
        (Some(i), None) => u32::try_from(i)
            .ok()
            .and_then(|i| Behavior::from_action(i).ok())
            .ok_or_else(|| {
                Failure::invalid(format!(
                    "action {i} is not a discrete action: valid actions are 0..={}",
                    ACTIONS.len() - 1
                ))
            }),
        (None, Some(text)) => {
            let seq = parse_sequence(text).map_err(|e| Failure::invalid(e.to_string()))?;
            match seq.as_slice() {
                [b] => Ok(*b),
                _ => Err(Failure::invalid(format!(
                    "behavior {text:?}: give exactly one behavior, such as \"rotate-arm(+20)\""
                ))),
            }
        }
        _ => Err(Failure::invalid(
            "give exactly one of action= (0..=13) and behavior= (text such as \"rotate-arm(+20)\")",
        )),
    }
}

/// A server's specification (`GetSpec`) as plain Python values.
pub(crate) fn spec_dict<'py>(py: Python<'py>, s: &v1::Spec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("version", &s.version)?;
    let actions = PyList::empty(py);
    for a in &s.actions {
        let x = PyDict::new(py);
        x.set_item("index", a.index)?;
        x.set_item("text", &a.text)?;
        actions.append(x)?;
    }
    d.set_item("actions", actions)?;
    let behaviors = PyList::empty(py);
    for b in &s.behaviors {
        let x = PyDict::new(py);
        x.set_item("name", &b.name)?;
        x.set_item("short_id", &b.short_id)?;
        x.set_item("unit", &b.unit)?;
        x.set_item("min", b.min)?;
        x.set_item("max", b.max)?;
        x.set_item("summary", &b.summary)?;
        x.set_item("time_limit_steps", b.time_limit_steps)?;
        behaviors.append(x)?;
    }
    d.set_item("behaviors", behaviors)?;
    let objects = PyList::empty(py);
    for o in &s.objects {
        let x = PyDict::new(py);
        x.set_item("name", &o.name)?;
        x.set_item("color", o.color.clone())?;
        x.set_item("corner_count", o.corner_count)?;
        let boxes = PyList::empty(py);
        for b in &o.boxes {
            let bx = PyDict::new(py);
            bx.set_item("size_cm", b.size_cm.clone())?;
            bx.set_item("at_cm", b.at_cm.clone())?;
            boxes.append(bx)?;
        }
        x.set_item("boxes", boxes)?;
        x.set_item("user_defined", o.user_defined)?;
        x.set_item("density", o.density)?;
        x.set_item("friction", o.friction)?;
        x.set_item("material", &o.material)?;
        objects.append(x)?;
    }
    d.set_item("objects", objects)?;
    let layout = PyList::empty(py);
    for b in &s.layout {
        let x = PyDict::new(py);
        x.set_item("name", &b.name)?;
        x.set_item("offset", b.offset)?;
        x.set_item("length", b.length)?;
        x.set_item("unit", &b.unit)?;
        layout.append(x)?;
    }
    d.set_item("layout", layout)?;
    d.set_item("low", PyArray1::from_vec(py, s.low.clone()))?;
    d.set_item("high", PyArray1::from_vec(py, s.high.clone()))?;
    d.set_item("marker_names", s.marker_names.clone())?;
    d.set_item("tactile_names", s.tactile_names.clone())?;
    let frames = PyList::empty(py);
    for f in &s.frames {
        let x = PyDict::new(py);
        x.set_item("name", &f.name)?;
        x.set_item("markers", f.markers.clone())?;
        frames.append(x)?;
    }
    d.set_item("frames", frames)?;
    d.set_item("dt", s.dt)?;
    d.set_item("camera_position", s.camera_position.clone())?;
    d.set_item("default_sample_every", s.default_sample_every)?;
    // The solver the server's worlds run (None from a server that does
    // not publish it).
    let solver = s.solver.as_ref().map(|v| solver_dict(py, v)).transpose()?;
    d.set_item("solver", solver)?;
    // The arm model, the behaviors' motions and the hand's geometry
    // (None from a server that does not publish them).
    let arm = s.arm.as_ref().map(|a| arm_dict(py, a)).transpose()?;
    d.set_item("arm", arm)?;
    let profiles = PyList::empty(py);
    for m in &s.motion_profiles {
        let x = PyDict::new(py);
        x.set_item("name", &m.name)?;
        x.set_item("summary", &m.summary)?;
        x.set_item("peak_speed", m.peak_speed)?;
        x.set_item("unit", &m.unit)?;
        x.set_item("shape", &m.shape)?;
        profiles.append(x)?;
    }
    d.set_item("motion_profiles", profiles)?;
    let hand = s.hand.as_ref().map(|h| hand_dict(py, h)).transpose()?;
    d.set_item("hand", hand)?;
    let pair = |p: &v1::MaterialPair| -> PyResult<Bound<'py, PyDict>> {
        let x = PyDict::new(py);
        x.set_item("material", &p.material)?;
        x.set_item("surface", &p.surface)?;
        x.set_item("coefficient", p.coefficient)?;
        x.set_item("range", (p.range_low, p.range_high))?;
        x.set_item("source", &p.source)?;
        Ok(x)
    };
    let materials = PyList::empty(py);
    for p in &s.materials {
        materials.append(pair(p)?)?;
    }
    d.set_item("materials", materials)?;
    d.set_item("friction_rule", &s.friction_rule)?;
    d.set_item("max_snapshot_bytes", s.max_snapshot_bytes)?;
    d.set_item("snapshot_format", &s.snapshot_format)?;
    d.set_item(
        "hand_on_table",
        s.hand_on_table.as_ref().map(pair).transpose()?,
    )?;
    Ok(d)
}

/// `Spec.solver` as a dict.
fn solver_dict<'py>(py: Python<'py>, v: &v1::SolverSpec) -> PyResult<Bound<'py, PyDict>> {
    let x = PyDict::new(py);
    x.set_item("engine", &v.engine)?;
    x.set_item("iterations", v.iterations)?;
    x.set_item("stabilization_iterations", v.stabilization_iterations)?;
    x.set_item("contact_frequency_hz", v.contact_frequency_hz)?;
    x.set_item("table_contact_frequency_hz", v.table_contact_frequency_hz)?;
    x.set_item("contact_damping_ratio", v.contact_damping_ratio)?;
    x.set_item("allowed_error_m", v.allowed_error_m)?;
    x.set_item("prediction_distance_m", v.prediction_distance_m)?;
    x.set_item("contact_recycling", v.contact_recycling)?;
    Ok(x)
}

/// `Spec.arm` as a dict.
fn arm_dict<'py>(py: Python<'py>, a: &v1::ArmSpec) -> PyResult<Bound<'py, PyDict>> {
    let x = PyDict::new(py);
    x.set_item("model", &a.model)?;
    x.set_item("servo_frequency_rad_s", a.servo_frequency_rad_s)?;
    x.set_item("press_bound_n", a.press_bound_n)?;
    x.set_item("press_filter_s", a.press_filter_s)?;
    x.set_item("table_stiffness_n_per_m", a.table_stiffness_n_per_m)?;
    x.set_item("grip_force_n", a.grip_force_n)?;
    x.set_item("finger_max_force_n", a.finger_max_force_n)?;
    x.set_item("finger_speed_m_s", a.finger_speed_m_s)?;
    x.set_item("settle_steps", a.settle_steps)?;
    x.set_item("settle_tolerance_rad", a.settle_tolerance_rad)?;
    x.set_item("back_off_m", a.back_off_m)?;
    x.set_item("contact_settle_steps", a.contact_settle_steps)?;
    x.set_item("slow_zone_m", a.slow_zone_m)?;
    x.set_item("approach_clearance_m", a.approach_clearance_m)?;
    x.set_item("touch_force_n", a.touch_force_n)?;
    x.set_item("lower_hold_n", a.lower_hold_n)?;
    x.set_item("rest_reach_m", a.rest_reach_m)?;
    Ok(x)
}

/// `Spec.hand` as a dict.
fn hand_dict<'py>(py: Python<'py>, h: &v1::HandSpec) -> PyResult<Bound<'py, PyDict>> {
    let x = PyDict::new(py);
    x.set_item("finger_length_m", h.finger_length_m)?;
    x.set_item("finger_thickness_m", h.finger_thickness_m)?;
    x.set_item("finger_width_m", h.finger_width_m)?;
    x.set_item("min_opening_m", h.min_opening_m)?;
    x.set_item("max_opening_m", h.max_opening_m)?;
    x.set_item("start_opening_m", h.start_opening_m)?;
    x.set_item("palm_offset_m", h.palm_offset_m)?;
    x.set_item("grip_offset_m", h.grip_offset_m)?;
    Ok(x)
}

/// A Step's answer judged by perception, held without the GIL until it is
/// turned into the dict Python sees ([`Judged::into_dict`]).
pub(crate) struct Judged {
    values: Vec<f32>,
    count: u32,
    time: f64,
    outcome: &'static str,
    out_of_reach: bool,
    steps: u32,
    behavior: String,
    judgement: Judgement,
    true_state: Option<v1::TrueState>,
    /// Rows, their width and the flat samples, when asked for.
    trajectory: Option<(usize, usize, Vec<f32>)>,
}

impl Judged {
    /// Judges Step response `r` of behavior `b`; `width` is the
    /// observation's length.
    pub(crate) fn new(
        r: v1::StepResponse,
        b: Behavior,
        perception: &Perception,
        width: usize,
        include_trajectory: bool,
    ) -> Result<Self, Failure> {
        let (values, count, time) = observation_parts(r.observation)?;
        let judgement = {
            let samples: Vec<&[f32]> = r.trajectory.iter().map(|o| o.values.as_slice()).collect();
            perception.judge(&samples, count as usize)
        };
        let trajectory = if include_trajectory {
            let rows = r.trajectory.len();
            let flat: Vec<f32> = r.trajectory.into_iter().flat_map(|o| o.values).collect();
            if flat.len() != rows * width {
                return Err(Failure::new(
                    Cause::Other,
                    "the server sent a ragged trajectory",
                ));
            }
            Some((rows, width, flat))
        } else {
            None
        };
        Ok(Judged {
            values,
            count,
            time,
            outcome: babbler::client::outcome_of(r.outcome).map_or("unspecified", |o| o.name()),
            out_of_reach: r.object_out_of_reach,
            steps: r.steps,
            behavior: b.to_string(),
            judgement,
            true_state: r.true_state,
            trajectory,
        })
    }

    /// The dict `Client.step` returns.
    pub(crate) fn into_dict<'py>(
        self,
        py: Python<'py>,
        perception: &Perception,
    ) -> PyResult<Bound<'py, PyDict>> {
        let judgement = &self.judgement;
        let d = PyDict::new(py);
        d.set_item("observation", PyArray1::from_vec(py, self.values))?;
        d.set_item("corner_count", self.count)?;
        d.set_item("sim_time", self.time)?;
        d.set_item("outcome", self.outcome)?;
        d.set_item("object_out_of_reach", self.out_of_reach)?;
        d.set_item("steps", self.steps)?;
        d.set_item("behavior", self.behavior)?;
        let inv = PyDict::new(py);
        let i2 = PyDict::new(py);
        let frame_moved = PyDict::new(py);
        for (j, (name, _)) in perception.layout.frames.iter().enumerate() {
            inv.set_item(name, judgement.invariants[j] * 100.0)?;
            i2.set_item(name, judgement.i2[j])?;
            frame_moved.set_item(name, judgement.frame_moved[j])?;
        }
        d.set_item("invariant_cm", inv)?;
        d.set_item("i2", i2)?;
        d.set_item("frame_moved", frame_moved)?;
        d.set_item("moved", judgement.moved)?;
        d.set_item("bound", judgement.bound())?;
        if let Some(t) = &self.true_state {
            let x = PyDict::new(py);
            x.set_item("object_position", t.object_position.clone())?;
            x.set_item("object_rotation", t.object_rotation.clone())?;
            x.set_item("joints", t.joints.clone())?;
            x.set_item("fingers", t.fingers.clone())?;
            x.set_item("grip_point", t.grip_point.clone())?;
            d.set_item("true_state", x)?;
        }
        if let Some((rows, width, flat)) = self.trajectory {
            let array = Array2::from_shape_vec((rows, width), flat)
                .map_err(|e| Failure::new(Cause::Other, format!("a malformed trajectory: {e}")))?;
            d.set_item("trajectory", array.into_pyarray(py))?;
        }
        Ok(d)
    }
}
