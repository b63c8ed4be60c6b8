//! Scheduling of the model/publish thread (Linux): SCHED_FIFO priority
//! (`node.sched_priority`), CPU affinity (`node.cpu_affinity`) and a 1 µs
//! timer slack.
//!
//! * Timer slack: a normal (SCHED_OTHER) thread's timed sleeps may end up to
//!   its slack late (50 µs by default); the model thread asks for 1 µs
//!   (`prctl(PR_SET_TIMERSLACK)`, allowed to every user). SCHED_FIFO
//!   threads have no slack.
//! * SCHED_FIFO (`sched_setscheduler`) needs `CAP_SYS_NICE` or an
//!   `RLIMIT_RTPRIO` ≥ the priority (e.g. `@realtime - rtprio 98` in
//!   `/etc/security/limits.conf`); in a container, also the host's
//!   permission. It is applied to the model thread and to RustDDS's
//!   participant event-loop thread (the one that puts the samples on the
//!   wire), found by name in `/proc/self/task`. The kernel's RT throttling
//!   (`sched_rt_runtime_us`, 95 % by default) still bounds what they take.
//! * Affinity (`sched_setaffinity`) pins the model thread, and the DDS
//!   event-loop thread with it, to one CPU: the event loop then runs on
//!   the core the model thread just left to sleep, instead of waking an idle
//!   one (whose wake-up on a virtual machine can take milliseconds).
//!
//! Refusals are returned, never fatal: the node logs one line and runs with
//! normal scheduling.
//!
//! The only `unsafe` code of the crate (outside a test allocator) is here:
//! four libc calls that take plain integers or a pointer to a local,
//! initialised value.
#![allow(unsafe_code)]

use std::io;

/// How the scheduling request went.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// What was applied, for the log.
    pub applied: Vec<String>,
    /// What was refused, and why, for the log.
    pub refused: Vec<String>,
}

/// Timer slack asked for the model thread [ns].
pub const TIMER_SLACK_NS: u64 = 1_000;

/// Prefix (as `/proc/<pid>/task/<tid>/comm` truncates it to 15 bytes) of
/// RustDDS's participant event-loop thread name.
const DDS_EVENT_LOOP: &str = "RustDDS Partici";

/// Sets the calling thread's timer slack to `ns`.
pub fn set_timer_slack(ns: u64) -> io::Result<()> {
    // SAFETY: PR_SET_TIMERSLACK takes one unsigned long by value; the other
    // arguments are unused and passed as 0, as prctl(2) asks.
    let r = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// SCHED_FIFO at `priority` (1..=99) for thread `tid` (0: the caller).
pub fn set_fifo(tid: libc::pid_t, priority: i32) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is an initialised local that outlives the call, which
    // only reads it.
    let r = unsafe { libc::sched_setscheduler(tid, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Pins thread `tid` (0: the caller) to CPU `cpu`.
pub fn set_affinity(tid: libc::pid_t, cpu: usize) -> io::Result<()> {
    // SAFETY: cpu_set_t is a plain bit array for which all-zero is the
    // empty set (what CPU_ZERO makes).
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    if cpu >= 8 * std::mem::size_of::<libc::cpu_set_t>() {
        return Err(io::Error::from(io::ErrorKind::InvalidInput));
    }
    // SAFETY: `cpu` was checked to lie within the set just above.
    unsafe { libc::CPU_SET(cpu, &mut set) };
    // SAFETY: `set` is an initialised local of the size passed, only read.
    let r = unsafe { libc::sched_setaffinity(tid, std::mem::size_of_val(&set), &set) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

fn refusal(what: &str, e: &io::Error) -> String {
    let hint = match e.raw_os_error() {
        Some(libc::EPERM) => {
            " (not permitted: needs CAP_SYS_NICE or an RLIMIT_RTPRIO >= the priority)"
        }
        Some(libc::EINVAL) => " (no such CPU or value)",
        _ => "",
    };
    format!("{what}: {e}{hint}")
}

/// Applies the model thread's scheduling on the calling thread:
/// `priority` 0 leaves SCHED_OTHER, `cpu` `None` leaves every CPU allowed.
pub fn apply_to_current(priority: i32, cpu: Option<usize>) -> Outcome {
    let mut out = Outcome::default();
    match set_timer_slack(TIMER_SLACK_NS) {
        Ok(()) => {}
        Err(e) => out.refused.push(refusal("timer slack 1 us", &e)),
    }
    if priority > 0 {
        match set_fifo(0, priority) {
            Ok(()) => out
                .applied
                .push(format!("model thread SCHED_FIFO {priority}")),
            Err(e) => out
                .refused
                .push(refusal(&format!("model thread SCHED_FIFO {priority}"), &e)),
        }
    }
    if let Some(cpu) = cpu {
        match set_affinity(0, cpu) {
            Ok(()) => out.applied.push(format!("model thread on CPU {cpu}")),
            Err(e) => out
                .refused
                .push(refusal(&format!("model thread on CPU {cpu}"), &e)),
        }
    }
    out
}

/// The thread ids of this process whose name starts with `prefix`.
fn threads_named(prefix: &str) -> Vec<libc::pid_t> {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let e = e.ok()?;
        let comm = std::fs::read_to_string(e.path().join("comm")).ok()?;
        if comm.trim_end().starts_with(prefix) {
            e.file_name().to_str()?.parse().ok()
        } else {
            None
        }
    })
    .collect()
}

/// SCHED_FIFO `priority` (if > 0) and CPU `cpu` (if any) for RustDDS's
/// event-loop thread(s); adds to `out`.
pub fn apply_to_dds_threads(priority: i32, cpu: Option<usize>, out: &mut Outcome) {
    if priority <= 0 && cpu.is_none() {
        return;
    }
    let tids = threads_named(DDS_EVENT_LOOP);
    if tids.is_empty() {
        out.refused
            .push("DDS event-loop thread: not found in /proc/self/task".to_owned());
    }
    for tid in tids {
        if priority > 0 {
            let what = format!("DDS event-loop thread SCHED_FIFO {priority}");
            match set_fifo(tid, priority) {
                Ok(()) => out.applied.push(what),
                Err(e) => out.refused.push(refusal(&what, &e)),
            }
        }
        if let Some(cpu) = cpu {
            let what = format!("DDS event-loop thread on CPU {cpu}");
            match set_affinity(tid, cpu) {
                Ok(()) => out.applied.push(what),
                Err(e) => out.refused.push(refusal(&what, &e)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timer_slack_is_always_permitted() {
        std::thread::spawn(|| set_timer_slack(TIMER_SLACK_NS).unwrap())
            .join()
            .unwrap();
    }

    #[test]
    fn refusals_are_reported_not_fatal() {
        let out = std::thread::spawn(|| apply_to_current(0, Some(100_000)))
            .join()
            .unwrap();
        assert!(out.applied.is_empty());
        assert_eq!(out.refused.len(), 1, "{out:?}");
        assert!(out.refused[0].contains("CPU 100000"), "{out:?}");
        // Priority 0 asks for nothing.
        let mut none = Outcome::default();
        apply_to_dds_threads(0, None, &mut none);
        assert_eq!(none, Outcome::default());
    }

    #[test]
    fn threads_are_found_by_name() {
        let t = std::thread::Builder::new()
            .name("ema_probe_thr".into())
            .spawn(|| std::thread::sleep(std::time::Duration::from_millis(300)))
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(50));
        assert_eq!(threads_named("ema_probe_thr").len(), 1);
        t.join().unwrap();
    }
}
