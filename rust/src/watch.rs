//! Long calls that their caller can follow and stop.
//!
//! A long call takes `between(done, total)` from its caller: the call runs it every
//! [`POLL`] of work (and once at the end) with the units of work done so far and in
//! all, and stops when it returns an error, which the call then returns. This is
//! how a caller shows progress and how an interrupt (Ctrl-C) reaches the core; the
//! core knows neither.
//!
//! `between` runs on the calling thread only: Python delivers a `KeyboardInterrupt`
//! to the main thread, and checking for one needs the interpreter, which the
//! worker threads do not hold. Sequential work runs on the calling thread and
//! polls a [`Watch`] at its cancellation points; parallel work runs on a helper
//! thread ([`watched`]) while the calling thread waits, runs `between` every
//! [`POLL`], and raises the [`Shared`] stop flag that the workers poll.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How often `between` runs while work goes on.
pub const POLL: Duration = Duration::from_millis(50);

/// The watch of sequential work on the calling thread.
pub struct Watch<'b, E> {
    between: &'b mut dyn FnMut(u64, u64) -> Result<(), E>,
    done: u64,
    total: u64,
    last: Instant,
    error: Option<E>,
}

impl<'b, E> Watch<'b, E> {
    /// A watch of `total` units of work reporting to `between`.
    pub fn new(total: u64, between: &'b mut dyn FnMut(u64, u64) -> Result<(), E>) -> Self {
        Watch {
            between,
            done: 0,
            total,
            last: Instant::now(),
            error: None,
        }
    }

    /// Records `k` more units done.
    pub fn advance(&mut self, k: u64) {
        self.done += k;
    }

    /// Adds `k` units to the total (work found to be needed on the way).
    pub fn grow(&mut self, k: u64) {
        self.total += k;
    }

    /// Whether the work must stop: runs `between` when [`POLL`] has passed since
    /// it last ran; true from its first error on. Cheap between polls (a clock
    /// read).
    pub fn stop(&mut self) -> bool {
        if self.error.is_none() && self.last.elapsed() >= POLL {
            self.last = Instant::now();
            if let Err(e) = (self.between)(self.done, self.total) {
                self.error = Some(e);
            }
        }
        self.error.is_some()
    }

    /// Ends the watch: the error that stopped the work, or `between` once more
    /// with the work done.
    ///
    /// # Errors
    /// The error of `between`.
    pub fn finish(self) -> Result<(), E> {
        match self.error {
            Some(e) => Err(e),
            None => (self.between)(self.done, self.total.max(self.done)),
        }
    }
}

/// What parallel work shares with the thread that watches it.
#[derive(Debug, Default)]
pub struct Shared {
    done: AtomicU64,
    stop: AtomicBool,
}

impl Shared {
    /// Records `k` more units done.
    pub fn advance(&self, k: u64) {
        self.done.fetch_add(k, Ordering::Relaxed);
    }

    /// Whether the work must stop (`between` returned an error).
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Runs the parallel `work` of `total` units on a helper thread (through
/// [`crate::par::install`], so on a pool with live threads) while the calling
/// thread runs `between(done, total)` every [`POLL`] and once at the end; the
/// first error of `between` raises the stop flag of `work`'s [`Shared`] and is
/// returned once `work` has ended. Should no thread be available, `work` runs on
/// the calling thread and `between` only at its end.
///
/// # Errors
/// The error of `between`.
///
/// # Panics
/// A panic of `work`, resumed on the calling thread.
pub fn watched<T, E, W>(
    total: u64,
    work: W,
    mut between: impl FnMut(u64, u64) -> Result<(), E>,
) -> Result<T, E>
where
    T: Send,
    W: FnOnce(&Shared) -> T + Send,
{
    let shared = Shared::default();
    // taken by the helper thread, or by the calling thread if none starts
    let slot = Mutex::new(Some(work));
    let run = |sh: &Shared| {
        let work = slot.lock().unwrap_or_else(PoisonError::into_inner).take();
        work.map(|w| crate::par::install(|| w(sh)))
    };
    let (out, error) = std::thread::scope(|s| {
        let (done_tx, done_rx) = mpsc::channel::<()>();
        let (sh, run) = (&shared, &run);
        let spawned = std::thread::Builder::new().spawn_scoped(s, move || {
            let out = run(sh);
            // the calling thread waits for this (or for the thread's end)
            let _ = done_tx.send(());
            out
        });
        let Ok(handle) = spawned else {
            return (run(sh), None);
        };
        let mut error = None;
        while let Err(mpsc::RecvTimeoutError::Timeout) = done_rx.recv_timeout(POLL) {
            if error.is_none() {
                if let Err(e) = between(sh.done.load(Ordering::Relaxed), total) {
                    error = Some(e);
                    sh.stop.store(true, Ordering::Relaxed);
                }
            }
        }
        match handle.join() {
            Ok(out) => (out, error),
            Err(payload) => std::panic::resume_unwind(payload),
        }
    });
    if let Some(e) = error {
        return Err(e);
    }
    between(shared.done.load(Ordering::Relaxed).max(total), total)?;
    // `work` ran exactly once: on the helper thread or here
    Ok(out.unwrap_or_else(|| unreachable!("the work ran")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_watch_polls_between_and_stops_on_its_error() {
        let mut calls = Vec::new();
        let mut between = |d: u64, t: u64| {
            calls.push((d, t));
            if d >= 3 {
                Err("stop")
            } else {
                Ok(())
            }
        };
        let mut w = Watch::new(10, &mut between);
        let mut k = 0;
        while !w.stop() {
            w.advance(1);
            k += 1;
            std::thread::sleep(POLL / 2);
        }
        assert!((3..10).contains(&k), "{k}");
        assert_eq!(w.finish(), Err("stop"));
        assert!(calls.last().unwrap().0 >= 3);
        // without an error: `between` once more at the end, with everything done
        let mut seen = Vec::new();
        let mut ok = |d: u64, t: u64| -> Result<(), ()> {
            seen.push((d, t));
            Ok(())
        };
        let mut w = Watch::new(2, &mut ok);
        w.advance(2);
        w.grow(1);
        w.advance(1);
        assert_eq!(w.finish(), Ok(()));
        assert_eq!(seen, [(3, 3)]);
    }

    #[test]
    fn watched_work_stops_when_between_fails() {
        let out: Result<u64, &str> = watched(
            1_000,
            |sh| {
                let mut k = 0;
                while !sh.stopped() {
                    sh.advance(1);
                    k += 1;
                    std::thread::sleep(Duration::from_millis(1));
                }
                k
            },
            |done, _| {
                if done > 20 {
                    Err("interrupted")
                } else {
                    Ok(())
                }
            },
        );
        assert_eq!(out, Err("interrupted"));
        let out: Result<u64, ()> = watched(
            5,
            |sh| {
                sh.advance(5);
                7
            },
            |_, _| Ok(()),
        );
        assert_eq!(out, Ok(7));
    }
}
