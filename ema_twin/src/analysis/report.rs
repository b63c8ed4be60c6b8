//! `ema_twin report`: regenerates `docs/report.md` and its figures under
//! `docs/report/` by running the other subcommands as subprocesses of this
//! same binary (`--json` and `--plot`), then writing markdown with every
//! figure beside the command that made it.
//!
//! A command that fails (e.g. `identify` not implemented yet) does not stop
//! the report: its section says so, with the command and its error, the
//! rest is written, and the command then exits with status 2 naming the
//! incomplete sections (so CI notices a missing section).
//!
//! Every section reads its runs into the result structs the commands
//! serialise ([`CommandRun::typed`]) and formats their fields: a field renamed,
//! missing or of another type makes that part of the section MISSING,
//! naming the field, instead of a quiet "—".

mod sections;

use crate::cli::Common;
use crate::offline::OfflineError;
use crate::progress::Progress;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Options of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// A smaller campaign and coarser grids (minutes → seconds).
    #[arg(long)]
    pub quick: bool,
    /// Documentation directory: writes `DIR/report.md` and `DIR/report/*.png`.
    #[arg(long, value_name = "DIR", default_value = "docs")]
    pub out: PathBuf,
    /// Transients of the Monte Carlo section (default 1000, 200 with --quick).
    #[arg(long, value_name = "N")]
    pub mc_n: Option<u64>,
}

/// Why a subcommand run gave the report nothing to render.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The process could not be started.
    #[error("cannot start: {0}")]
    Start(std::io::Error),
    /// It exited with an error (the last lines of its stderr).
    #[error("exit status {code}: {stderr_tail}")]
    Exit {
        /// Exit status (-1: killed by a signal).
        code: i32,
        /// Its last non-empty stderr lines, joined with " / ".
        stderr_tail: String,
    },
    /// Its stdout is not JSON.
    #[error("stdout is not JSON: {0}")]
    NotJson(serde_json::Error),
    /// Its JSON is not the result struct the section renders (a field
    /// renamed, missing or of another type).
    #[error("its JSON is not a {type_name}: {source}")]
    Shape {
        /// The result struct.
        type_name: &'static str,
        /// The field concerned.
        source: serde_json::Error,
    },
}

/// The outcome of one subprocess.
pub struct CommandRun {
    /// The command line as shown in the report.
    pub shown: String,
    /// Parsed stdout JSON, or why there is none.
    pub out: Result<Value, RunError>,
    /// Its stdout as printed.
    pub stdout: String,
    /// Its stderr (benchmark lines, warnings).
    pub stderr: String,
    /// Wall time [s].
    pub wall: f64,
}

impl CommandRun {
    /// The run's JSON read into its result struct `T`: a field renamed,
    /// missing or of another type makes the run a failure whose error names
    /// it (the report then says MISSING), never a quiet "—".
    pub fn typed<T: serde::de::DeserializeOwned>(&mut self) -> Option<T> {
        let v = self.out.as_ref().ok()?;
        match T::deserialize(v) {
            Ok(t) => Some(t),
            Err(source) => {
                self.out = Err(RunError::Shape {
                    type_name: std::any::type_name::<T>(),
                    source,
                });
                None
            }
        }
    }
}

/// Names joined with ", ", `none` when there are none.
pub fn names(list: &[&str]) -> String {
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
}

/// Runs subcommands of this binary and collects the report.
pub struct Ctx {
    exe: PathBuf,
    common: Vec<String>,
    /// `DIR/report` (figures).
    pub fig_dir: PathBuf,
    /// Markdown being written.
    pub md: String,
    /// Sections that failed.
    pub failed: Vec<String>,
    /// Quick mode.
    pub quick: bool,
    /// Monte Carlo size.
    pub mc_n: u64,
    /// Figures a later section (the footer) quotes.
    pub facts: sections::prose::Facts,
    progress: Progress,
    done: usize,
    total: usize,
}

impl Ctx {
    /// Path of a figure file and its markdown link target.
    pub fn fig(&self, name: &str) -> (String, String) {
        (
            self.fig_dir.join(name).display().to_string(),
            format!("report/{name}"),
        )
    }

    /// Runs `ema_twin ARGS... --json` (plus the common options), parsing
    /// stdout as JSON.
    pub fn run(&mut self, args: &[&str]) -> CommandRun {
        let mut argv: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        argv.push("--json".into());
        argv.extend(self.common.iter().cloned());
        let shown = format!(
            "ema_twin {}",
            args.iter()
                .map(|a| a.replace(&format!("{}/", self.fig_dir.display()), "docs/report/"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        let t0 = Instant::now();
        let out = Command::new(&self.exe).args(&argv).output();
        let wall = t0.elapsed().as_secs_f64();
        self.done += 1;
        self.progress
            .set(self.done as f64 / self.total.max(1) as f64);
        match out {
            Err(e) => CommandRun {
                shown,
                out: Err(RunError::Start(e)),
                stdout: String::new(),
                stderr: String::new(),
                wall,
            },
            Ok(o) => {
                let stderr = String::from_utf8_lossy(&o.stderr).trim().to_string();
                let stdout = String::from_utf8_lossy(&o.stdout).to_string();
                let out = if !o.status.success() {
                    Err(RunError::Exit {
                        code: o.status.code().unwrap_or(-1),
                        stderr_tail: last_lines(&stderr),
                    })
                } else {
                    serde_json::from_str::<Value>(stdout.trim()).map_err(RunError::NotJson)
                };
                CommandRun {
                    shown,
                    out,
                    stdout,
                    stderr,
                    wall,
                }
            }
        }
    }

    /// [`Ctx::run`] of `args`, its command line shown, its JSON read into
    /// the result struct `T` ([`CommandRun::typed`]); a failure is recorded
    /// in `section` ([`Ctx::fail`], MISSING) and gives `None`. The run comes
    /// back with `T` for its wall time and stderr.
    pub fn run_typed<T: serde::de::DeserializeOwned>(
        &mut self,
        section: &str,
        args: &[&str],
    ) -> Option<(T, CommandRun)> {
        let mut r = self.run(args);
        sections::cmd_block(self, &r);
        match r.typed::<T>() {
            Some(t) => Some((t, r)),
            None => {
                self.fail(section, &r);
                None
            }
        }
    }

    /// Appends markdown.
    pub fn push(&mut self, s: &str) {
        self.md.push_str(s);
    }

    /// Records a failed command in its section, visibly.
    pub fn fail(&mut self, section: &str, r: &CommandRun) {
        let e = r
            .out
            .as_ref()
            .err()
            .map(ToString::to_string)
            .unwrap_or_default();
        let _ = write!(
            self.md,
            "\n> **MISSING — this part of the section could not be generated.** `{}` failed: {}\n\n",
            r.shown,
            e.replace('\n', " ")
        );
        if !self.failed.iter().any(|s| s == section) {
            self.failed.push(section.to_string());
        }
    }
}

fn last_lines(s: &str) -> String {
    let lines: Vec<&str> = s.lines().filter(|l| !l.trim().is_empty()).collect();
    lines[lines.len().saturating_sub(3)..].join(" / ")
}

/// Runs `report`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    if a.common.json {
        return Err(OfflineError::Option {
            option: "--json",
            reason: "report writes markdown; it has no JSON output".into(),
        });
    }
    if a.mc_n == Some(0) {
        return Err(OfflineError::Option {
            option: "--mc-n",
            reason: "must be >= 1".into(),
        });
    }
    // The common options are checked once here (a bad -p fails before
    // anything is written) and then passed to every subcommand.
    crate::offline::load_config(&a.common)?;
    let exe = std::env::current_exe().map_err(|e| OfflineError::Option {
        option: "report",
        reason: format!("cannot locate this executable: {e}"),
    })?;
    let fig_dir = a.out.join("report");
    std::fs::create_dir_all(&fig_dir).map_err(|e| OfflineError::Write {
        path: fig_dir.display().to_string(),
        source: e,
    })?;
    let common = a.common.forwarded_args();
    let t0 = Instant::now();
    let mut ctx = Ctx {
        exe,
        common,
        fig_dir,
        md: String::new(),
        failed: Vec::new(),
        quick: a.quick,
        mc_n: a.mc_n.unwrap_or(if a.quick { 200 } else { 1000 }),
        facts: Default::default(),
        progress: Progress::new("report"),
        done: 0,
        total: sections::COMMANDS,
    };
    sections::header(&mut ctx, a);
    sections::model_core(&mut ctx);
    sections::identify(&mut ctx);
    sections::compliance(&mut ctx);
    sections::sweeps(&mut ctx);
    sections::montecarlo(&mut ctx);
    sections::tradeoff(&mut ctx);
    let wall = t0.elapsed().as_secs_f64();
    sections::footer(&mut ctx, wall);
    let md_path = a.out.join("report.md");
    write_file(&md_path, &ctx.md)?;
    let failed = std::mem::take(&mut ctx.failed);
    drop(ctx);
    eprintln!("report: wrote {} in {:.1} s", md_path.display(), wall);
    if failed.is_empty() {
        Ok(())
    } else {
        Err(OfflineError::Option {
            option: "report",
            reason: format!(
                "incomplete: {} (their sections in {} say MISSING)",
                failed.join(", "),
                md_path.display()
            ),
        })
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), OfflineError> {
    std::fs::write(path, text).map_err(|e| OfflineError::Write {
        path: path.display().to_string(),
        source: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_analysis::stability::{analyse, StabilityReport};
    use ema_model::ModelParams;

    fn run_of(v: Value) -> CommandRun {
        CommandRun {
            shown: "ema_twin stability".into(),
            out: Ok(v),
            stdout: String::new(),
            stderr: String::new(),
            wall: 0.0,
        }
    }

    fn ctx() -> Ctx {
        Ctx {
            exe: PathBuf::new(),
            common: Vec::new(),
            fig_dir: PathBuf::new(),
            md: String::new(),
            failed: Vec::new(),
            quick: true,
            mc_n: 1,
            facts: Default::default(),
            progress: Progress::new("report"),
            done: 0,
            total: 1,
        }
    }

    /// The section's MISSING note for a run whose JSON lost `field` of
    /// `ses` (removed, or renamed to `renamed`).
    fn missing_note(js: &Value, field: &str, renamed: Option<&str>) -> String {
        let mut v = js.clone();
        let ses = v["ses"].as_object_mut().expect("ses is an object");
        let x = ses.remove(field).expect("the field is there");
        if let Some(n) = renamed {
            ses.insert(n.into(), x);
        }
        let mut r = run_of(v);
        assert!(r.typed::<StabilityReport>().is_none());
        let mut c = ctx();
        c.fail("compliance", &r);
        assert_eq!(c.failed, ["compliance"]);
        c.md
    }

    #[test]
    fn a_renamed_or_missing_field_fails_the_run_naming_it() {
        let r = analyse(&ModelParams::default()).unwrap();
        let js = serde_json::to_value(&r).unwrap();
        assert_eq!(run_of(js.clone()).typed::<StabilityReport>(), Some(r));
        let md = missing_note(&js, "centre_hz", Some("center_hz"));
        assert!(
            md.contains("**MISSING")
                && md.contains("`ema_twin stability` failed")
                && md.contains("StabilityReport")
                && md.contains("unknown field `center_hz`"),
            "{md}"
        );
        let md = missing_note(&js, "centre_hz", None);
        assert!(
            md.contains("**MISSING") && md.contains("missing field `centre_hz`"),
            "{md}"
        );
    }
}
