//! Free functions of the world's geometry: the hand-frame spread, the
//! depth below the table, camera points, placement checks, rest poses.

use super::*;

/// The object's corners' spread relative to the hand, from the simulator's
/// own poses: the mean over corners of the RMS distance of each corner from
/// its mean position in the hand frame, over the samples (m). The invariant
/// I1 of the paper, computed from the truth instead of perception.
pub fn hand_frame_spread(samples: &[Sample], object: ObjectKind) -> f32 {
    let local = object.local_corners();
    let per_sample: Vec<Vec<Vector>> = samples
        .iter()
        .map(|s| {
            let t = &s.truth;
            let hand = Pose::from_parts(
                Vector::from(t.hand_position),
                Rotation::from_array(t.hand_rotation),
            );
            let obj = Pose::from_parts(
                Vector::from(t.object_position),
                Rotation::from_array(t.object_rotation),
            );
            local
                .iter()
                .map(|c| hand.inverse_transform_point(obj.transform_point(Vector::from(*c))))
                .collect()
        })
        .collect();
    let n = per_sample.len() as f32;
    let mut total = 0.0;
    for i in 0..local.len() {
        let mean = per_sample.iter().fold(Vector::ZERO, |a, s| a + s[i]) / n;
        let var: f32 = per_sample
            .iter()
            .map(|s| (s[i] - mean).length_squared())
            .sum::<f32>()
            / n;
        total += var.sqrt();
    }
    total / local.len() as f32
}

/// Above this height of the wrist pitch axis (m), no part of the hand can
/// reach the table top: the fingertips are 14 cm from it, the palm's corners
/// nearer.
pub(super) const TABLE_REACH: f32 = 0.16;

/// How deep the box of half-extents `half` at `pose` (world frame) reaches
/// below the table top (m; 0 where it is above it or off the table).
pub(super) fn depth_below_table(pose: Pose, half: [f32; 3]) -> f32 {
    let [x0, x1] = [
        scene::TABLE_CENTRE_X - scene::TABLE_HALF[0],
        scene::TABLE_CENTRE_X + scene::TABLE_HALF[0],
    ];
    let mut depth = 0.0f32;
    for corner in 0..8 {
        let sign = |bit: u32| if corner & bit == 0 { -1.0 } else { 1.0 };
        let local = Vector::new(sign(1) * half[0], sign(2) * half[1], sign(4) * half[2]);
        let p = pose.transform_point(local);
        if p.z < 0.0 && (x0..=x1).contains(&p.x) && p.y.abs() <= scene::TABLE_HALF[1] {
            depth = depth.max(-p.z);
        }
    }
    depth
}

pub(super) fn camera(p: Vector) -> [f32; 3] {
    clamp_camera_point(world_to_camera(p.into()))
}

pub(super) fn check_sample_every(every: u32) -> Result<u32, WorldError> {
    match every {
        0 => Ok(DEFAULT_SAMPLE_EVERY),
        1..=MAX_SAMPLE_EVERY => Ok(every),
        _ => Err(WorldError::SampleEvery(every)),
    }
}

/// Checks an explicit placement against the reachable zone.
pub fn validate_placement(p: Placement) -> Result<(), WorldError> {
    let fail = |reason| WorldError::Placement {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
        reason,
    };
    if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()) {
        return Err(fail("not finite"));
    }
    let r = (p.x * p.x + p.y * p.y).sqrt() as f32;
    if !(REACH_DISTANCE[0]..=REACH_DISTANCE[1]).contains(&r) {
        return Err(fail("distance from the waist axis out of range"));
    }
    if atan2(p.y as f32, p.x as f32).abs() > REACH_BEARING {
        return Err(fail("bearing out of range"));
    }
    Ok(())
}

/// The pose at which `kind` rests on the table at `placement`: its main axis
/// at the given yaw; level, or for objects that rest on an end
/// ([`ObjectSpec::rests_on_end`](crate::catalogue::ObjectSpec)) tilted about
/// `v` until the end at −u reaches the table; its lowest corner 0.5 mm above
/// the table. Physics then settles it from there.
pub fn rest_pose(kind: ObjectKind, placement: Placement) -> Pose {
    let corners = kind.local_corners();
    let end_u = corners.iter().map(|c| c[0]).fold(f32::MAX, f32::min);
    // Height of a corner for a tilt t about v (negative t lowers −u).
    let z = |p: &[f32; 3], t: f32| -p[0] * sin(t) + p[2] * cos(t);
    let lowest = |t: f32, at_end: bool| {
        corners
            .iter()
            .filter(|c| (c[0] - end_u).abs() < 1e-6 || !at_end)
            .map(|c| z(c, t))
            .fold(f32::MAX, f32::min)
    };
    let mut tilt = 0.0f32;
    if kind.spec().rests_on_end {
        while tilt > -0.6 && lowest(tilt, true) > lowest(tilt, false) + 1e-5 {
            tilt -= 0.0005;
        }
    }
    // Any finite yaw is a turn: one past a full turn is brought within it
    // first (as f32, a yaw past 3.4e38 would be infinite).
    let yaw = if placement.yaw.abs() > std::f64::consts::TAU {
        placement.yaw.rem_euclid(std::f64::consts::TAU)
    } else {
        placement.yaw
    };
    let rotation = Rotation::from_rotation_z(yaw as f32) * Rotation::from_rotation_y(tilt);
    Pose::from_parts(
        Vector::new(
            placement.x as f32,
            placement.y as f32,
            -lowest(tilt, false) + 0.0005,
        ),
        rotation,
    )
}
