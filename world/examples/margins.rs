//! The lift, no-lift, opening, held-stick, touch-force and settling criteria
//! of the physics tests (world/tests/physics.rs) over more starts than
//! the tests run: `SEEDS` random placements (default 16) and eight
//! placements at the edges of the band. For each case it prints the worst
//! value found (least rise, largest hand-frame spread, largest force on a
//! touch, largest settling tilt) and in how many starts the test's limit was
//! crossed, so that a solver setting can be judged by its margins and not
//! only by the tests passing.
//!
//! `SEEDS=40 cargo run --release -p affordance-world --example margins`

use affordance_world::world::{PLACEMENT_BEARING, PLACEMENT_DISTANCE};
use affordance_world::{
    ObjectKind as O, Placement, StepResult, World, WorldConfig, hand_frame_spread, parse_sequence,
};

/// A start: a seed, and a placement or none (the seed's own).
type Start = (u64, Option<Placement>);

/// h0 then `seq` from `seed`: the results of `seq`'s behaviors.
fn run(o: O, seed: Start, seq: &str) -> Vec<StepResult> {
    let mut w = World::new(WorldConfig::new(o).seed(seed.0).placement(seed.1)).unwrap();
    w.step_action(0).unwrap();
    parse_sequence(seq)
        .unwrap()
        .into_iter()
        .map(|b| w.step(b).unwrap())
        .collect()
}

/// h0, touch-object(`offset`), close-gripper, lift-arm(+20): the lift.
fn grasp_and_lift(o: O, start: Start, offset: &str) -> StepResult {
    let seq = format!("touch-object({offset}) close-gripper lift-arm(+20)");
    run(o, start, &seq).swap_remove(2)
}

fn main() {
    let n: u64 = std::env::var("SEEDS").map_or(16, |v| v.parse().unwrap());
    let [near, far] = PLACEMENT_DISTANCE.map(f64::from);
    let b = f64::from(PLACEMENT_BEARING);
    let at = Placement::polar;
    let mut seeds: Vec<Start> = (1..=n).map(|s| (s, None)).collect();
    // The band's corners, as the tests run them, and four more of its edges.
    for p in Placement::band_corners().into_iter().chain([
        at(near, 0.0, 0.0),
        at(far, 0.0, std::f64::consts::FRAC_PI_2),
        at(near, -b, -b + std::f64::consts::FRAC_PI_2),
        at(far, b, b + std::f64::consts::PI),
    ]) {
        seeds.push((0, Some(p)));
    }
    let mut lines = vec![];
    let mut total_fail = 0;
    for (o, off) in [
        (O::Stick, "-10"),
        (O::Stick, "0"),
        (O::Stick, "+10"),
        (O::Dumbbell, "0"),
        (O::Spindle, "-10"),
        (O::Spindle, "+10"),
        (O::Mallet, "0"),
        (O::Mallet, "-10"),
    ] {
        let (mut minrise, mut maxspread, mut fail) = (f32::MAX, 0f32, 0);
        for &s in &seeds {
            let r = grasp_and_lift(o, s, off);
            let (h, sp) = (r.object_rise(), hand_frame_spread(&r.trajectory, o));
            minrise = minrise.min(h);
            maxspread = maxspread.max(sp);
            if !(h >= 0.15 && sp < 0.02) {
                fail += 1;
            }
        }
        total_fail += fail;
        lines.push(format!(
            "lift {o} {off}: min rise {:.3} max spread {:.2} cm fail {fail}",
            minrise,
            maxspread * 100.0
        ));
    }
    for (o, off) in [
        (O::Dumbbell, "-10"),
        (O::Dumbbell, "+10"),
        (O::Spindle, "0"),
        (O::Mallet, "+10"),
    ] {
        let (mut maxrise, mut fail) = (0f32, 0);
        for &s in &seeds {
            let h = grasp_and_lift(o, s, off).object_rise();
            maxrise = maxrise.max(h);
            if h >= 0.02 {
                fail += 1;
            }
        }
        total_fail += fail;
        lines.push(format!(
            "no-lift {o} {off}: max rise {maxrise:.3} fail {fail}"
        ));
    }
    for (o, off) in [(O::HFrame, "-10"), (O::HFrame, "+10"), (O::PiFrame, "-10")] {
        let (mut minslide, mut maxspread, mut fail) = (f32::MAX, 0f32, 0);
        for &s in &seeds {
            for turn in ["+20", "-20"] {
                let r = run(
                    o,
                    s,
                    &format!("touch-object({off}) open-gripper rotate-arm({turn})"),
                );
                let (d, sp) = (r[2].object_slide(), hand_frame_spread(&r[2].trajectory, o));
                minslide = minslide.min(d);
                maxspread = maxspread.max(sp);
                if !(d > 0.05 && sp < 0.02) {
                    fail += 1;
                }
            }
        }
        total_fail += fail;
        lines.push(format!(
            "open {o} {off}: min slide {minslide:.3} max spread {:.2} cm fail {fail}",
            maxspread * 100.0
        ));
    }
    {
        let (mut maxspread, mut fail) = (0f32, 0);
        for &s in &seeds {
            let r = run(
                O::Stick,
                s,
                "touch-object(0) close-gripper lift-arm(+20) rotate-arm(+20) rotate-wrist(+20) pitch-wrist(-20) rotate-arm(-20) rotate-wrist(-20) pitch-wrist(+20)",
            );
            let mut bad = false;
            for st in &r[3..9] {
                let sp = hand_frame_spread(&st.trajectory, O::Stick);
                maxspread = maxspread.max(sp);
                if sp >= 0.01 || st.last().truth.object_position[2] <= 0.15 {
                    bad = true;
                }
            }
            if bad {
                fail += 1;
            }
        }
        total_fail += fail;
        lines.push(format!(
            "held stick shake: max spread {:.2} cm fail {fail}",
            maxspread * 100.0
        ));
    }
    {
        let (mut maxf, mut fail) = (0f32, 0);
        for (o, off) in [
            (O::Stick, "0"),
            (O::HFrame, "+10"),
            (O::Dumbbell, "+10"),
            (O::Beam, "0"),
            (O::Spindle, "0"),
        ] {
            for &s in &seeds {
                let f = run(o, s, &format!("touch-object({off})"))[0]
                    .last()
                    .truth
                    .touch
                    .total();
                maxf = maxf.max(f);
                if f >= 8.0 {
                    fail += 1;
                }
            }
        }
        total_fail += fail;
        lines.push(format!("touch: max hand force {maxf:.1} N fail {fail}"));
    }
    {
        let (mut maxtilt, mut fail) = (0f32, 0);
        for o in O::ALL {
            if o.spec().rests_on_end {
                continue;
            }
            for &s in &seeds {
                let c = World::new(WorldConfig::new(o).seed(s.0).placement(s.1))
                    .unwrap()
                    .object_corners();
                let t = (c[4][2] - c[5][2]).abs();
                maxtilt = maxtilt.max(t);
                if t >= 0.002 {
                    fail += 1;
                }
            }
        }
        total_fail += fail;
        lines.push(format!(
            "settle: max tilt {:.2} mm fail {fail}",
            maxtilt * 1000.0
        ));
    }
    for l in lines {
        println!("{l}");
    }
    println!(
        "total failures: {total_fail} over {} starts ({n} seeds and 8 placements at the band's edges)",
        seeds.len()
    );
}
