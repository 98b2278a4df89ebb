//! The objects file (docs/server.md): user-defined objects beside the seven, in
//! TOML, one `[[object]]` table per object, its boxes in centimetres in the
//! object frame (`u` along the main axis, `v` across it, `w` up).
//!
//! ```toml
//! [[object]]
//! name = "t-bar"
//! color = [0.9, 0.5, 0.1]
//! material = "wood"   # optional: a row of the materials table (the default)
//! friction = 0.375    # optional: its own coefficient (default: its material's)
//! [[object.box]]
//! size = [30, 2.5, 2.5]
//! at = [0, 0]
//! [[object.box]]
//! size = [2.5, 12.5, 2.5]
//! at = [13.75, 0]
//! ```
//!
//! [`parse_objects`] checks a file's text; [`load_objects_files`] reads
//! files, checks them and that each object comes to rest where the world
//! places objects, and gives the catalogue a server offers.

use std::path::Path;

use crate::catalogue::{Catalogue, ObjectBox, ObjectKind, WOOD_DENSITY};
use crate::materials::Material;
use crate::world::{Placement, World, WorldConfig};

/// The most boxes an object may have: 8 corners each fill the observation's
/// 24 corner slots.
pub const MAX_BOXES: usize = 3;
/// The longest name (characters).
pub const MAX_NAME_LEN: usize = 32;
/// The largest box side (cm): the table is 100 cm deep, and objects are
/// placed 27–35 cm from the waist axis within a reachable zone of 15–47 cm;
/// anything this long cannot rest where objects are placed.
pub const MAX_SIDE_CM: f64 = 100.0;
/// The smallest box side (cm).
pub const MIN_SIDE_CM: f64 = 0.1;
/// Boxes closer than this (cm) count as touching.
const TOUCH_TOLERANCE_CM: f64 = 1e-6;
/// How far (m) a placed object may move as it settles and still count as
/// resting where it was put.
pub const REST_TOLERANCE: f32 = 0.03;

/// What is wrong with an objects file: which file, which object (its name,
/// or its position in the file when it has none), which field, and what is
/// valid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("objects file {file}: {}{field}: {message}", object.as_ref().map(|o| format!("object {o}: ")).unwrap_or_default())]
pub struct ObjectsFileError {
    /// The file, as given.
    pub file: String,
    /// The object: `"t-bar"` or `#2` (1-based) when it has no valid name.
    pub object: Option<String>,
    /// The field (`name`, `color`, `box[2].size`, ...), or `file` for the
    /// file as a whole.
    pub field: String,
    /// What is wrong and what is valid.
    pub message: String,
}

/// The fields of an object, for the message on an unknown one.
const OBJECT_FIELDS: &str = "name, color, density, material, friction, box";
/// The materials' names, for a message.
fn material_names() -> String {
    Material::ALL
        .map(|m| format!("\"{}\"", m.name()))
        .join(", ")
}

/// The fields of a box.
const BOX_FIELDS: &str = "size, at";

/// Names of user boxes, in file order (the catalogue's boxes have names; a
/// user's box is its position).
pub const BOX_NAMES: [&str; MAX_BOXES] = ["box 1", "box 2", "box 3"];

/// The objects defined in `text` (the contents of `file`), checked against
/// one another and against `taken` (the names already in the catalogue: the
/// seven and the objects of files read before). Does not run the physics;
/// [`check_rests`] does.
pub fn parse_objects(
    text: &str,
    file: &str,
    taken: &[ObjectKind],
) -> Result<Vec<ObjectKind>, ObjectsFileError> {
    let fail = |object: Option<String>, field: &str, message: String| ObjectsFileError {
        file: file.to_owned(),
        object,
        field: field.to_owned(),
        message,
    };
    let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        fail(None, "file", format!("not valid TOML: {}", e.message()))
    })?;
    for key in doc.keys() {
        if key != "object" {
            return Err(fail(
                None,
                &key_label(key),
                "unknown top-level key: the file holds only [[object]] tables".into(),
            ));
        }
    }
    let entries = match doc.get("object") {
        Some(toml::Value::Array(a)) if !a.is_empty() => a.as_slice(),
        Some(toml::Value::Array(_)) => {
            return Err(fail(
                None,
                "object",
                "the file defines no object: add an [[object]] table".into(),
            ));
        }
        Some(_) => {
            return Err(fail(
                None,
                "object",
                "must be an array of tables, written [[object]]".into(),
            ));
        }
        None => {
            return Err(fail(
                None,
                "object",
                "the file defines no object: add an [[object]] table".into(),
            ));
        }
    };
    let mut out: Vec<ObjectKind> = Vec::with_capacity(entries.len());
    for (i, entry) in entries.iter().enumerate() {
        let kind = parse_object(entry, i, taken, &out)
            .map_err(|(object, field, message)| fail(Some(object), &field, message))?;
        out.push(kind);
    }
    Ok(out)
}

type Failure = (String, String, String);

fn parse_object(
    entry: &toml::Value,
    index: usize,
    taken: &[ObjectKind],
    earlier: &[ObjectKind],
) -> Result<ObjectKind, Failure> {
    let mut label = format!("#{}", index + 1);
    let Some(table) = entry.as_table() else {
        return Err((label, "object".into(), "must be a table".into()));
    };
    // The label first, so that every later message names the object.
    let name = match table.get("name") {
        Some(toml::Value::String(s)) => {
            check_name(s).map_err(|m| (label.clone(), "name".into(), m))?;
            label = format!("\"{s}\"");
            s.clone()
        }
        Some(_) => return Err((label, "name".into(), "must be a string".into())),
        None => {
            return Err((
                label,
                "name".into(),
                "missing: every object needs a name".into(),
            ));
        }
    };
    let err = |field: &str, message: String| (label.clone(), field.to_owned(), message);
    for key in table.keys() {
        if !OBJECT_FIELDS.split(", ").any(|f| f == key) {
            return Err(err(
                &key_label(key),
                format!("unknown field; an object has {OBJECT_FIELDS}"),
            ));
        }
    }
    if taken.iter().chain(earlier).any(|o| o.name() == name) {
        return Err(err(
            "name",
            format!("{label} is already an object of this server: names must be unique"),
        ));
    }
    let color = match table.get("color") {
        Some(v) => {
            let c = numbers(v, 3, 3).map_err(|m| err("color", format!("{m}: [r, g, b]")))?;
            if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                return Err(err("color", format!("{c:?} is outside 0..1")));
            }
            [c[0] as f32, c[1] as f32, c[2] as f32]
        }
        None => return Err(err("color", "missing: [r, g, b], each 0..1".into())),
    };
    let positive = |field: &str, default: f32| -> Result<f32, Failure> {
        match table.get(field) {
            None => Ok(default),
            Some(v) => match number(v) {
                // Positive as the physics holds it (f32), not only as written.
                Some(x) if (x as f32) > 0.0 && (x as f32).is_finite() => Ok(x as f32),
                _ => Err(err(field, "must be a positive, finite number".into())),
            },
        }
    };
    let density = positive("density", WOOD_DENSITY)?;
    let material = parse_material(table.get("material"), &err)?;
    let friction = positive("friction", material.own().coefficient)?;
    let boxes = match table.get("box") {
        Some(toml::Value::Array(a)) => a.as_slice(),
        Some(_) => {
            return Err(err(
                "box",
                "must be an array of tables, written [[object.box]]".into(),
            ));
        }
        None => {
            return Err(err(
                "box",
                "missing: one to three [[object.box]] tables".into(),
            ));
        }
    };
    if boxes.is_empty() || boxes.len() > MAX_BOXES {
        return Err(err(
            "box",
            format!(
                "{} boxes: an object has 1 to {MAX_BOXES} (8 corners each, 24 corner slots)",
                boxes.len()
            ),
        ));
    }
    let parsed = boxes
        .iter()
        .enumerate()
        .map(|(j, b)| parse_box(b, j, &err))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(loose) = first_loose_box(&parsed) {
        return Err(err(
            &format!("box[{}]", loose + 1),
            "does not touch or overlap the other boxes: an object is one rigid piece".into(),
        ));
    }
    let boxes: Vec<ObjectBox> = parsed
        .iter()
        .zip(BOX_NAMES)
        .map(|((size, at), name)| ObjectBox {
            name,
            centre: at.map(|c| (c / 100.0) as f32),
            size: size.map(|s| (s / 100.0) as f32),
        })
        .collect();
    Ok(ObjectKind::intern(
        &name, color, &boxes, density, material, friction,
    ))
}

/// Box `j` (0-based) of an object: its size and centre (cm), checked;
/// `err` names the object in a failure.
fn parse_box(
    b: &toml::Value,
    j: usize,
    err: &dyn Fn(&str, String) -> Failure,
) -> Result<([f64; 3], [f64; 3]), Failure> {
    let field = |f: &str| format!("box[{}]{f}", j + 1);
    let Some(bt) = b.as_table() else {
        return Err(err(&field(""), "must be a table".into()));
    };
    for key in bt.keys() {
        if !BOX_FIELDS.split(", ").any(|f| f == key) {
            return Err(err(
                &field(&format!(".{}", key_label(key))),
                format!("unknown field; a box has {BOX_FIELDS}"),
            ));
        }
    }
    let size = match bt.get("size") {
        Some(v) => numbers(v, 3, 3)
            .map_err(|m| err(&field(".size"), format!("{m}: [along u, v, w] in cm")))?,
        None => {
            return Err(err(
                &field(".size"),
                "missing: [along u, v, w] in cm".into(),
            ));
        }
    };
    if size.iter().any(|s| *s < MIN_SIDE_CM || *s > MAX_SIDE_CM) {
        return Err(err(
            &field(".size"),
            format!("{size:?}: each side must be positive, from {MIN_SIDE_CM} to {MAX_SIDE_CM} cm"),
        ));
    }
    let at = match bt.get("at") {
        Some(v) => numbers(v, 2, 3)
            .map_err(|m| err(&field(".at"), format!("{m}: [u, v] or [u, v, w] in cm")))?,
        None => {
            return Err(err(
                &field(".at"),
                "missing: [u, v] or [u, v, w] in cm".into(),
            ));
        }
    };
    if at.iter().any(|x| x.abs() > MAX_SIDE_CM) {
        return Err(err(
            &field(".at"),
            format!("{at:?}: each coordinate must be within ±{MAX_SIDE_CM} cm"),
        ));
    }
    Ok((
        [size[0], size[1], size[2]],
        [at[0], at[1], at.get(2).copied().unwrap_or(0.0)],
    ))
}

/// An object's `material` (wood when absent).
fn parse_material(
    value: Option<&toml::Value>,
    err: &dyn Fn(&str, String) -> Failure,
) -> Result<Material, Failure> {
    match value {
        None => Ok(Material::Wood),
        Some(toml::Value::String(name)) => Material::from_name(name).ok_or_else(|| {
            err(
                "material",
                format!(
                    "{name:?} is not a material of this server; it has {}",
                    material_names()
                ),
            )
        }),
        Some(_) => Err(err(
            "material",
            format!("must be a material's name: {}", material_names()),
        )),
    }
}

/// A key as a message shows it: plain when it looks like a field name,
/// quoted and cut otherwise.
fn key_label(key: &str) -> String {
    let plain = key.len() <= MAX_NAME_LEN
        && !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if plain {
        key.to_owned()
    } else {
        crate::text::excerpt(key)
    }
}

fn check_name(s: &str) -> Result<(), String> {
    if s.is_empty() || s.chars().count() > MAX_NAME_LEN {
        return Err(format!("must have 1 to {MAX_NAME_LEN} characters"));
    }
    if !s
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    {
        return Err(format!(
            "{} may hold only lower-case letters, digits and '-'",
            crate::text::excerpt(s)
        ));
    }
    if s == "all" {
        return Err("\"all\" means every object on the command line: choose another name".into());
    }
    if s == "random" {
        return Err(
            "\"random\" means an object drawn each episode in the Python env: choose another name"
                .into(),
        );
    }
    Ok(())
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        _ => None,
    }
}

fn numbers(v: &toml::Value, min: usize, max: usize) -> Result<Vec<f64>, String> {
    let want = if min == max {
        format!("{min} finite numbers")
    } else {
        format!("{min} or {max} finite numbers")
    };
    let toml::Value::Array(a) = v else {
        return Err(format!("must be an array of {want}"));
    };
    if a.len() < min || a.len() > max {
        return Err(format!("has {} values, must have {want}", a.len()));
    }
    a.iter()
        .map(number)
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| format!("must hold {want}"))
}

/// The first box that the others do not join to the first one (touching or
/// overlapping, face, edge or corner), if any.
fn first_loose_box(boxes: &[([f64; 3], [f64; 3])]) -> Option<usize> {
    let touch = |a: &([f64; 3], [f64; 3]), b: &([f64; 3], [f64; 3])| {
        (0..3).all(|k| (a.1[k] - b.1[k]).abs() <= (a.0[k] + b.0[k]) / 2.0 + TOUCH_TOLERANCE_CM)
    };
    let mut joined = vec![false; boxes.len()];
    joined[0] = true;
    loop {
        let mut grew = false;
        for i in 0..boxes.len() {
            if !joined[i] && (0..boxes.len()).any(|j| joined[j] && touch(&boxes[i], &boxes[j])) {
                joined[i] = true;
                grew = true;
            }
        }
        if !grew {
            break;
        }
    }
    joined.iter().position(|j| !j)
}

/// Whether `kind` comes to rest where the world places objects: at the
/// centre of the placement band and at its four corners
/// ([`Placement::band_corners`]) it settles without leaving the reachable
/// zone, moving more than [`REST_TOLERANCE`] or touching the arm in its
/// start posture.
pub fn check_rests(kind: ObjectKind) -> Result<(), String> {
    let centre = Placement::polar(0.31, 0.0, 0.0);
    for p in std::iter::once(centre).chain(Placement::band_corners()) {
        let w = World::new(WorldConfig::new(kind).placement(Some(p))).map_err(|e| e.to_string())?;
        let t = w.truth();
        let moved = ((f64::from(t.object_position[0]) - p.x).powi(2)
            + (f64::from(t.object_position[1]) - p.y).powi(2))
        .sqrt();
        let at = format!(
            "placed at ({:.2}, {:.2}) m, yaw {:.0}°",
            p.x,
            p.y,
            p.yaw.to_degrees()
        );
        if w.object_out_of_reach() {
            return Err(format!("{at}, it leaves the reachable zone or the table"));
        }
        if moved > f64::from(REST_TOLERANCE) || w.object_speed() > 0.01 {
            return Err(format!(
                "{at}, it does not come to rest (moved {:.1} cm)",
                moved * 100.0
            ));
        }
        if w.touch().total() > 0.0 || w.object_touches_arm() {
            return Err(format!("{at}, it reaches the arm in its start posture"));
        }
    }
    Ok(())
}

/// The catalogue of a server given `files`: the seven, then each file's
/// objects in order. Every object is checked ([`parse_objects`],
/// [`check_rests`]); the first error stops the load.
pub fn load_objects_files<P: AsRef<Path>>(files: &[P]) -> Result<Catalogue, ObjectsFileError> {
    let mut user: Vec<ObjectKind> = Vec::new();
    for path in files {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ObjectsFileError {
            file: file.clone(),
            object: None,
            field: "file".into(),
            message: format!("cannot be read: {e}"),
        })?;
        let taken: Vec<ObjectKind> = ObjectKind::ALL.iter().chain(&user).copied().collect();
        let objects = parse_objects(&text, &file, &taken)?;
        for kind in &objects {
            check_rests(*kind).map_err(|m| ObjectsFileError {
                file: file.clone(),
                object: Some(format!("\"{}\"", kind.name())),
                field: "box".into(),
                message: format!("the object cannot rest within the placement band: {m}"),
            })?;
        }
        user.extend(objects);
    }
    Ok(Catalogue::with_user(user))
}

#[cfg(test)]
mod tests {
    use super::*;

    const T_BAR: &str = r#"
[[object]]
name = "t-bar"
color = [0.9, 0.5, 0.1]
[[object.box]]
size = [30, 2.5, 2.5]
at = [0, 0]
[[object.box]]
size = [2.5, 12.5, 2.5]
at = [13.75, 0]
"#;

    fn parse(text: &str) -> Result<Vec<ObjectKind>, ObjectsFileError> {
        parse_objects(text, "objects.toml", &ObjectKind::ALL)
    }

    fn error(text: &str) -> ObjectsFileError {
        parse(text).expect_err("the file is refused")
    }

    #[test]
    fn the_specs_example_parses_into_centimetre_boxes() {
        let objects = parse(T_BAR).unwrap();
        assert_eq!(objects.len(), 1);
        let t = objects[0];
        assert_eq!(t.name(), "t-bar");
        assert_eq!(t.corner_count(), 16);
        assert_eq!(t.spec().density, WOOD_DENSITY);
        assert_eq!(t.boxes()[1].centre, [0.1375, 0.0, 0.0]);
        assert_eq!(t.boxes()[1].size, [0.025, 0.125, 0.025]);
        assert_eq!(t.builtin_index(), None);
        // The same definition twice is the same object.
        assert_eq!(parse(T_BAR).unwrap()[0], t);
        assert_ne!(t, ObjectKind::Stick);
    }

    #[test]
    fn each_kind_of_error_names_the_file_the_object_and_the_field() {
        let cases: &[(&str, &str, Option<&str>, &str)] = &[
            (
                &T_BAR.replace("color", "colour"),
                "colour",
                Some("\"t-bar\""),
                "unknown field",
            ),
            (
                &T_BAR.replace("\"t-bar\"", "\"stick\""),
                "name",
                Some("\"stick\""),
                "unique",
            ),
            (
                &T_BAR.replace("\"t-bar\"", "\"all\""),
                "name",
                Some("#1"),
                "all",
            ),
            (
                &T_BAR.replace("\"t-bar\"", "\"T Bar\""),
                "name",
                Some("#1"),
                "lower-case",
            ),
            (
                &T_BAR.replace("[0.9, 0.5, 0.1]", "[0.9, 1.5, 0.1]"),
                "color",
                Some("\"t-bar\""),
                "0..1",
            ),
            (
                &T_BAR.replace("[0.9, 0.5, 0.1]", "[0.9, 0.5]"),
                "color",
                Some("\"t-bar\""),
                "3 finite",
            ),
            (
                &T_BAR.replace("[30, 2.5, 2.5]", "[30, 0, 2.5]"),
                "box[1].size",
                Some("\"t-bar\""),
                "positive",
            ),
            (
                &T_BAR.replace("[30, 2.5, 2.5]", "[30, nan, 2.5]"),
                "box[1].size",
                Some("\"t-bar\""),
                "finite",
            ),
            (
                &T_BAR.replace("[30, 2.5, 2.5]", "[30, inf, 2.5]"),
                "box[1].size",
                Some("\"t-bar\""),
                "finite",
            ),
            (
                &T_BAR.replace("at = [13.75, 0]", "at = [16.5, 0]"),
                "box[2]",
                Some("\"t-bar\""),
                "one rigid piece",
            ),
            (
                &T_BAR.replace("at = [0, 0]", "at = [0, 0]\nmass = 3"),
                "box[1].mass",
                Some("\"t-bar\""),
                "unknown field",
            ),
            (
                &format!("{T_BAR}density = -5\n"),
                "box[2].density",
                Some("\"t-bar\""),
                "unknown field",
            ),
            (
                &T_BAR.replace(
                    "color = [0.9, 0.5, 0.1]",
                    "color = [0.9, 0.5, 0.1]\ndensity = 0",
                ),
                "density",
                Some("\"t-bar\""),
                "positive",
            ),
            (
                &T_BAR.replace(
                    "color = [0.9, 0.5, 0.1]",
                    "color = [0.9, 0.5, 0.1]\nfriction = \"high\"",
                ),
                "friction",
                Some("\"t-bar\""),
                "positive",
            ),
            (
                &T_BAR.replace(
                    "color = [0.9, 0.5, 0.1]",
                    "color = [0.9, 0.5, 0.1]\nmaterial = \"steel\"",
                ),
                "material",
                Some("\"t-bar\""),
                "it has \"wood\"",
            ),
            (
                &T_BAR.replace(
                    "color = [0.9, 0.5, 0.1]",
                    "color = [0.9, 0.5, 0.1]\nmaterial = 3",
                ),
                "material",
                Some("\"t-bar\""),
                "a material's name",
            ),
            (
                "[[object]]\nname = \"x\"\ncolor = [0, 0, 0]\n",
                "box",
                Some("\"x\""),
                "missing",
            ),
            ("size = 3\n", "size", None, "top-level"),
            ("[[object\n", "file", None, "TOML"),
            ("", "object", None, "no object"),
        ];
        for (text, field, object, says) in cases {
            let e = error(text);
            assert_eq!(e.file, "objects.toml", "{e}");
            assert_eq!(&e.field, field, "{e}");
            assert_eq!(e.object.as_deref(), *object, "{e}");
            assert!(e.to_string().contains(says), "{e} should say {says}");
        }
        let four = format!(
            "{T_BAR}{}",
            "[[object.box]]\nsize = [2.5, 2.5, 2.5]\nat = [-13, 0]\n".repeat(2)
        );
        let e = error(&four);
        assert_eq!(e.field, "box");
        assert!(e.to_string().contains("1 to 3"), "{e}");
        for (text, field, says) in [
            ("object = []\n".to_string(), "object", "no object"),
            (T_BAR.replace("\"t-bar\"", "\"random\""), "name", "random"),
            (
                T_BAR.replace("[30, 2.5, 2.5]", "[30, 1e-50, 2.5]"),
                "box[1].size",
                "from 0.1",
            ),
            (
                T_BAR.replace(
                    "color = [0.9, 0.5, 0.1]",
                    "color = [0.9, 0.5, 0.1]\ndensity = 1e-50",
                ),
                "density",
                "positive",
            ),
        ] {
            let e = error(&text);
            assert_eq!(e.field, field, "{e}");
            assert!(e.to_string().contains(says), "{e} should say {says}");
        }
        let twice = format!("{T_BAR}{T_BAR}");
        let e = error(&twice);
        assert_eq!(
            (e.field.as_str(), e.object.as_deref()),
            ("name", Some("\"t-bar\""))
        );
    }

    #[test]
    fn boxes_joined_at_an_edge_or_through_a_third_make_one_piece() {
        let b = |size: [f64; 3], at: [f64; 3]| (size, at);
        // Touching end to end.
        assert_eq!(
            first_loose_box(&[b([2.0; 3], [0.0; 3]), b([2.0; 3], [2.0, 0.0, 0.0])]),
            None
        );
        // Joined only through the middle one.
        let chain = [
            b([2.0; 3], [0.0; 3]),
            b([2.0; 3], [4.0, 0.0, 0.0]),
            b([2.0; 3], [2.0, 0.0, 0.0]),
        ];
        assert_eq!(first_loose_box(&chain), None);
        // A gap of 1 mm.
        assert_eq!(
            first_loose_box(&[b([2.0; 3], [0.0; 3]), b([2.0; 3], [2.1, 0.0, 0.0])]),
            Some(1)
        );
    }
}
