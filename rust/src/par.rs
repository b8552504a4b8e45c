//! Row-parallel batch evaluation shared by every batch call.
//!
//! A batch is a row-major `(N, n_in)` input and a row-major `(N, n_out)` output;
//! each output row depends on its input row only. Small batches run on the calling
//! thread (spawning costs more than the work); large ones are split into chunks of
//! rows over rayon's pool. Every row is computed by the same function either way, so
//! batch results equal one-configuration results bit for bit.
//!
//! Fork safety: rayon's global pool is created once per process, and a child made
//! by `fork` inherits its bookkeeping but none of its threads, so work sent to it
//! waits forever. [`install`] runs parallel work on the global pool in the process
//! that first used it and on a pool of the child's own after a fork.

use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// The process that owns rayon's global pool (the first to ask for it here).
static GLOBAL_OWNER: OnceLock<u32> = OnceLock::new();
/// The pool of a forked child, with the child's process id.
static CHILD_POOL: Mutex<Option<(u32, Arc<ThreadPool>)>> = Mutex::new(None);

/// Whether this process is a fork of the one whose threads make rayon's global pool.
fn forked() -> bool {
    let me = std::process::id();
    *GLOBAL_OWNER.get_or_init(|| me) != me
}

/// Records the calling process as the owner of rayon's global pool (done at the
/// first parallel call anyway; hosts that may fork call it at start-up).
pub fn claim_global_pool() {
    forked();
}

/// The forked child's own pool, built on first use; `None` if no thread can be
/// spawned.
fn child_pool() -> Option<Arc<ThreadPool>> {
    let me = std::process::id();
    let mut slot = CHILD_POOL.lock().unwrap_or_else(PoisonError::into_inner);
    match &*slot {
        Some((pid, pool)) if *pid == me => Some(Arc::clone(pool)),
        _ => {
            let pool = Arc::new(ThreadPoolBuilder::new().build().ok()?);
            *slot = Some((me, Arc::clone(&pool)));
            Some(pool)
        }
    }
}

/// Runs `op`, in which rayon's parallel iterators may be used, on a pool with live
/// threads: rayon's global pool, or in a forked child a pool of its own (or, should
/// the child be unable to spawn threads, a one-thread pool made of the calling
/// thread, so that the work runs serially). Every entry point that hands work to
/// rayon from a host that may fork (the Python bindings) goes through here.
pub fn install<R, F>(op: F) -> R
where
    R: Send,
    F: FnOnce() -> R + Send,
{
    if !forked() {
        return op();
    }
    if rayon::current_thread_index().is_some() {
        // Already on a worker of the child's pool.
        return op();
    }
    match child_pool() {
        Some(pool) => pool.install(op),
        None => match ThreadPoolBuilder::new()
            .num_threads(1)
            .use_current_thread()
            .build()
        {
            // The calling thread is the pool's only worker: `op` runs here.
            Ok(pool) => pool.install(op),
            Err(_) => op(),
        },
    }
}

/// Number of worker threads parallel work gets (see [`install`]).
pub fn threads() -> usize {
    if forked() && rayon::current_thread_index().is_none() {
        child_pool().map_or(1, |p| p.current_num_threads())
    } else {
        rayon::current_num_threads()
    }
}

/// Batches with fewer rows than this run serially.
pub const MIN_PARALLEL_ROWS: usize = 512;

/// Applies `f(input_row, output_row)` to every row, in parallel when worthwhile.
///
/// # Panics
/// If `input.len() / n_in != output.len() / n_out` (a caller bug, never user input).
pub fn map_rows<T, F>(input: &[f64], n_in: usize, output: &mut [T], n_out: usize, f: F)
where
    T: Send,
    F: Fn(&[f64], &mut [T]) + Sync,
{
    map_chunks(input, n_in, output, n_out, |qc, oc| {
        for (qi, oi) in qc.chunks_exact(n_in).zip(oc.chunks_exact_mut(n_out)) {
            f(qi, oi);
        }
    });
}

/// Applies `f(input_rows, output_rows)` to chunks of whole rows (the same rows in
/// both), in parallel when worthwhile: for kernels that evaluate several rows at once.
///
/// # Panics
/// As [`map_rows`].
pub fn map_chunks<T, F>(input: &[f64], n_in: usize, output: &mut [T], n_out: usize, f: F)
where
    T: Send,
    F: Fn(&[f64], &mut [T]) + Sync,
{
    if n_in == 0 || n_out == 0 {
        return;
    }
    let rows = input.len() / n_in;
    assert_eq!(
        rows,
        output.len() / n_out,
        "batch input and output rows differ"
    );
    if rows < MIN_PARALLEL_ROWS {
        f(&input[..rows * n_in], &mut output[..rows * n_out]);
        return;
    }
    let threads = threads().max(1);
    let chunk_rows = (rows / (threads * 8)).clamp(256, 65_536);
    input
        .par_chunks(chunk_rows * n_in)
        .zip(output.par_chunks_mut(chunk_rows * n_out))
        .for_each(|(qc, oc)| f(qc, oc));
}
