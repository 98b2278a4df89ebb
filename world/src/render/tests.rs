use super::*;
use crate::catalogue::ObjectKind;
use crate::observation::world_to_camera;
use crate::robot::{Link, RIGHT_FINGER};
use crate::world::Placement;
use crate::world::WorldConfig;

/// The brightness `k` with `pixel ≈ k × color` (each channel within 3
/// levels), if the pixel is a shade of `color`.
fn shade_of(pixel: [u8; 3], color: [f32; 3]) -> Option<f32> {
    let p = pixel.map(|c| c as f32 / 255.0);
    let dot: f32 = p.iter().zip(color).map(|(a, b)| a * b).sum();
    let k = dot / color.iter().map(|c| c * c).sum::<f32>();
    let close = p
        .iter()
        .zip(color)
        .all(|(a, b)| (a - k * b).abs() <= 3.0 / 255.0);
    (close && k > 0.0).then_some(k)
}

fn world(kind: ObjectKind) -> World {
    let placement = Placement {
        x: 0.28,
        y: 0.18,
        yaw: 0.4,
    };
    World::new(WorldConfig::new(kind).seed(5).placement(Some(placement))).unwrap()
}

fn pixel_at(image: &Image, camera: &Camera, p: [f32; 3]) -> [u8; 3] {
    let [x, y] = camera.project(p).expect("in front of the camera");
    image.pixel(x as u32, y as u32)
}

#[test]
fn the_overhead_camera_is_the_observations() {
    let camera = Camera::new(CameraView::Overhead, 320, 240).unwrap();
    for p in [[0.45, 0.1, 0.0], [0.2, -0.3, 0.12], [-0.1, 0.5, -0.7]] {
        let (a, b) = (camera.to_camera(p), world_to_camera(p));
        assert!(
            a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6),
            "{a:?} {b:?}"
        );
    }
    // Straight below the camera is the image centre; the robot's left
    // (+y) is the image's left, ahead (+x) is up.
    let centre = camera.project([0.35, 0.0, 0.0]).unwrap();
    assert!((centre[0] - 160.0).abs() < 1e-3 && (centre[1] - 120.0).abs() < 1e-3);
    let left_ahead = camera.project([0.5, 0.2, 0.0]).unwrap();
    assert!(left_ahead[0] < 160.0 && left_ahead[1] < 120.0);
}

/// The centre of a collider, from its body's pose.
fn collider_centre(w: &World, handle: ColliderHandle) -> [f32; 3] {
    let sets = w.physics();
    let c = &sets.colliders[handle];
    let body = &sets.bodies[c.parent().unwrap()];
    (*body.position() * *c.position_wrt_parent().unwrap())
        .translation
        .into()
}

/// The centre of the object's first box (the frames' origin is in their
/// hollow middle).
fn first_box_centre(w: &World) -> [f32; 3] {
    let corners = &w.object_corners()[..8];
    [0, 1, 2].map(|k| corners.iter().map(|c| c[k]).sum::<f32>() / 8.0)
}

#[test]
fn overhead_shows_the_object_in_its_colour_on_the_table() {
    let camera = Camera::new(CameraView::Overhead, 320, 240).unwrap();
    for kind in ObjectKind::ALL {
        let w = world(kind);
        let image = w.render(CameraView::Overhead, 320, 240).unwrap();
        let px = pixel_at(&image, &camera, first_box_centre(&w));
        let k = shade_of(px, kind.spec().color);
        assert!(k.is_some_and(|k| k > 0.8), "{kind}: {px:?}");
        // Far from the object and the arm and its shadow: the table's lit top.
        let table = pixel_at(&image, &camera, [0.6, -0.45, 0.0]);
        assert_eq!(table, shade(TABLE_COLOR, Vector::Z), "{kind}");
    }
    let w = world(ObjectKind::Stick);
    let image = w.render(CameraView::Overhead, 320, 240).unwrap();
    let red = pixel_at(&image, &camera, w.truth().object_position);
    assert!(red[0] > red[1] + 100 && red[0] > red[2] + 100, "{red:?}");
    // The hand's shadow, down the light onto the table, is the table
    // lit by the ambient term alone.
    let palm = Vector::from(collider_centre(&w, w.arm_handles().palm));
    let l = light();
    let shadow = palm - l * (palm.z / l.z);
    let dark = pixel_at(&image, &camera, shadow.into());
    assert_eq!(dark, lit(TABLE_COLOR, AMBIENT), "{shadow:?}");
}

#[test]
fn the_oblique_view_shows_the_arm_and_the_object() {
    let w = world(ObjectKind::Dumbbell);
    let image = w.render(CameraView::Oblique, 320, 240).unwrap();
    let camera = Camera::new(CameraView::Oblique, 320, 240).unwrap();
    let arm = w.arm_handles();
    // The right finger faces this camera; the palm is above the fingers.
    let finger = pixel_at(
        &image,
        &camera,
        collider_centre(&w, arm.finger_colliders[RIGHT_FINGER]),
    );
    assert!(shade_of(finger, FINGER_COLOR).is_some(), "{finger:?}");
    let hand = pixel_at(&image, &camera, collider_centre(&w, arm.palm));
    assert!(
        shade_of(hand, LINK_COLORS[Link::Hand as usize]).is_some(),
        "{hand:?}"
    );
    let object = pixel_at(&image, &camera, w.truth().object_position);
    assert!(
        shade_of(object, ObjectKind::Dumbbell.spec().color).is_some(),
        "{object:?}"
    );
    // The base and the top of the shoulder are in the picture too.
    for p in [[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], w.truth().grip_point] {
        let [x, y] = camera.project(p).unwrap();
        assert!(
            (0.0..320.0).contains(&x) && (0.0..240.0).contains(&y),
            "{p:?}"
        );
    }
}

#[test]
fn moving_the_arm_changes_the_picture() {
    let still = world(ObjectKind::Stick);
    let mut moved = world(ObjectKind::Stick);
    moved.step_action(1).unwrap(); // rotate-arm(+20)
    for view in CameraView::ALL {
        let before = still.render(view, 320, 240).unwrap();
        let after = moved.render(view, 320, 240).unwrap();
        let changed = before
            .rgb
            .chunks(3)
            .zip(after.rgb.chunks(3))
            .filter(|(a, b)| a != b)
            .count();
        assert!(changed > 500, "{view}: {changed} pixels changed");
        // The same world draws the same picture.
        assert_eq!(still.render(view, 320, 240).unwrap(), before);
    }
}

#[test]
fn the_png_decodes_to_the_same_picture() {
    let image = world(ObjectKind::Mallet)
        .render(CameraView::Oblique, 200, 150)
        .unwrap();
    let bytes = image.to_png().unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes.as_slice()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (200, 150));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(&buf[..info.buffer_size()], image.rgb.as_slice());
}

#[test]
fn bad_sizes_and_views_are_refused() {
    let w = world(ObjectKind::Stick);
    for (width, height) in [(0, 240), (15, 240), (320, 2049), (u32::MAX, u32::MAX)] {
        assert_eq!(
            w.render(CameraView::Overhead, width, height),
            Err(RenderError::Size { width, height })
        );
    }
    for (width, height) in [(16, 16), (2048, 16)] {
        let image = w.render(CameraView::Oblique, width, height).unwrap();
        assert_eq!(image.rgb.len(), (width * height * 3) as usize);
    }
    assert_eq!("Oblique".parse::<CameraView>(), Ok(CameraView::Oblique));
    assert_eq!(" overhead".parse::<CameraView>(), Ok(CameraView::Overhead));
    assert!(matches!(
        "side".parse::<CameraView>(),
        Err(RenderError::UnknownView(_))
    ));
}

#[test]
fn frames_of_a_long_behavior_stay_bounded_and_evenly_spaced() {
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(2).sample_every(1)).unwrap();
    let camera = Camera::new(CameraView::Overhead, 32, 24).unwrap();
    // touch-object sampled every physics step: hundreds of samples.
    let b = Behavior::from_action(8).unwrap();
    let (r, frames) = step_with_frames(&mut w, b, &camera, 1).unwrap();
    assert!(
        r.trajectory.len() > MAX_FRAMES,
        "{} samples",
        r.trajectory.len()
    );
    assert!(
        frames.len() <= MAX_FRAMES && frames.len() > MAX_FRAMES / 4,
        "{}",
        frames.len()
    );
    let times: Vec<f64> = frames.iter().map(|(t, _)| *t).collect();
    assert_eq!(times[0], r.trajectory[0].observation.sim_time);
    assert_eq!(*times.last().unwrap(), w.sim_time());
    // Evenly spaced but for the last gap, which may be shorter.
    let gap = times[1] - times[0];
    for pair in times[..times.len() - 1].windows(2) {
        assert!(((pair[1] - pair[0]) - gap).abs() < 1e-9, "{times:?}");
    }
    // Wide spacing: the first and the last sample only.
    let (_, frames) =
        step_with_frames(&mut w, Behavior::from_action(1).unwrap(), &camera, 1000).unwrap();
    assert_eq!(frames.len(), 2, "the first and the last sample");
}

#[test]
fn large_frames_get_fewer_slots() {
    let small = Camera::new(CameraView::Overhead, 320, 240).unwrap();
    let large = Camera::new(CameraView::Overhead, 2048, 2048).unwrap();
    assert_eq!(frame_capacity(&small), MAX_FRAMES);
    let n = frame_capacity(&large);
    assert!((2..MAX_FRAMES).contains(&n));
    assert!(n * 2048 * 2048 * 3 <= MAX_FRAME_BYTES);
}
