//! Orderly stop on SIGINT / SIGTERM (and SIGHUP).
//!
//! `ros2-client` installs no signal handler; without one a signal kills the
//! process before it can tell its peers it is leaving. [`Shutdown::install`]
//! installs one (the `ctrlc` crate, `termination` feature) that only raises
//! a flag and wakes every waiter, so the node can leave its loop and drop
//! its entities in order: publishers, subscriptions and servers first, then
//! the node, then the context. A second signal exits at once (status 130),
//! for a node that is stuck.
//!
//! Note: a signal handler replaces an inherited "ignore SIGINT", so a node
//! started in the background by a script still stops on SIGINT.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::{Duration, Instant};

use crate::error::RosError;

struct Inner {
    requested: Mutex<bool>,
    changed: Condvar,
    signals: AtomicUsize,
    closer: Mutex<Option<async_channel::Sender<()>>>,
    closed: async_channel::Receiver<()>,
}

/// A shared stop request: set by a signal or by [`Shutdown::request`];
/// cheap to clone, every clone sees the same request.
#[derive(Clone)]
pub struct Shutdown {
    inner: Arc<Inner>,
}

impl Default for Shutdown {
    fn default() -> Self {
        Shutdown::new()
    }
}

impl std::fmt::Debug for Shutdown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shutdown")
            .field("requested", &self.is_requested())
            .field("signals", &self.signal_count())
            .finish()
    }
}

static INSTALLED: OnceLock<Shutdown> = OnceLock::new();

impl Shutdown {
    /// A stop request not tied to signals (for tests, or to stop by code).
    pub fn new() -> Shutdown {
        let (closer, closed) = async_channel::bounded(1);
        Shutdown {
            inner: Arc::new(Inner {
                requested: Mutex::new(false),
                changed: Condvar::new(),
                signals: AtomicUsize::new(0),
                closer: Mutex::new(Some(closer)),
                closed,
            }),
        }
    }

    /// The process-wide stop request, tied to SIGINT, SIGTERM and SIGHUP.
    /// The handler is installed on the first call; later calls return the
    /// same request. Fails if another part of the program already installed
    /// a `ctrlc` handler.
    pub fn install() -> Result<Shutdown, RosError> {
        if let Some(existing) = INSTALLED.get() {
            return Ok(existing.clone());
        }
        let shutdown = Shutdown::new();
        let handler = shutdown.clone();
        ctrlc::set_handler(move || {
            let count = handler.inner.signals.fetch_add(1, Ordering::SeqCst) + 1;
            if count > 1 {
                eprintln!("second termination signal: exiting now");
                std::process::exit(130);
            }
            handler.request();
        })?;
        Ok(INSTALLED.get_or_init(|| shutdown).clone())
    }

    /// Requests the stop: raises the flag and wakes every waiter.
    pub fn request(&self) {
        let mut requested = self
            .inner
            .requested
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        *requested = true;
        self.inner.changed.notify_all();
        // Closing the channel wakes every async waiter, now and later.
        if let Ok(mut closer) = self.inner.closer.lock() {
            closer.take();
        }
    }

    /// Whether a stop was requested.
    pub fn is_requested(&self) -> bool {
        *self
            .inner
            .requested
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// How many termination signals arrived.
    pub fn signal_count(&self) -> usize {
        self.inner.signals.load(Ordering::SeqCst)
    }

    /// Resolves once a stop is requested (at once if it already was).
    pub async fn wait(&self) {
        // `recv` fails as soon as the channel is closed by `request`.
        while self.inner.closed.recv().await.is_ok() {}
    }

    /// Blocks until a stop is requested or `timeout` passes; returns
    /// whether it was requested.
    pub fn wait_timeout(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let mut requested = self
            .inner
            .requested
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        while !*requested {
            let now = Instant::now();
            if now >= deadline {
                return false;
            }
            requested = match self.inner.changed.wait_timeout(requested, deadline - now) {
                Ok((guard, _)) => guard,
                Err(poisoned) => poisoned.into_inner().0,
            };
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_wakes_blocking_and_async_waiters() {
        let shutdown = Shutdown::new();
        assert!(!shutdown.is_requested());
        assert!(!shutdown.wait_timeout(Duration::from_millis(10)));
        let waiter = {
            let s = shutdown.clone();
            std::thread::spawn(move || s.wait_timeout(Duration::from_secs(5)))
        };
        let async_waiter = {
            let s = shutdown.clone();
            std::thread::spawn(move || smol::block_on(s.wait()))
        };
        std::thread::sleep(Duration::from_millis(20));
        shutdown.request();
        assert!(waiter.join().unwrap());
        async_waiter.join().unwrap();
        assert!(shutdown.is_requested());
        smol::block_on(shutdown.wait()); // already requested: returns at once
    }
}
