//! The published specification (`GetSpec`).

use super::*;

/// A constant as the decimal it was written as (0.005, not 0.004999999888).
pub(crate) fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// The published specification of a server with the paper's seven objects.
pub fn spec() -> v1::Spec {
    spec_with(&Catalogue::paper())
}

/// An object as the specification lists it.
pub(crate) fn object_spec(o: ObjectKind) -> v1::ObjectSpec {
    // To the micrometre, so that 0.3 m reads 30 cm.
    let cm = |m: f32| (decimal(m) * 1e8).round() / 1e6;
    v1::ObjectSpec {
        name: o.name().to_string(),
        color: o.spec().color.to_vec(),
        corner_count: o.corner_count() as u32,
        boxes: o
            .boxes()
            .iter()
            .map(|b| v1::ObjectBox {
                size_cm: b.size.iter().map(|&x| cm(x)).collect(),
                at_cm: b.centre.iter().map(|&x| cm(x)).collect(),
            })
            .collect(),
        user_defined: o.builtin_index().is_none(),
        density: decimal(o.spec().density),
        friction: decimal(o.spec().friction),
        material: o.spec().material.name().to_string(),
    }
}

/// The published specification of a server offering `catalogue`, built from
/// the world's tables.
pub fn spec_with(catalogue: &Catalogue) -> v1::Spec {
    let proto_behavior = |b: &Behavior| v1::Behavior {
        kind: affordance_proto::convert::kind_number(b.kind),
        parameter: b.parameter,
    };
    let (low, high) = flat_bounds();
    v1::Spec {
        version: env!("CARGO_PKG_VERSION").to_string(),
        actions: ACTIONS
            .iter()
            .enumerate()
            .map(|(i, a)| v1::Action {
                index: i as u32,
                behavior: Some(proto_behavior(a)),
                text: a.to_string(),
            })
            .collect(),
        behaviors: BEHAVIORS
            .iter()
            .map(|b| v1::BehaviorSpec {
                kind: affordance_proto::convert::kind_number(b.kind),
                name: b.name.to_string(),
                short_id: b.short.to_string(),
                unit: b.unit.unwrap_or("").to_string(),
                min: b.range[0],
                max: b.range[1],
                summary: b.summary.to_string(),
                time_limit_steps: b.time_limit,
            })
            .collect(),
        objects: catalogue
            .objects()
            .iter()
            .map(|&o| object_spec(o))
            .collect(),
        layout: LAYOUT
            .iter()
            .map(|b| v1::LayoutBlock {
                name: b.name.to_string(),
                offset: b.offset as u32,
                length: b.len as u32,
                unit: b.unit.to_string(),
            })
            .collect(),
        low,
        high,
        marker_names: MARKERS.iter().map(|m| m.name.to_string()).collect(),
        tactile_names: TACTILE_SENSORS.iter().map(|s| s.to_string()).collect(),
        frames: BODY_FRAMES
            .iter()
            .map(|f| v1::BodyFrameSpec {
                name: f.name.to_string(),
                markers: f.markers.iter().map(|&m| m as u32).collect(),
            })
            .collect(),
        dt: decimal(DT),
        camera_position: CAMERA_POSITION.iter().map(|&c| decimal(c)).collect(),
        default_sample_every: DEFAULT_SAMPLE_EVERY,
        solver: Some(solver_spec(&affordance_world::scene::solver_settings())),
        max_sequence: MAX_SEQUENCE as u32,
        max_sequence_trajectory_bytes: MAX_SEQUENCE_TRAJECTORY_BYTES as u64,
        arm: Some(arm_spec()),
        motion_profiles: affordance_world::world::MOTION_PROFILES
            .iter()
            .map(|m| v1::MotionProfile {
                name: m.name.to_string(),
                summary: m.summary.to_string(),
                peak_speed: decimal(m.peak_speed),
                unit: m.unit.to_string(),
                shape: m.shape.to_string(),
            })
            .collect(),
        hand: Some(hand_spec()),
        materials: material_pairs(),
        friction_rule: affordance_world::materials::COMBINE_RULE.to_string(),
        hand_on_table: Some(material_pair(
            "metal",
            "table",
            &affordance_world::materials::HAND_ON_LAMINATE,
        )),
        max_snapshot_bytes: affordance_world::MAX_STATE_BYTES as u64,
        snapshot_format: affordance_world::STATE_FORMAT.to_string(),
    }
}

/// One published coefficient.
pub(crate) fn material_pair(
    material: &str,
    surface: &str,
    p: &affordance_world::materials::MaterialPair,
) -> v1::MaterialPair {
    v1::MaterialPair {
        material: material.to_string(),
        surface: surface.to_string(),
        coefficient: decimal(p.coefficient),
        range_low: decimal(p.range[0]),
        range_high: decimal(p.range[1]),
        source: p.source.to_string(),
    }
}

/// Every material against itself and against every surface, as published.
pub(crate) fn material_pairs() -> Vec<v1::MaterialPair> {
    use affordance_world::materials::{Material, Surface};
    Material::ALL
        .iter()
        .flat_map(|m| {
            std::iter::once(material_pair(m.name(), "self", &m.own())).chain(
                Surface::ALL
                    .iter()
                    .map(|s| material_pair(m.name(), s.name(), &m.against(*s))),
            )
        })
        .collect()
}

/// How the arm is modelled and what bounds its contacts, as published.
pub(crate) fn arm_spec() -> v1::ArmSpec {
    use affordance_world::{scene, world};
    v1::ArmSpec {
        model: scene::ARM_MODEL.to_string(),
        servo_frequency_rad_s: decimal(scene::SERVO_FREQUENCY),
        press_bound_n: decimal(scene::PRESS_BOUND),
        press_filter_s: decimal(world::PRESS_FILTER),
        table_stiffness_n_per_m: decimal(scene::TABLE_STIFFNESS),
        grip_force_n: decimal(scene::GRIP_FORCE),
        finger_max_force_n: decimal(scene::FINGER_MAX_FORCE),
        finger_speed_m_s: decimal(scene::FINGER_SPEED),
        settle_steps: world::SETTLE_STEPS,
        settle_tolerance_rad: decimal(world::SETTLE_TOLERANCE),
        back_off_m: decimal(world::BACK_OFF),
        contact_settle_steps: world::CONTACT_SETTLE_STEPS,
        slow_zone_m: decimal(world::SLOW_ZONE),
        approach_clearance_m: decimal(world::APPROACH_CLEARANCE),
        touch_force_n: decimal(scene::TOUCH_FORCE),
        lower_hold_n: decimal(scene::LOWER_HOLD),
        rest_reach_m: decimal(scene::REST_REACH),
    }
}

/// The hand's geometry, as published.
pub(crate) fn hand_spec() -> v1::HandSpec {
    use affordance_world::robot;
    let [length, thickness, width] = robot::FINGER_SIZE;
    v1::HandSpec {
        finger_length_m: decimal(length),
        finger_thickness_m: decimal(thickness),
        finger_width_m: decimal(width),
        min_opening_m: 0.0,
        max_opening_m: decimal(robot::MAX_OPENING),
        start_opening_m: decimal(robot::START_OPENING),
        palm_offset_m: decimal(robot::PALM_OFFSET),
        grip_offset_m: decimal(robot::GRIP_OFFSET),
    }
}

/// The solver's settings as published.
pub(crate) fn solver_spec(s: &affordance_world::scene::SolverSettings) -> v1::SolverSpec {
    v1::SolverSpec {
        engine: affordance_world::scene::ENGINE.to_string(),
        iterations: s.iterations,
        stabilization_iterations: s.stabilization_iterations,
        contact_frequency_hz: decimal(s.contact_frequency_hz),
        table_contact_frequency_hz: decimal(s.table_contact_frequency_hz),
        prediction_distance_m: decimal(s.prediction_distance_m),
        contact_damping_ratio: decimal(s.contact_damping_ratio),
        allowed_error_m: decimal(s.allowed_error_m),
        contact_recycling: s.contact_recycling,
    }
}
