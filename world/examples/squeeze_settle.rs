//! The squeeze across masses (the objects file's range (docs/server.md): user boxes of
//! densities 100–5000 kg/m³, 0.05 to 2 kg, and the seven's graspable bars):
//! after both inner faces touch, how high the squeeze peaks (the gripper's
//! bound is 30 N), from which step it stays within 26 ± 2 N (40 asked), and
//! how fast the object moves while the fingers close (0.15 m/s asked). A
//! sample every step, two seeds an object.
//!
//! `cargo run --release -p affordance-world --example squeeze_settle`

use affordance_world::squeeze::measure::{CLOSING_SPEED_BOUND, SETTLE_STEPS, measure_close};
use affordance_world::{ObjectKind, World, WorldConfig, parse_objects, parse_sequence, scene};

fn main() {
    // (size in cm, density): 0.05 kg at density 100 on a tall bar; 0.05 and
    // 0.94 kg on the stick's bar; 0.5 and 2.0 kg on a thicker one (all
    // inside the start opening).
    let boxes = [
        ([30.0, 3.5, 4.8], 100.0),
        ([30.0, 2.5, 2.5], 267.0),
        ([30.0, 2.5, 2.5], 5000.0),
        ([30.0, 3.5, 3.8], 1253.0),
        ([30.0, 3.5, 3.8], 5000.0),
    ];
    let mut kinds: Vec<ObjectKind> = boxes
        .iter()
        .enumerate()
        .map(|(i, (size, density))| {
            let text = format!(
                "[[object]]\nname = \"box-{i}\"\ncolor = [0.5, 0.5, 0.5]\ndensity = {density}\n\
                 [[object.box]]\nsize = [{}, {}, {}]\nat = [0, 0]\n",
                size[0], size[1], size[2]
            );
            parse_objects(&text, "squeeze", &[]).expect("a valid box")[0]
        })
        .collect();
    kinds.extend([ObjectKind::Stick, ObjectKind::Spindle, ObjectKind::Dumbbell]);
    for kind in kinds {
        let offset = if kind == ObjectKind::Spindle {
            "+10"
        } else {
            "0"
        };
        for seed in [1, 2] {
            // A sample every step, so that the close's trajectory is every step.
            let mut w =
                World::new(WorldConfig::new(kind).seed(seed).sample_every(1)).expect("world");
            w.step_action(0).expect("h0");
            w.step(parse_sequence(&format!("touch-object({offset})")).unwrap()[0])
                .expect("touch");
            let m = measure_close(&mut w)
                .expect("close")
                .unwrap_or_else(|| panic!("{kind} seed {seed}: never pinched"));
            println!(
                "{:<9} seed {seed}: {:.2} kg, peak {:.1} N ({}), within 26 ± 2 N from step {} after the pinch ({}), fastest while closing {:.3} m/s ({})",
                kind.name(),
                kind.boxes()
                    .iter()
                    .map(|b| b.size[0] * b.size[1] * b.size[2])
                    .sum::<f32>()
                    * kind.spec().density,
                m.peak,
                if m.peak <= scene::FINGER_MAX_FORCE {
                    "ok"
                } else {
                    "over the bound"
                },
                m.settled_at,
                if m.settled_at <= SETTLE_STEPS {
                    "ok"
                } else {
                    "late"
                },
                m.fastest,
                if m.fastest <= CLOSING_SPEED_BOUND {
                    "ok"
                } else {
                    "over 0.15 m/s"
                },
            );
        }
    }
}
