use super::*;

#[test]
fn provenance_names_the_settings_two_runs_differ_in() {
    let a = provenance(5);
    assert!(a.settings_differing_from(&a).is_empty());
    let mut b = provenance(3);
    b.strategy = "progress".parse().unwrap();
    b.servers = vec!["http://elsewhere:1".into()];
    b.solver = "another".into();
    assert_eq!(
        a.settings_differing_from(&b),
        vec!["--retests", "--strategy"]
    );
}
use crate::report::markdown_report;
use crate::table::tests::{judged, seq};

fn provenance(retests: u32) -> Provenance {
    Provenance {
        version: "x".into(),
        seed: 1,
        base_seed: 0,
        budget_sim_seconds: 100.0,
        max_len: 4,
        excursion: 6,
        retests,
        min_reproduction: 0.8,
        epsilon_cm: 2.0,
        moved_threshold_cm: 1.0,
        i2_threshold: 0.5,
        detect: "paper".into(),
        sample_every: 10,
        dt: 0.005,
        server_version: "x".into(),
        solver: "s".into(),
        arm: "a".into(),
        materials: "m".into(),
        servers: vec![],
        prior: None,
        strategy: Default::default(),
        parameters: "discrete".into(),
        parameter_ranges: None,
    }
}

#[test]
fn the_json_form_round_trips() {
    let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
    t.record(&seq("b6 b3(0) b0(-20)"), &judged(&[0.017, 0.0171]), 1.5);
    t.entries[0].reproduction = Some((3, 5));
    t.record(&seq("b7 b3(0) b0(+20)"), &judged(&[0.015, 0.015]), 2.5);
    t.entries[1].reproduction = Some((5, 5));
    let counts = Counts {
        used: 12.0,
        behaviors: 40,
        tests: 3,
        restarts: 1,
        h0_failures: 2,
        sessions_lost: 1,
        first_binding: Some(17),
        spending: Spending::default(),
        walk: Default::default(),
        aim: Default::default(),
    };
    let p = provenance(5);
    let j = TableJson::new("beam", &t, &counts, &RetestReport::default(), true, p);
    assert_eq!(j.entries.len(), 1);
    assert_eq!(j.candidates.len(), 1);
    assert_eq!(j.candidates[0].i2["wrist"], Some(0.342));
    let text = serde_json::to_string(&j).unwrap();
    let back: TableJson = serde_json::from_str(&text).unwrap();
    assert_eq!(back, j);
    let (t2, c2) = back.table().unwrap();
    // Sequences, rates and counts come back exactly; the invariants as
    // the file rounds them.
    for (a, b) in t2.entries.iter().zip(&t.entries) {
        assert_eq!(a.sequence, b.sequence);
        assert_eq!(a.reproduction, b.reproduction);
        assert_eq!(a.frame_moved, b.frame_moved);
    }
    assert_eq!(t2.entries.len(), 2);
    assert_eq!(c2, counts);
    let csv = j.csv();
    assert!(
        csv.contains(
            "beam,candidate,\"open-gripper touch-object(0) rotate-arm(-20)\",1.7,0.34,true,1.71,0.342,true,0.6,5,1,1.5"
        ),
        "{csv}"
    );
    assert!(csv.contains("beam,entry,\"close-gripper"), "{csv}");
    assert!(markdown_report(&[j]).contains("| beam | 1 | 1 |"));
}

#[test]
fn a_strategys_state_is_kept_under_its_name_and_resumes() {
    use crate::strategy::Strategy;
    let t = Table::new(vec!["arm".into(), "wrist".into()]);
    for (name, key) in [
        ("random", None),
        ("prerequisite", Some("prerequisite")),
        ("progress", Some("progress")),
    ] {
        let strategy: Strategy = name.parse().unwrap();
        let mut walk = strategy.start(None).unwrap();
        // Some state of its own: an excursion's opening and an observed action.
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        walk.opening(&t, &mut rng);
        let context = crate::strategy::Context::START;
        let a = walk.action(context, &mut rng);
        walk.observe(context, a, &judged(&[0.01, 0.01]));
        let counts = Counts {
            walk,
            ..Counts::default()
        };
        let mut p = provenance(5);
        p.strategy = strategy;
        let j = TableJson::new("stick", &t, &counts, &RetestReport::default(), false, p);
        // The state as the strategy's own type writes it, in its fields'
        // order, as the files have it.
        let text = serde_json::to_string(&j).unwrap();
        match key {
            Some("prerequisite") => assert!(
                text.contains(r#""prerequisite":{"excursions":1,"with_evidence":0,"biased":0,"#),
                "{text}"
            ),
            Some(_) => assert!(
                text.contains(
                    r#""progress":{"regions":[{"context":"open, not touching","action":"#
                ),
                "{text}"
            ),
            None => {}
        }
        let value = serde_json::to_value(&j).unwrap();
        // The file's keys are the strategy's name, as before the trait.
        assert_eq!(value["provenance"]["strategy"], name);
        for k in ["prerequisite", "progress"] {
            assert_eq!(value.get(k).is_some(), key == Some(k), "{name}: {k}");
        }
        let back: TableJson = serde_json::from_value(value).unwrap();
        let (_, c) = back.table().unwrap();
        assert_eq!(c.walk, counts.walk, "{name}");
    }
    // A model of another size is refused, naming it.
    let mut p = provenance(5);
    p.strategy = "progress".parse().unwrap();
    let mut j = TableJson::new(
        "stick",
        &t,
        &Counts::default(),
        &RetestReport::default(),
        false,
        p,
    );
    j.strategy_state
        .insert("progress".into(), serde_json::json!({"regions": [], "random_choices": 0, "untried_choices": 0, "progress_choices": 0}));
    let e = j.table().unwrap_err();
    assert!(e.contains("0 regions, not 52"), "{e}");
}

#[test]
fn repeated_runs_count_each_sequence_once_per_run() {
    let p = provenance(5);
    let counts = Counts::default();
    let run = |seqs: &[&str], rate: u32| {
        let mut t = Table::new(vec!["arm".into(), "wrist".into()]);
        for s in seqs {
            t.record(&seq(s), &judged(&[0.01, 0.01]), 0.0);
            t.entries.last_mut().unwrap().reproduction = Some((rate, 2));
        }
        TableJson::new(
            "stick",
            &t,
            &counts,
            &RetestReport::default(),
            true,
            p.clone(),
        )
    };
    // The third run's candidate did not reproduce: it is in no table.
    let summary = RepeatSummary::new(&[
        run(&["b3(0) b7 b4(+20)", "b0(+20)"], 2),
        run(&["b3(0) b7 b4(+20)"], 2),
        run(&["b6"], 1),
    ]);
    assert_eq!(summary.runs, 3);
    let first = &summary.sequences[0];
    assert_eq!(
        first.sequence,
        "touch-object(0) close-gripper lift-arm(+20)"
    );
    assert_eq!(first.runs, 2);
    assert_eq!(first.mean_reproduction_rate, Some(1.0));
    assert_eq!(summary.sequences.len(), 2);
    assert!(summary.render().contains("2/3  touch-object(0)"));
    assert!(summary.markdown().contains("| 2/3 | 100% |"));
}
