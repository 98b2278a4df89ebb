//! Each behavior of a sequence with its outcome, its peak press and where
//! the object went: `cargo run --release -p affordance-world --example
//! press_trace -- OBJECT SEED "SEQUENCE"`.

use affordance_world::{ObjectKind, World, WorldConfig, parse_sequence};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [object, seed, sequence] = args.as_slice() else {
        eprintln!("usage: press_trace OBJECT SEED \"SEQUENCE\"");
        std::process::exit(2);
    };
    let object = ObjectKind::ALL
        .into_iter()
        .find(|o| o.name() == object)
        .unwrap_or_else(|| {
            eprintln!("no object {object}");
            std::process::exit(2)
        });
    let seed: u64 = seed.parse().expect("a seed");
    let mut w =
        World::new(WorldConfig::new(object).seed(seed).sample_every(1)).expect("a valid world");
    for b in parse_sequence(&format!("h0 {sequence}")).expect("a valid sequence") {
        let verbose = std::env::var_os("TRACE").is_some();
        let mut k = 0u32;
        let r = w
            .step_sampled(b, &mut |w: &World| {
                k += 1;
                if verbose && k.is_multiple_of(4) {
                    let t = w.touch();
                    println!(
                        "    {k:>4} sensors {:?} tips {:?} edges {:.1}",
                        t.sensors, t.tips, t.edges
                    );
                }
            })
            .expect("the behavior runs");
        let c = w.object_corners();
        let n = c.len() as f32;
        let p = c.iter().fold([0.0f32; 3], |a, q| {
            [a[0] + q[0] / n, a[1] + q[1] / n, a[2] + q[2] / n]
        });
        println!(
            "{:<22} {:<10?} steps {:>5} peak press {:>6.1} N  object at {:.3} {:.3} {:.3}",
            b.to_string(),
            r.outcome,
            r.steps,
            r.peak_press,
            p[0],
            p[1],
            p[2]
        );
    }
}
