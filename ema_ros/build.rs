//! Refuses to build against unpatched DDS crates.
//!
//! The project carries fixes to `rustdds` and `ros2-client` as patch files
//! (`patches/<crate>-<version>/*.patch`). `scripts/patch_crates.sh` (run by
//! `scripts/setup.sh`) applies them to the registry crates and writes
//! `.cargo/config.toml`, which points cargo at the patched copies and sets
//! `EMA_PATCHED_DIR`. This script checks that every patch file of the
//! repository is applied there, byte for byte, so a plain `cargo build` on a
//! fresh clone, or after a patch changed, stops with the command to run
//! instead of silently building the defects back in.

use std::fs;
use std::path::{Path, PathBuf};

fn patch_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .map(|it| {
            it.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "patch"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn check() -> Result<(), String> {
    let root =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").map_err(|e| e.to_string())?).join("..");
    let patches = root.join("patches");
    println!("cargo:rerun-if-changed={}", patches.display());
    println!("cargo:rerun-if-env-changed=EMA_PATCHED_DIR");
    let mut crates: Vec<PathBuf> = fs::read_dir(&patches)
        .map(|it| {
            it.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default();
    crates.sort();
    if crates.is_empty() {
        return Ok(());
    }
    let Ok(out) = std::env::var("EMA_PATCHED_DIR") else {
        return Err("the project's patches to its DDS crates are not applied \
                    (no .cargo/config.toml from scripts/patch_crates.sh)"
            .into());
    };
    for dir in crates {
        let name = dir
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let applied = Path::new(&out).join(&name).join(".ema-applied");
        println!("cargo:rerun-if-changed={}", applied.display());
        let want = patch_files(&dir);
        let have = patch_files(&applied);
        let same = want.len() == have.len()
            && want.iter().zip(&have).all(|(a, b)| {
                a.file_name() == b.file_name() && fs::read(a).ok() == fs::read(b).ok()
            });
        if !same {
            return Err(format!(
                "{name}: the patched copy in {out} does not hold the repository's \
                 patches/{name}/*.patch (missing or changed since set-up)"
            ));
        }
    }
    Ok(())
}

fn main() {
    if let Err(why) = check() {
        eprintln!("error: {why}.\nRun ./scripts/setup.sh (or scripts/patch_crates.sh) first, then build again.");
        std::process::exit(1);
    }
}
