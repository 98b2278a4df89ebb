use affordance_world::{ObjectKind, World, parse_sequence};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let obj: ObjectKind = args[1].parse().unwrap();
    let seed: u64 = args[2].parse().unwrap();
    let mut w = World::new(obj, seed, 1, None).unwrap();
    w.step_action(0).unwrap();
    for b in parse_sequence(&args[3]).unwrap() {
        let r = w.step(b).unwrap();
        println!("== {:?} {:?} steps {}", b, r.outcome, r.steps);
        for (i, s) in r.trajectory.iter().enumerate() {
            if i % 2 == 0 && i < 160 {
                let t = &s.truth;
                println!("  f {:.4} sens {:?} tips {:?} edges {:.1} obj z {:.3}", t.fingers[0], t.touch.sensors.map(|x| (x*10.0).round()/10.0), t.touch.tips.map(|x| (x*10.0).round()/10.0), t.touch.edges, t.object_position[2]);
            }
        }
    }
}
