//! The messages of `affordance.v1` to the world's types and back, with
//! the service's faults: the conversions themselves are
//! `affordance_proto::convert`'s.

use super::*;

pub(crate) fn placement(p: Option<v1::Placement>) -> Option<Placement> {
    p.map(Placement::from)
}

pub(crate) fn behavior_of(action: Option<v1::step_request::Action>) -> Result<Behavior, Fault> {
    match action.ok_or(Fault::NoAction)? {
        v1::step_request::Action::Discrete(i) => discrete(i),
        v1::step_request::Action::Behavior(b) => parametrized(b),
    }
}

/// A sequence's behaviors, every one checked.
pub(crate) fn sequence_of(actions: Vec<v1::SequenceAction>) -> Result<Vec<Behavior>, Fault> {
    if actions.is_empty() || actions.len() > MAX_SEQUENCE {
        return Err(Fault::SequenceLength(actions.len()));
    }
    actions
        .into_iter()
        .enumerate()
        .map(|(index, a)| {
            let action = a.action.ok_or(Fault::NoAction);
            action
                .and_then(|a| match a {
                    v1::sequence_action::Action::Discrete(i) => discrete(i),
                    v1::sequence_action::Action::Behavior(b) => parametrized(b),
                })
                .map_err(|f| Fault::InSequence {
                    index,
                    fault: Box::new(f),
                })
        })
        .collect()
}

pub(crate) fn discrete(index: u32) -> Result<Behavior, Fault> {
    Ok(Behavior::from_action(index).map_err(WorldError::from)?)
}

pub(crate) fn parametrized(b: v1::Behavior) -> Result<Behavior, Fault> {
    let b = affordance_proto::convert::behavior_of(&b).ok_or(Fault::Kind(b.kind))?;
    b.validate().map_err(WorldError::from)?;
    Ok(b)
}

pub(crate) fn observation(o: &Observation) -> v1::Observation {
    o.into()
}

pub(crate) fn outcome(o: Outcome) -> v1::Outcome {
    o.into()
}

/// The camera and format a request asks for (defaults: overhead, 320 × 240, PNG).
pub(crate) fn render_settings(
    s: Option<v1::RenderSettings>,
) -> Result<(Camera, v1::ImageFormat), Fault> {
    let s = s.unwrap_or_default();
    let view = if s.camera.is_empty() {
        CameraView::Overhead
    } else {
        s.camera.parse()?
    };
    let (width, height) = match (s.width, s.height) {
        (0, 0) => (DEFAULT_WIDTH, DEFAULT_HEIGHT),
        size => size,
    };
    let format = match v1::ImageFormat::try_from(s.format) {
        Ok(v1::ImageFormat::Unspecified | v1::ImageFormat::Png) => v1::ImageFormat::Png,
        Ok(v1::ImageFormat::Rgb) => v1::ImageFormat::Rgb,
        Err(_) => return Err(Fault::Format(s.format)),
    };
    Ok((Camera::new(view, width, height)?, format))
}

pub(crate) fn proto_image(
    sim_time: f64,
    image: Image,
    format: v1::ImageFormat,
) -> Result<v1::Image, RenderError> {
    let data = match format {
        v1::ImageFormat::Rgb => image.rgb,
        _ => image.to_png()?,
    }
    .into();
    Ok(v1::Image {
        width: image.width,
        height: image.height,
        format: format as i32,
        data,
        sim_time,
    })
}

pub(crate) fn step_response(r: StepResult, include_trajectory: bool) -> v1::StepResponse {
    let last = r.last();
    let t = last.truth;
    let doubles = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
    v1::StepResponse {
        observation: Some(observation(&last.observation)),
        trajectory: if include_trajectory {
            r.trajectory
                .iter()
                .map(|s| observation(&s.observation))
                .collect()
        } else {
            Vec::new()
        },
        object_out_of_reach: r.object_out_of_reach,
        outcome: outcome(r.outcome) as i32,
        steps: r.steps,
        true_state: Some(v1::TrueState {
            object_position: doubles(&t.object_position),
            object_rotation: doubles(&t.object_rotation),
            joints: doubles(&t.joints),
            fingers: doubles(&t.fingers),
            grip_point: doubles(&t.grip_point),
        }),
        frames: Vec::new(),
    }
}
