//! The node's log: rcl-style lines on stderr (`[WARN] [<wall time s>] [ema_twin]: text`)
//! and, once the node exists, the same record on `/rosout`. The level comes
//! from `--log-level LEVEL` (or `--log-level <node name>:=LEVEL`).
//!
//! Shared by the nodes of the suite (`ema_twin run`, `ema_monitor`). In the
//! twin only the main (async) thread logs, never the model thread.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::ros_args::{LogLevel as ArgLevel, RosArgs};
use ros2_client::builtin_interfaces::Time as RosoutTime;
use ros2_client::log::LogLevel as RosoutLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};

/// Severity of a log record, ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Debug.
    Debug,
    /// Info.
    Info,
    /// Warn.
    Warn,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl Level {
    fn tag(self) -> &'static str {
        match self {
            Level::Debug => "DEBUG",
            Level::Info => "INFO",
            Level::Warn => "WARN",
            Level::Error => "ERROR",
            Level::Fatal => "FATAL",
        }
    }

    fn rosout(self) -> RosoutLevel {
        match self {
            Level::Debug => RosoutLevel::Debug,
            Level::Info => RosoutLevel::Info,
            Level::Warn => RosoutLevel::Warn,
            Level::Error => RosoutLevel::Error,
            Level::Fatal => RosoutLevel::Fatal,
        }
    }

    /// The threshold `--log-level` asks for this node (default Info): a
    /// rule for the logger `node_name` wins over the default level.
    pub fn from_args(args: &RosArgs, node_name: &str) -> Level {
        let rule = args
            .log_levels
            .iter()
            .rev()
            .find(|r| r.logger.as_deref() == Some(node_name))
            .map(|r| r.level)
            .or_else(|| args.default_log_level());
        match rule {
            Some(ArgLevel::Debug) => Level::Debug,
            Some(ArgLevel::Warn) => Level::Warn,
            Some(ArgLevel::Error) => Level::Error,
            Some(ArgLevel::Fatal) => Level::Fatal,
            Some(ArgLevel::Info | ArgLevel::Unset) | None => Level::Info,
        }
    }
}

struct Inner {
    name: String,
    threshold: Level,
    rosout: Mutex<Option<NodeLoggingHandle>>,
}

/// A cheap-to-clone handle on the node's log.
#[derive(Clone)]
pub struct Logger {
    inner: Arc<Inner>,
}

impl Logger {
    /// A logger named `name` (the node name) that drops records below `threshold`.
    pub fn new(name: &str, threshold: Level) -> Logger {
        Logger {
            inner: Arc::new(Inner {
                name: name.to_owned(),
                threshold,
                rosout: Mutex::new(None),
            }),
        }
    }

    /// From now on, records also go to `/rosout`.
    pub fn attach_rosout(&self, handle: NodeLoggingHandle) {
        if let Ok(mut slot) = self.inner.rosout.lock() {
            *slot = Some(handle);
        }
    }

    /// Stops writing to `/rosout` (call before the node is dropped).
    pub fn detach_rosout(&self) {
        if let Ok(mut slot) = self.inner.rosout.lock() {
            slot.take();
        }
    }

    /// Whether records of `level` are written.
    pub fn enabled(&self, level: Level) -> bool {
        level >= self.inner.threshold
    }

    /// Writes one record.
    pub fn log(&self, level: Level, text: &str) {
        if !self.enabled(level) {
            return;
        }
        let wall = crate::wall_clock::wall_ns();
        eprintln!(
            "[{}] [{}.{:09}] [{}]: {text}",
            level.tag(),
            wall / 1_000_000_000,
            wall % 1_000_000_000,
            self.inner.name
        );
        if let Ok(slot) = self.inner.rosout.lock() {
            if let Some(handle) = slot.as_ref() {
                handle.rosout_raw(
                    RosoutTime::now(),
                    level.rosout(),
                    &self.inner.name,
                    text,
                    file!(),
                    "ema_twin",
                    line!(),
                );
            }
        }
    }

    /// [`Level::Debug`] record.
    pub fn debug(&self, text: &str) {
        self.log(Level::Debug, text);
    }

    /// [`Level::Info`] record.
    pub fn info(&self, text: &str) {
        self.log(Level::Info, text);
    }

    /// [`Level::Warn`] record.
    pub fn warn(&self, text: &str) {
        self.log(Level::Warn, text);
    }

    /// [`Level::Error`] record.
    pub fn error(&self, text: &str) {
        self.log(Level::Error, text);
    }
}

/// At most one record per `interval` for a recurring condition; counts the
/// occurrences it suppressed in between.
#[derive(Debug)]
pub struct Throttle {
    interval: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl Throttle {
    /// A throttle letting one record through per `interval`.
    pub fn new(interval: Duration) -> Throttle {
        Throttle {
            interval,
            last: None,
            suppressed: 0,
        }
    }

    /// `Some(suppressed since the last record)` if a record may be written now.
    pub fn allow(&mut self) -> Option<u64> {
        let now = Instant::now();
        match self.last {
            Some(t) if now.duration_since(t) < self.interval => {
                self.suppressed += 1;
                None
            }
            _ => {
                self.last = Some(now);
                Some(std::mem::take(&mut self.suppressed))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_follows_the_node_rule_first() {
        let argv = [
            "--ros-args",
            "--log-level",
            "warn",
            "--log-level",
            "ema_twin:=debug",
        ];
        let (args, _) = RosArgs::parse(argv).unwrap();
        assert_eq!(Level::from_args(&args, "ema_twin"), Level::Debug);
        assert_eq!(Level::from_args(&args, "other"), Level::Warn);
        let (none, _) = RosArgs::parse(["--ros-args"]).unwrap();
        assert_eq!(Level::from_args(&none, "ema_twin"), Level::Info);
    }

    #[test]
    fn throttle_counts_what_it_suppresses() {
        let mut t = Throttle::new(Duration::from_secs(60));
        assert_eq!(t.allow(), Some(0));
        assert_eq!(t.allow(), None);
        assert_eq!(t.allow(), None);
        t.last = Some(Instant::now() - Duration::from_secs(61));
        assert_eq!(t.allow(), Some(2));
    }
}
