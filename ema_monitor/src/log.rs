//! The node's log: rcl-style lines on stderr (`[WARN] [<wall time s>]
//! [ema_monitor]: text`) and, once the node exists, the same record on
//! `/rosout`. The level comes from `--log-level LEVEL` (or
//! `--log-level <node name>:=LEVEL`).

use std::cell::RefCell;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use ema_ros::ros2_client::builtin_interfaces::Time as RosoutTime;
use ema_ros::ros2_client::log::LogLevel as RosoutLevel;
use ema_ros::ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};
use ema_ros::ros_args::{LogLevel as ArgLevel, RosArgs};

/// Severity, ordered.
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

    /// The threshold `--log-level` asks for `node_name` (default Info).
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

/// The node's logger (single-threaded: the node runs on one executor).
pub struct Logger {
    name: String,
    threshold: Level,
    rosout: RefCell<Option<NodeLoggingHandle>>,
}

impl Logger {
    /// A logger named `name` that drops records below `threshold`.
    pub fn new(name: &str, threshold: Level) -> Logger {
        Logger {
            name: name.to_owned(),
            threshold,
            rosout: RefCell::new(None),
        }
    }

    /// From now on, records also go to `/rosout`.
    pub fn attach_rosout(&self, handle: NodeLoggingHandle) {
        *self.rosout.borrow_mut() = Some(handle);
    }

    /// Stops writing to `/rosout` (before the node is dropped).
    pub fn detach_rosout(&self) {
        self.rosout.borrow_mut().take();
    }

    /// Writes one record.
    pub fn log(&self, level: Level, text: &str) {
        if level < self.threshold {
            return;
        }
        let wall = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        eprintln!(
            "[{}] [{}.{:09}] [{}]: {text}",
            level.tag(),
            wall.as_secs(),
            wall.subsec_nanos(),
            self.name
        );
        if let Some(handle) = self.rosout.borrow().as_ref() {
            handle.rosout_raw(
                RosoutTime::now(),
                level.rosout(),
                &self.name,
                text,
                file!(),
                "ema_monitor",
                line!(),
            );
        }
    }

    /// Info record.
    pub fn info(&self, text: &str) {
        self.log(Level::Info, text);
    }

    /// Warn record.
    pub fn warn(&self, text: &str) {
        self.log(Level::Warn, text);
    }

    /// Debug record.
    pub fn debug(&self, text: &str) {
        self.log(Level::Debug, text);
    }
}

/// At most one record per `interval` for a recurring condition; counts
/// what it suppressed in between.
#[derive(Debug)]
pub struct Throttle {
    interval: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl Throttle {
    /// One record per `interval`.
    pub fn new(interval: Duration) -> Throttle {
        Throttle {
            interval,
            last: None,
            suppressed: 0,
        }
    }

    /// `Some(suppressed since the last record)` if a record may go now.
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
