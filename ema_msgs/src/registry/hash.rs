//! RIHS01 type hashes (REP 2011), computed as Jazzy's
//! `rosidl_generator_type_description` computes them.
//!
//! 1. Every type gets an *individual type description*: its name
//!    (`pkg/msg/Type`) and its fields, each with `type_id` (the
//!    `type_description_interfaces/FieldType` constant: base id, plus 48 for
//!    `T[N]`, 96 for `T[<=N]`, 144 for `T[]`), `capacity` (array size or
//!    bound, else 0), `string_capacity` (bound of a bounded string, else 0)
//!    and `nested_type_name` (`pkg/msg/Type` or `""`). Constants, comments
//!    and default values do not count. An empty structure has the one field
//!    `uint8 structure_needs_at_least_one_member`.
//! 2. A service `S` is the type with fields `request_message`,
//!    `response_message`, `event_message` (nested `S_Request`, `S_Response`,
//!    `S_Event`); `S_Event` has `service_msgs/msg/ServiceEventInfo info`,
//!    `S_Request[<=1] request`, `S_Response[<=1] response`.
//! 3. The full description is the type's own description plus the
//!    individual descriptions of every type it references, directly or not,
//!    sorted by type name.
//! 4. That is written as JSON with Python's `json.dumps` conventions used by
//!    rosidl: keys in the order above, separators `", "` and `": "`, no
//!    indentation, ASCII only; the hash is `RIHS01_` + hex SHA-256 of it.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use super::parse::{parse_msg, placeholder_field, split_srv, ArrayKind, BaseType, MsgField};
use super::{lookup, split_type_name, Kind, RegistryError};

/// One field of an individual type description.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FieldDescription {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested_type_name: String,
}

/// An individual type description: a name and its fields.
#[derive(Debug, Clone, PartialEq, Eq)]
struct TypeDescription {
    type_name: String,
    fields: Vec<FieldDescription>,
}

fn base_type_id(base: &BaseType) -> Option<u32> {
    Some(match base {
        BaseType::Nested { .. } => 1,
        BaseType::BoundedString { wide: false, .. } => 21,
        BaseType::BoundedString { wide: true, .. } => 22,
        BaseType::Primitive(p) => match p.as_str() {
            "int8" => 2,
            // rosidl maps the `.msg` `char` to IDL `uint8`.
            "uint8" | "char" => 3,
            "int16" => 4,
            "uint16" => 5,
            "int32" => 6,
            "uint32" => 7,
            "int64" => 8,
            "uint64" => 9,
            "float32" => 10,
            "float64" => 11,
            "bool" => 15,
            "byte" => 16,
            "string" => 17,
            "wstring" => 18,
            _ => return None,
        },
    })
}

fn describe_field(type_name: &str, field: &MsgField) -> Result<FieldDescription, RegistryError> {
    let base_id = base_type_id(&field.ty.base).ok_or_else(|| RegistryError::Parse {
        type_name: type_name.to_owned(),
        line: 0,
        message: format!("no type id for field `{}`", field.name),
    })?;
    let (offset, capacity) = match field.ty.array {
        ArrayKind::Single => (0, 0),
        ArrayKind::Fixed(n) => (48, n),
        ArrayKind::Bounded(n) => (96, n),
        ArrayKind::Unbounded => (144, 0),
    };
    let string_capacity = match field.ty.base {
        BaseType::BoundedString { max, .. } => max,
        _ => 0,
    };
    Ok(FieldDescription {
        name: field.name.clone(),
        type_id: base_id + offset,
        capacity,
        string_capacity,
        nested_type_name: field.ty.base.nested_type_name().unwrap_or_default(),
    })
}

fn describe_msg_text(
    type_name: &str,
    package: &str,
    text: &str,
) -> Result<TypeDescription, RegistryError> {
    let spec = parse_msg(package, text).map_err(|e| RegistryError::Parse {
        type_name: type_name.to_owned(),
        line: e.line,
        message: e.message,
    })?;
    let mut fields = spec.fields;
    if fields.is_empty() {
        fields.push(placeholder_field());
    }
    Ok(TypeDescription {
        type_name: type_name.to_owned(),
        fields: fields
            .iter()
            .map(|f| describe_field(type_name, f))
            .collect::<Result<_, _>>()?,
    })
}

fn nested(name: &str, type_id: u32, capacity: u64, nested: String) -> FieldDescription {
    FieldDescription {
        name: name.to_owned(),
        type_id,
        capacity,
        string_capacity: 0,
        nested_type_name: nested,
    }
}

/// The individual description of `type_name`, including the derived
/// `_Request` / `_Response` / `_Event` types of services.
fn individual(type_name: &str) -> Result<TypeDescription, RegistryError> {
    let (package, kind, base) = split_type_name(type_name)?;
    let unknown = || RegistryError::UnknownType(type_name.to_owned());
    let full = |suffix: &str| format!("{package}/srv/{base}{suffix}");
    if kind == Kind::Msg {
        let text = lookup(type_name).ok_or_else(unknown)?;
        return describe_msg_text(&format!("{package}/msg/{base}"), package, text);
    }
    if lookup(type_name).is_some() {
        return Ok(TypeDescription {
            type_name: full(""),
            fields: vec![
                nested("request_message", 1, 0, full("_Request")),
                nested("response_message", 1, 0, full("_Response")),
                nested("event_message", 1, 0, full("_Event")),
            ],
        });
    }
    for suffix in ["_Request", "_Response", "_Event"] {
        let Some(service) = base.strip_suffix(suffix) else {
            continue;
        };
        let service_name = format!("{package}/srv/{service}");
        let Some(text) = lookup(&service_name) else {
            continue;
        };
        let parent = |s: &str| format!("{service_name}{s}");
        let split = split_srv(text).map_err(|e| RegistryError::Parse {
            type_name: service_name.clone(),
            line: e.line,
            message: e.message,
        })?;
        return match suffix {
            "_Request" => describe_msg_text(&full(""), package, split.0),
            "_Response" => describe_msg_text(&full(""), package, split.1),
            _ => Ok(TypeDescription {
                type_name: full(""),
                fields: vec![
                    nested("info", 1, 0, "service_msgs/msg/ServiceEventInfo".into()),
                    nested("request", 97, 1, parent("_Request")),
                    nested("response", 97, 1, parent("_Response")),
                ],
            }),
        };
    }
    Err(unknown())
}

/// The type's description and those of all types it references, sorted.
fn full_description(
    type_name: &str,
) -> Result<(TypeDescription, Vec<TypeDescription>), RegistryError> {
    let top = individual(type_name)?;
    let mut referenced = BTreeMap::new();
    let mut queue: Vec<String> = top
        .fields
        .iter()
        .map(|f| f.nested_type_name.clone())
        .filter(|n| !n.is_empty())
        .collect();
    while let Some(name) = queue.pop() {
        if referenced.contains_key(&name) {
            continue;
        }
        let description = individual(&name).map_err(|e| match e {
            RegistryError::UnknownType(dep) => RegistryError::MissingDependency {
                type_name: type_name.to_owned(),
                dependency: dep,
            },
            other => other,
        })?;
        queue.extend(
            description
                .fields
                .iter()
                .map(|f| f.nested_type_name.clone())
                .filter(|n| !n.is_empty()),
        );
        referenced.insert(name, description);
    }
    Ok((top, referenced.into_values().collect()))
}

/// A JSON string literal as Python's `json.dumps(ensure_ascii=True)` writes it.
fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\u{08}' => out.push_str("\\b"),
            '\u{0c}' => out.push_str("\\f"),
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c),
            c => {
                let mut units = [0u16; 2];
                for unit in c.encode_utf16(&mut units) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
        }
    }
    out.push('"');
}

fn json_type_description(out: &mut String, description: &TypeDescription) {
    out.push_str("{\"type_name\": ");
    json_string(out, &description.type_name);
    out.push_str(", \"fields\": [");
    for (i, field) in description.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_string(out, &field.name);
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \
             \"nested_type_name\": ",
            field.type_id, field.capacity, field.string_capacity
        );
        json_string(out, &field.nested_type_name);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// See [`super::hashable_type_description`].
pub(crate) fn hashable_json(type_name: &str) -> Result<String, RegistryError> {
    let (top, referenced) = full_description(type_name)?;
    let mut out = String::from("{\"type_description\": ");
    json_type_description(&mut out, &top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, description) in referenced.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        json_type_description(&mut out, description);
    }
    out.push_str("]}");
    Ok(out)
}

/// See [`super::type_hash`].
pub(crate) fn type_hash(type_name: &str) -> Result<String, RegistryError> {
    let digest = Sha256::digest(hashable_json(type_name)?.as_bytes());
    let mut out = String::with_capacity(7 + 64);
    out.push_str("RIHS01_");
    for byte in digest {
        let _ = write!(out, "{byte:02x}");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_escapes_like_python() {
        let mut out = String::new();
        json_string(&mut out, "a\"b\\c\u{e9}\u{1F600}");
        assert_eq!(out, r#""a\"b\\c\u00e9\ud83d\ude00""#);
    }

    #[test]
    fn event_type_wraps_request_and_response() {
        let event = individual("std_srvs/srv/Trigger_Event").unwrap();
        let ids: Vec<(u32, u64)> = event
            .fields
            .iter()
            .map(|f| (f.type_id, f.capacity))
            .collect();
        assert_eq!(ids, [(1, 0), (97, 1), (97, 1)]);
        let request = individual("std_srvs/srv/Trigger_Request").unwrap();
        assert_eq!(
            request.fields[0].name,
            "structure_needs_at_least_one_member"
        );
        assert_eq!(request.fields[0].type_id, 3);
    }
}
