//! Machine stalls, seen from inside: a thread that sleeps a millisecond at a
//! time and notes every wake-up that came far too late.
//!
//! On a shared virtual machine the whole guest is sometimes not run for tens
//! of milliseconds. Inside the guest that time passes on the wall clock and,
//! since the guest's scheduler never saw the thread stop, also on the thread's
//! CPU clock, so a frame caught in it looks like 50-110 ms of UI work spread
//! over whatever code was running (`perf record -a` during one such frame
//! showed both CPUs' samples, the idle one's included, dropping to a quarter
//! for exactly that span). A sleeper that oversleeps by far more than the
//! scheduler's latency marks such a span, so a benchmark can tell a slow frame
//! of its own from one the machine took away.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A wake-up later than this after a 1 ms sleep is a stall (the scheduler
/// wakes a sleeper within a millisecond or two even with both cores busy).
pub const STALL: Duration = Duration::from_millis(10);

/// The watching thread and the stalls it saw.
pub struct StallWatch {
    stalls: Arc<Mutex<Vec<(Instant, Instant)>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl StallWatch {
    /// Starts watching.
    pub fn start() -> Self {
        let stalls = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, f) = (stalls.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("stall-watch".into())
            .spawn(move || {
                let mut last = Instant::now();
                while !f.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(1));
                    let now = Instant::now();
                    if now - last > STALL {
                        if let Ok(mut v) = s.lock() {
                            v.push((last, now));
                        }
                    }
                    last = now;
                }
            })
            .ok();
        Self { stalls, stop, thread }
    }

    /// The stalls seen so far, as (last wake-up before, first after).
    pub fn stalls(&self) -> Vec<(Instant, Instant)> {
        self.stalls.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Whether the span `a..b` overlaps a stall of `stalls`.
    pub fn overlaps(stalls: &[(Instant, Instant)], a: Instant, b: Instant) -> bool {
        stalls.iter().any(|&(s, e)| s < b && a < e)
    }
}

impl Drop for StallWatch {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_overlap_a_stall_only_where_they_share_time() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let stalls = [(at(100), at(150))];
        assert!(StallWatch::overlaps(&stalls, at(90), at(110)));
        assert!(StallWatch::overlaps(&stalls, at(120), at(130)));
        assert!(StallWatch::overlaps(&stalls, at(140), at(200)));
        assert!(!StallWatch::overlaps(&stalls, at(150), at(160)));
        assert!(!StallWatch::overlaps(&stalls, at(10), at(100)));
        assert!(!StallWatch::overlaps(&[], at(10), at(100)));
    }
}
