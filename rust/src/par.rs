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
use std::sync::atomic::{AtomicUsize, Ordering};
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
    let chunk_rows = chunk_rows(rows);
    input
        .par_chunks(chunk_rows * n_in)
        .zip(output.par_chunks_mut(chunk_rows * n_out))
        .for_each(|(qc, oc)| f(qc, oc));
}

/// Rows per parallel chunk of a batch of `rows` rows (at least [`MIN_PARALLEL_ROWS`]).
fn chunk_rows(rows: usize) -> usize {
    (rows / (threads().max(1) * 8)).clamp(256, 65_536)
}

/// The index of the first NaN or infinite value of `v`.
///
/// Scans blocks with a branch-free reduction (which the compiler vectorises) and
/// searches only a block that holds such a value.
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const BLOCK: usize = 256;
    v.chunks(BLOCK).enumerate().find_map(|(b, c)| {
        let bad = c
            .iter()
            .fold(false, |a, x| a | (x.to_bits() & EXPONENT == EXPONENT));
        if bad {
            c.iter().position(|x| !x.is_finite()).map(|k| b * BLOCK + k)
        } else {
            None
        }
    })
}

/// [`map_chunks`] for a kernel `f` that also checks the input's finiteness: it
/// returns whether every value of its chunk was finite (the batch kernels fold
/// this into the values they load, so the input is read from memory once). A
/// chunk that was not is searched with [`first_non_finite`].
///
/// # Errors
/// The index into `input` of the first non-finite value; `output` may then be
/// partly written.
///
/// # Panics
/// As [`map_rows`].
pub fn map_chunks_finite<T, F>(
    input: &[f64],
    n_in: usize,
    output: &mut [T],
    n_out: usize,
    f: F,
) -> Result<(), usize>
where
    T: Send,
    F: Fn(&[f64], &mut [T]) -> bool + Sync,
{
    if n_in == 0 || n_out == 0 {
        return first_non_finite(input).map_or(Ok(()), Err);
    }
    let first = AtomicUsize::new(usize::MAX);
    let base = input.as_ptr() as usize;
    map_chunks(input, n_in, output, n_out, |qc, oc| {
        if !f(qc, oc) {
            // where this chunk starts in `input`, in values
            let start = (qc.as_ptr() as usize - base) / std::mem::size_of::<f64>();
            if let Some(k) = first_non_finite(qc) {
                first.fetch_min(start + k, Ordering::Relaxed);
            }
        }
    });
    match first.into_inner() {
        usize::MAX => Ok(()),
        k => Err(k),
    }
}

/// Runs `f(state, item)` for every item, in parallel, with one `state` from
/// `init()` per rayon job, reused by the items that job runs (a solver and its
/// scratch, say).
pub fn for_each_init<T, S, I, F>(items: Vec<T>, init: I, f: F)
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, T) + Sync + Send,
{
    install(|| items.into_par_iter().for_each_init(init, f));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_non_finite_finds_the_first_in_any_block() {
        let mut v = vec![1.0; 10_000];
        assert_eq!(first_non_finite(&v), None);
        for (k, x) in [
            (9_999, f64::NAN),
            (5_000, f64::INFINITY),
            (257, f64::NEG_INFINITY),
        ] {
            v[k] = x;
            assert_eq!(first_non_finite(&v), Some(k));
        }
        // the largest finite values and subnormals are finite
        assert_eq!(first_non_finite(&[f64::MAX, -f64::MAX, 5e-324]), None);
    }

    #[test]
    fn checked_chunks_compute_every_row_or_name_the_first_bad_value() {
        let rows = 200_003;
        let q: Vec<f64> = (0..rows * 2).map(|k| k as f64).collect();
        let mut out = vec![0.0; rows];
        let sum = |q: &[f64], o: &mut [f64]| {
            for (q, o) in q.chunks_exact(2).zip(o.iter_mut()) {
                *o = q[0] + q[1];
            }
            q.iter().all(|x| x.is_finite())
        };
        assert_eq!(map_chunks_finite(&q, 2, &mut out, 1, sum), Ok(()));
        assert!(out
            .iter()
            .enumerate()
            .all(|(r, &o)| o == (4 * r + 1) as f64));
        for bad in [[399_999, 123_457, 1], [77, 300_000, 399_000]] {
            let mut q = q.clone();
            for k in bad {
                q[k] = f64::NAN;
            }
            let first = *bad.iter().min().unwrap();
            assert_eq!(map_chunks_finite(&q, 2, &mut out, 1, sum), Err(first));
            assert_eq!(
                map_chunks_finite(&q[..600], 2, &mut out[..300], 1, sum).err(),
                bad.iter().copied().filter(|&k| k < 600).min()
            );
        }
    }
}
