//! Prints `{type_name: RIHS01 hash}` as JSON for every type the
//! `ema_msgs::registry` can hash (messages, services and their
//! `_Request` / `_Response` / `_Event` parts). Used by `tests/test_msgs.py`.
//!
//! `cargo run --release -p ema_msgs --example type_hashes`

use std::process::ExitCode;

use ema_msgs::registry;

fn main() -> ExitCode {
    let mut entries = Vec::new();
    for name in registry::hashable_type_names() {
        match registry::type_hash(&name) {
            Ok(hash) => entries.push(format!("  \"{name}\": \"{hash}\"")),
            Err(e) => {
                eprintln!("type_hashes: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    println!("{{\n{}\n}}", entries.join(",\n"));
    ExitCode::SUCCESS
}
