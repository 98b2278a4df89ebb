//! The objects file's parser on random and mutated files: it never panics,
//! and every error names the file and a field that its message shows.

use affordance_world::{ObjectKind, parse_objects};
use proptest::prelude::*;

const GOOD: &str = r#"[[object]]
name = "t-bar"
color = [0.9, 0.5, 0.1]
density = 500
friction = 1.0
[[object.box]]
size = [30, 2.5, 2.5]
at = [0, 0]
[[object.box]]
size = [2.5, 12.5, 2.5]
at = [13.75, 0, 0]
"#;

fn check(text: &str) -> Result<(), TestCaseError> {
    match parse_objects(text, "fuzz.toml", &ObjectKind::ALL) {
        Ok(objects) => {
            for o in objects {
                prop_assert!((1..=3).contains(&o.boxes().len()));
                prop_assert!(o.corner_count() <= 24);
                prop_assert!(o.name() != "all");
                prop_assert!(o.builtin_index().is_none());
            }
        }
        Err(e) => {
            let message = e.to_string();
            prop_assert!(!e.field.is_empty());
            prop_assert!(message.contains(&e.field), "{message}");
            prop_assert!(message.starts_with("objects file fuzz.toml: "), "{message}");
            if let Some(object) = &e.object {
                prop_assert!(message.contains(object.as_str()), "{message}");
            }
            prop_assert!(message.len() < 600, "{message}");
        }
    }
    Ok(())
}

/// A mutation of [`GOOD`]: a span of it replaced by other text.
fn mutated() -> impl Strategy<Value = String> {
    let pieces = prop::sample::select(vec![
        "",
        "0",
        "-1",
        "1e40",
        "nan",
        "inf",
        "\"x\"",
        "[",
        "]",
        "[1, 2]",
        "[1, 2, 3, 4]",
        "name",
        "colour",
        "box",
        "[[object]]",
        "[[object.box]]",
        "\n",
        "=",
        "all",
        "stick",
        "T-Bar",
        "é",
        "{}",
        "true",
    ]);
    (0..GOOD.len(), 0usize..12, pieces).prop_map(|(at, len, piece)| {
        let at = (0..=at)
            .rev()
            .find(|i| GOOD.is_char_boundary(*i))
            .unwrap_or(0);
        let end = (at + len).min(GOOD.len());
        let end = (end..=GOOD.len())
            .find(|i| GOOD.is_char_boundary(*i))
            .unwrap_or(GOOD.len());
        format!("{}{piece}{}", &GOOD[..at], &GOOD[end..])
    })
}

/// A file of one to three objects with random numbers in and out of range.
fn structured() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        -5.0f64..120.0,
        Just(0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e300)
    ];
    let boxes = prop::collection::vec(
        (
            prop::collection::vec(number.clone(), 1..=4),
            prop::collection::vec(number.clone(), 1..=4),
        ),
        0..=4,
    );
    let object = (
        "[a-z0-9-]{0,6}|all|stick",
        prop::collection::vec(-0.5f64..1.5, 2..=4),
        boxes,
    );
    prop::collection::vec(object, 1..=3).prop_map(|objects| {
        let list = |v: &[f64]| {
            let items: Vec<String> = v
                .iter()
                .map(|x| format!("{x:?}").replace("NaN", "nan"))
                .collect();
            format!("[{}]", items.join(", "))
        };
        let mut text = String::new();
        for (name, color, boxes) in objects {
            text.push_str(&format!(
                "[[object]]\nname = \"{name}\"\ncolor = {}\n",
                list(&color)
            ));
            for (size, at) in boxes {
                text.push_str(&format!(
                    "[[object.box]]\nsize = {}\nat = {}\n",
                    list(&size),
                    list(&at)
                ));
            }
        }
        text
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn mutated_files_never_panic_and_every_error_names_its_field(text in mutated()) {
        check(&text)?;
    }

    #[test]
    fn random_objects_never_panic_and_every_error_names_its_field(text in structured()) {
        check(&text)?;
    }

    #[test]
    fn random_bytes_never_panic_the_parser(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        check(&String::from_utf8_lossy(&bytes))?;
    }
}
