//! Speed of the world: physics steps per second for the whole scene (idle,
//! and holding the stick or the dumbbell), behaviors per second for a mixed
//! sequence, and the time to reset a world. Also prints, once, how well a
//! held object stays in the hand under the chosen solver settings.
//!
//! `cargo bench -p affordance-world --bench world`
#![allow(missing_docs)] // criterion_group! generates an undocumented function.

use affordance_world::{ObjectKind, World, WorldConfig, hand_frame_spread, parse_sequence};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn holding(object: ObjectKind) -> World {
    let mut w = World::new(WorldConfig::new(object).seed(3)).unwrap();
    for b in parse_sequence("h0 touch-object(0) close-gripper lift-arm(+20)").unwrap() {
        w.step(b).unwrap();
    }
    w
}

/// The worst hand-frame spread of the held object over rotate-arm,
/// rotate-wrist and pitch-wrist (both ways), in cm.
fn grasp_quality(object: ObjectKind) -> f32 {
    let mut w = holding(object);
    let shake = "rotate-arm(+20) rotate-wrist(+20) pitch-wrist(-20) rotate-arm(-20) rotate-wrist(-20) pitch-wrist(+20)";
    parse_sequence(shake)
        .unwrap()
        .into_iter()
        .map(|b| hand_frame_spread(&w.step(b).unwrap().trajectory, object))
        .fold(0.0, f32::max)
        * 100.0
}

fn physics(c: &mut Criterion) {
    for object in [ObjectKind::Stick, ObjectKind::Dumbbell] {
        eprintln!(
            "grasp quality, {object}: worst hand-frame I1 over the wrist and arm behaviors = {:.2} cm",
            grasp_quality(object)
        );
    }
    let mut g = c.benchmark_group("physics_step");
    g.throughput(Throughput::Elements(1));
    let mut idle = World::new(WorldConfig::new(ObjectKind::Stick).seed(3)).unwrap();
    g.bench_function("idle_stick", |b| b.iter(|| idle.advance(1)));
    let mut stick = holding(ObjectKind::Stick);
    g.bench_function("holding_stick", |b| b.iter(|| stick.advance(1)));
    let mut dumbbell = holding(ObjectKind::Dumbbell);
    g.bench_function("holding_dumbbell", |b| b.iter(|| dumbbell.advance(1)));
    g.finish();
}

fn behaviors(c: &mut Criterion) {
    // One of each discrete action, in an order that grasps, carries and drops.
    let mixed = [0u32, 8, 13, 10, 1, 3, 5, 2, 4, 6, 11, 12, 0, 7, 9];
    let mut g = c.benchmark_group("behaviors");
    g.sample_size(10);
    g.throughput(Throughput::Elements(mixed.len() as u64));
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(3)).unwrap();
    g.bench_function("mixed_sequence", |b| {
        b.iter(|| {
            for &a in &mixed {
                w.step_action(a).unwrap();
            }
        })
    });
    g.finish();
    let mut steps = 0u64;
    let mut w = World::new(WorldConfig::new(ObjectKind::Stick).seed(3)).unwrap();
    for &a in &mixed {
        steps += u64::from(w.step_action(a).unwrap().steps);
    }
    eprintln!(
        "mixed sequence: {steps} physics steps for {} behaviors",
        mixed.len()
    );
}

fn reset(c: &mut Criterion) {
    let mut g = c.benchmark_group("reset");
    for object in [ObjectKind::Stick, ObjectKind::Mallet, ObjectKind::PiFrame] {
        let mut w = World::new(WorldConfig::new(object).seed(3)).unwrap();
        g.bench_function(object.name(), |b| {
            b.iter(|| w.reset(None, None, None).unwrap())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = physics, behaviors, reset
}
criterion_main!(benches);
