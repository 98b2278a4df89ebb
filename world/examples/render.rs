//! Draws a world from both cameras and writes the pictures as PNG files:
//! `<prefix>-overhead.png` and `<prefix>-oblique.png`, after an optional
//! behavior sequence, at 320×240 or the size given last (`640x480`).
//!
//! `cargo run --release -p affordance-world --example render -- /tmp/render dumbbell 7 "touch-object(0) close-gripper lift-arm(+20)"`

use std::process::ExitCode;

use affordance_world::render::{DEFAULT_HEIGHT, DEFAULT_WIDTH};
use affordance_world::{CameraView, ObjectKind, World, WorldConfig, parse_sequence};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (prefix, object, seed, sequence, size) = match args.as_slice() {
        [p, o, s] => (p, o, s, "", None),
        [p, o, s, q] => (p, o, s, q.as_str(), None),
        [p, o, s, q, z] => (p, o, s, q.as_str(), Some(z.as_str())),
        _ => {
            eprintln!("usage: render <prefix> <object> <seed> [\"<sequence>\" [WxH]]");
            return ExitCode::from(2);
        }
    };
    let run = || -> anyhow::Result<()> {
        let object: ObjectKind = object.parse()?;
        let seed: u64 = seed.parse()?;
        let (width, height) = match size {
            None => (DEFAULT_WIDTH, DEFAULT_HEIGHT),
            Some(z) => {
                let (w, h) = z
                    .split_once('x')
                    .ok_or_else(|| anyhow::anyhow!("size {z:?} is not WxH"))?;
                (w.parse()?, h.parse()?)
            }
        };
        let mut world = World::new(WorldConfig::new(object).seed(seed))?;
        if !sequence.trim().is_empty() {
            for b in parse_sequence(sequence)? {
                let r = world.step(b)?;
                println!("{b}: {:?}", r.outcome);
            }
        }
        for view in CameraView::ALL {
            let image = world.render(view, width, height)?;
            let path = format!("{prefix}-{view}.png");
            std::fs::write(&path, image.to_png()?)?;
            println!("wrote {path}");
        }
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
