//! Prints `{type_name: RIHS01 hash}` as JSON for every type the
//! `ema_msgs::registry` can hash (messages, services and their
//! `_Request` / `_Response` / `_Event` parts). Used by `tests/test_msgs.py`.
//!
//! With `--schemas`, prints `{type_name: ros2msg schema text}` for every
//! registry definition instead.
//!
//! `cargo run --release -p ema_msgs --example type_hashes [-- --schemas]`

use std::process::ExitCode;

use ema_msgs::registry::{self, RegistryError};

/// A JSON string literal.
fn json(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if u32::from(c) < 0x20 => out.push_str(&format!("\\u{:04x}", u32::from(c))),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn entries(schemas: bool) -> Result<Vec<String>, RegistryError> {
    if schemas {
        registry::type_names()
            .map(|name| {
                Ok(format!(
                    "  {}: {}",
                    json(name),
                    json(&registry::ros2msg_schema(name)?)
                ))
            })
            .collect()
    } else {
        registry::hashable_type_names()
            .iter()
            .map(|name| {
                Ok(format!(
                    "  {}: {}",
                    json(name),
                    json(&registry::type_hash(name)?)
                ))
            })
            .collect()
    }
}

fn main() -> ExitCode {
    let schemas = match std::env::args().nth(1).as_deref() {
        None => false,
        Some("--schemas") => true,
        Some(other) => {
            eprintln!("type_hashes: unknown argument `{other}` (only --schemas)");
            return ExitCode::from(2);
        }
    };
    match entries(schemas) {
        Ok(lines) => {
            println!("{{\n{}\n}}", lines.join(",\n"));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("type_hashes: {e}");
            ExitCode::FAILURE
        }
    }
}
