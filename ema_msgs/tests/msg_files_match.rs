//! One source of truth: the `.msg` / `.srv` files define the types; the Rust
//! structs must match them field for field (name, type, array-ness, order)
//! and constant for constant, and serde must write the fields in that order.
//!
//! `ema_msgs`' own files are read from `msg/` and `srv/` on disk; the
//! standard types are checked against the registry's Jazzy texts.

use std::collections::BTreeSet;
use std::fmt;
use std::path::Path;

use ema_msgs::descriptor::{Field, FieldType, RosType};
use ema_msgs::registry::{self, parse};
use ema_msgs::{msg, srv, std_types as st};
use serde::de::{MapAccess, Visitor};
use serde::Serialize;

/// A type's descriptor, package and serde field order, erased for a table.
struct Checked {
    type_name: &'static str,
    fields: &'static [Field],
    constants: &'static [ema_msgs::descriptor::Constant],
    serde_order: Vec<String>,
}

/// Top-level keys of a JSON object in the order they appear.
fn key_order(json: &str) -> Vec<String> {
    struct Keys;
    impl<'de> Visitor<'de> for Keys {
        type Value = Vec<String>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a JSON object")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Vec<String>, A::Error> {
            let mut keys = Vec::new();
            while let Some((key, _)) = map.next_entry::<String, serde::de::IgnoredAny>()? {
                keys.push(key);
            }
            Ok(keys)
        }
    }
    let mut de = serde_json::Deserializer::from_str(json);
    serde::Deserializer::deserialize_map(&mut de, Keys).expect("serde_json output is an object")
}

fn checked<T: RosType + Serialize + Default>() -> Checked {
    let json = serde_json::to_string(&T::default()).expect("serialises");
    Checked {
        type_name: T::TYPE_NAME,
        fields: T::FIELDS,
        constants: T::CONSTANTS,
        serde_order: key_order(&json),
    }
}

fn all_types() -> Vec<Checked> {
    vec![
        checked::<msg::MotorCurrents>(),
        checked::<msg::MonitorState>(),
        checked::<msg::MonitorFlags>(),
        checked::<srv::InjectFaultRequest>(),
        checked::<srv::InjectFaultResponse>(),
        checked::<st::Time>(),
        checked::<st::Header>(),
        checked::<st::Float64>(),
        checked::<st::JointState>(),
        checked::<st::Temperature>(),
        checked::<st::KeyValue>(),
        checked::<st::DiagnosticStatus>(),
        checked::<st::DiagnosticArray>(),
        checked::<st::Clock>(),
        checked::<st::TriggerRequest>(),
        checked::<st::TriggerResponse>(),
    ]
}

/// The text a type is defined by: the file on disk for ema_msgs, the
/// registry otherwise; for a service part, the right half of the `.srv`.
fn definition_text(type_name: &str) -> String {
    let (package, rest) = type_name.split_once('/').unwrap();
    let (kind, base) = rest.split_once('/').unwrap();
    let (file_base, half) = match base.rsplit_once('_') {
        Some((service, part)) if kind == "srv" => (service, Some(part)),
        _ => (base, None),
    };
    let text = if package == "ema_msgs" {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(kind)
            .join(format!("{file_base}.{kind}"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    } else {
        registry::definition(&format!("{package}/{kind}/{file_base}"))
            .unwrap_or_else(|| panic!("registry lacks {type_name}"))
            .to_owned()
    };
    match half {
        None => text,
        Some(part) => {
            let (request, response) = parse::split_srv(&text).expect("valid .srv");
            match part {
                "Request" => request.to_owned(),
                "Response" => response.to_owned(),
                other => panic!("unexpected service part {other}"),
            }
        }
    }
}

fn compare(t: &Checked) -> Vec<String> {
    let mut problems = Vec::new();
    let package = t.type_name.split('/').next().unwrap();
    let text = definition_text(t.type_name);
    let spec = match parse::parse_msg(package, &text) {
        Ok(spec) => spec,
        Err(e) => return vec![format!("{}: {e}", t.type_name)],
    };
    let mut fields = spec.fields.clone();
    if fields.is_empty() {
        fields.push(parse::placeholder_field());
    }
    let file: Vec<(String, String)> = fields
        .iter()
        .map(|f| (f.name.clone(), f.ty.to_string()))
        .collect();
    let rust: Vec<(String, String)> = t
        .fields
        .iter()
        .map(|f| (f.name.to_owned(), f.ty.to_string()))
        .collect();
    if file != rust {
        problems.push(format!(
            "{}: fields differ\n  .msg: {file:?}\n  Rust: {rust:?}",
            t.type_name
        ));
    }
    let names: Vec<&str> = t.fields.iter().map(|f| f.name).collect();
    if t.serde_order != names {
        problems.push(format!(
            "{}: serde writes {:?}, descriptor says {names:?}",
            t.type_name, t.serde_order
        ));
    }
    let file_consts: Vec<(String, String, String)> = spec
        .constants
        .iter()
        .map(|c| (c.name.clone(), c.ty.clone(), c.value.clone()))
        .collect();
    let rust_consts: Vec<(String, String, String)> = t
        .constants
        .iter()
        .map(|c| (c.name.to_owned(), c.ty.to_string(), c.value.to_owned()))
        .collect();
    if file_consts != rust_consts {
        problems.push(format!(
            "{}: constants differ\n  .msg: {file_consts:?}\n  Rust: {rust_consts:?}",
            t.type_name
        ));
    }
    problems
}

#[test]
fn rust_types_match_their_definitions() {
    let problems: Vec<String> = all_types().iter().flat_map(compare).collect();
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

#[test]
fn every_ema_msgs_file_has_a_rust_type_and_is_built() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let rust: BTreeSet<String> = all_types()
        .iter()
        .filter(|t| t.type_name.starts_with("ema_msgs/"))
        .map(|t| {
            let name = t.type_name.trim_end_matches("_Request");
            name.trim_end_matches("_Response").to_owned()
        })
        .collect();
    let cmake = std::fs::read_to_string(root.join("CMakeLists.txt")).unwrap();
    let mut on_disk = BTreeSet::new();
    for kind in ["msg", "srv"] {
        for entry in std::fs::read_dir(root.join(kind)).unwrap() {
            let path = entry.unwrap().path();
            let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
            on_disk.insert(format!("ema_msgs/{kind}/{stem}"));
            let listed = format!("\"{kind}/{stem}.{kind}\"");
            assert!(
                cmake.contains(&listed),
                "CMakeLists.txt does not list {listed}"
            );
            let type_name = format!("ema_msgs/{kind}/{stem}");
            assert!(
                registry::definition(&type_name).is_some(),
                "registry lacks {type_name}"
            );
        }
    }
    assert_eq!(rust, on_disk);
}

#[test]
fn descriptor_is_what_the_check_compares() {
    // Guards the check itself: a wrong type must show up as a difference.
    let fake = Checked {
        type_name: "std_msgs/msg/Float64",
        fields: &[Field {
            name: "data",
            ty: FieldType::Primitive("float32"),
        }],
        constants: &[],
        serde_order: vec!["data".into()],
    };
    assert_eq!(compare(&fake).len(), 1);
}
