//! A keep-last outbox between the task that makes samples and the task that
//! publishes them, so that a slow or stuck reliable writer never stalls the
//! producer.
//!
//! A reliable RustDDS writer back-pressures: `async_publish` waits (up to
//! its `max_blocking_time`, 100 ms with [`crate::qos::reliable`]) while its
//! send window is full, e.g. while a matched reader is slow to acknowledge
//! on a loaded machine, or gone without a goodbye until its lease expires.
//! Awaited in the task that reads the inputs, that wait stops the input
//! processing too (one wait per sample: at 1 kHz the node falls behind for
//! good). With an outbox, the producer only [`Outbox::push`]es (never
//! waits); [`Outbox::run`], a task of its own, publishes in order. When
//! more than `depth` samples wait, the oldest is dropped and counted
//! (keep-last, as the writer's own history would), so memory is bounded and
//! readers get the newest state first once the writer has room again.

use std::collections::VecDeque;
use std::future::Future;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// See the module doc.
#[derive(Debug)]
pub struct Outbox<M> {
    queue: Mutex<VecDeque<M>>,
    depth: usize,
    bell: (async_channel::Sender<()>, async_channel::Receiver<()>),
    dropped: AtomicU64,
}

impl<M> Outbox<M> {
    /// An outbox keeping at most `depth` (at least 1) waiting samples.
    pub fn new(depth: usize) -> Self {
        Outbox {
            queue: Mutex::new(VecDeque::with_capacity(depth.max(1))),
            depth: depth.max(1),
            bell: async_channel::bounded(1),
            dropped: AtomicU64::new(0),
        }
    }

    /// Queues `sample` for publication; never waits. When `depth` samples
    /// are already waiting, the oldest is dropped (and counted).
    pub fn push(&self, sample: M) {
        {
            let mut q = self.queue.lock().unwrap_or_else(|e| e.into_inner());
            if q.len() >= self.depth {
                q.pop_front();
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
            q.push_back(sample);
        }
        // Full: a wake-up is pending already.
        let _ = self.bell.0.try_send(());
    }

    /// Samples dropped so far because `depth` were waiting.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Samples waiting now.
    pub fn waiting(&self) -> usize {
        self.queue.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    fn pop(&self) -> Option<M> {
        self.queue
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop_front()
    }

    /// Publishes every queued sample, in order, with `publish`; a failed
    /// publish is handed to `failed` and the next sample is tried. Runs
    /// until the task is dropped.
    pub async fn run<F, Fut, E>(&self, mut publish: F, mut failed: impl FnMut(E))
    where
        F: FnMut(M) -> Fut,
        Fut: Future<Output = Result<(), E>>,
    {
        loop {
            while let Some(sample) = self.pop() {
                if let Err(e) = publish(sample).await {
                    failed(e);
                }
            }
            if self.bell.1.recv().await.is_err() {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    #[test]
    fn keeps_the_newest_and_counts_the_dropped() {
        let out = Outbox::new(3);
        for i in 0..5 {
            out.push(i);
        }
        assert_eq!(out.dropped(), 2);
        assert_eq!(out.waiting(), 3);
        let sent = RefCell::new(Vec::new());
        let ex = smol::LocalExecutor::new();
        let task = ex.spawn(out.run(
            |m| {
                sent.borrow_mut().push(m);
                async { Ok::<(), ()>(()) }
            },
            |_| {},
        ));
        smol::block_on(ex.run(async {
            for _ in 0..10 {
                smol::future::yield_now().await;
            }
            out.push(7);
            for _ in 0..10 {
                smol::future::yield_now().await;
            }
        }));
        drop(task);
        assert_eq!(*sent.borrow(), vec![2, 3, 4, 7]);
    }

    #[test]
    fn a_blocked_publisher_does_not_block_the_producer() {
        let out = Outbox::new(2);
        let failures = RefCell::new(0);
        let ex = smol::LocalExecutor::new();
        // The publisher never completes (a stuck send window).
        let _task = ex.spawn(out.run(
            |_m: u32| std::future::pending::<Result<(), ()>>(),
            |_| *failures.borrow_mut() += 1,
        ));
        smol::block_on(ex.run(async {
            for i in 0..1000 {
                out.push(i);
                smol::future::yield_now().await;
            }
        }));
        assert_eq!(out.waiting(), 2);
        assert_eq!(out.dropped(), 997, "one is held by the stuck publish");
    }
}
