//! Every parallel computation of the crate: row-parallel batches and the few
//! other shapes of parallel work (items over per-thread state, chunks of a slice,
//! a map-reduce), all run through [`install`] and so on a pool with live threads.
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
//! that first used it and on a pool of the child's own after a fork. Every
//! function here goes through it, and this is the only file that uses rayon:
//! `clippy.toml` disallows rayon's entry points elsewhere (the CI lint fails on
//! them), and a test below fails on any `rayon::` path outside this file.
// The one place allowed to call rayon (see the module comment and clippy.toml).
#![allow(clippy::disallowed_methods, clippy::disallowed_types)]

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
    install(|| {
        let chunk_rows = chunk_rows(rows);
        input
            .par_chunks(chunk_rows * n_in)
            .zip(output.par_chunks_mut(chunk_rows * n_out))
            .for_each(|(qc, oc)| f(qc, oc));
    });
}

/// Rows per parallel chunk of a batch of `rows` rows (at least [`MIN_PARALLEL_ROWS`]).
fn chunk_rows(rows: usize) -> usize {
    (rows / (threads().max(1) * 8)).clamp(256, 65_536)
}

/// Runs `work(item, local)` for items `0 .. items`, one of `locals` per worker
/// job (at most one job per local runs at a time, so each has its own), items
/// taken dynamically from a shared counter. For accumulators with per-thread
/// state: give `locals` [`threads`] entries.
pub fn for_each_local<L, F>(locals: &mut [L], items: usize, work: F)
where
    L: Send,
    F: Fn(usize, &mut L) + Sync,
{
    for_each_local_until(locals, items, || false, work);
}

/// [`for_each_local`] whose workers take no new item once `stop()` holds (each
/// takes at least one while any is left). Items are taken in order, so the items
/// done are `0 .. returned` (every one of them finished).
pub fn for_each_local_until<L, F, S>(locals: &mut [L], items: usize, stop: S, work: F) -> usize
where
    L: Send,
    F: Fn(usize, &mut L) + Sync,
    S: Fn() -> bool + Sync,
{
    let next = AtomicUsize::new(0);
    install(|| {
        locals.par_iter_mut().for_each(|local| {
            let mut first = true;
            while first || !stop() {
                first = false;
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= items {
                    break;
                }
                work(i, local);
            }
        })
    });
    next.into_inner().min(items)
}

/// Runs `f(item)` for every item, in parallel.
pub fn for_each<T, F>(items: Vec<T>, f: F)
where
    T: Send,
    F: Fn(T) + Sync + Send,
{
    install(|| items.into_par_iter().for_each(f));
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

/// Runs `f(offset, chunk)` for the consecutive chunks of `chunk` elements of
/// `data` (the last may be shorter), `offset` the index of the chunk's first
/// element in `data`; in parallel.
///
/// # Panics
/// If `chunk == 0` (a caller bug).
pub fn for_each_chunk_mut<T, F>(data: &mut [T], chunk: usize, f: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync + Send,
{
    assert!(chunk > 0, "chunk size 0");
    install(|| {
        data.par_chunks_mut(chunk)
            .enumerate()
            .for_each(|(c, part)| f(c * chunk, part))
    });
}

/// `out[i] = f(i)` for every `i`, in parallel.
pub fn fill<T, F>(out: &mut [T], f: F)
where
    T: Send,
    F: Fn(usize) -> T + Sync + Send,
{
    const MIN_LEN: usize = 64;
    install(|| {
        out.par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, o)| *o = f(i))
    });
}

/// `op` over `map(state, i)` for `i` in `0 .. n`, in parallel; `identity()` is
/// the neutral element of `op` (returned for `n = 0`), `init()` a scratch
/// `state` per rayon job. `op` must be associative (the grouping varies).
pub fn reduce<S, T, I, M, E, O>(n: usize, init: I, map: M, identity: E, op: O) -> T
where
    T: Send,
    I: Fn() -> S + Sync + Send,
    M: Fn(&mut S, usize) -> T + Sync + Send,
    E: Fn() -> T + Sync + Send,
    O: Fn(T, T) -> T + Sync + Send,
{
    install(|| {
        (0..n)
            .into_par_iter()
            .map_init(init, map)
            .reduce(identity, op)
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `.rs` file under `dir`.
    fn sources(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).expect("the source directory") {
            let p = e.expect("a directory entry").path();
            if p.is_dir() {
                sources(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }

    #[test]
    fn rayon_is_used_in_this_file_only() {
        // A parallel call outside `install` hangs a forked child (issue 20, item
        // 12); clippy.toml disallows rayon's entry points elsewhere, and this
        // catches any other path into rayon (`use rayon::...`).
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = Vec::new();
        sources(&root.join("src"), &mut files);
        assert!(files.len() > 10, "{files:?}");
        let here = root.join("src").join("par.rs");
        let offenders: Vec<_> = files
            .iter()
            .filter(|f| **f != here)
            .filter(|f| {
                let text = std::fs::read_to_string(f).expect("a source file");
                text.contains("rayon::") || text.contains("extern crate rayon")
            })
            .collect();
        assert!(
            offenders.is_empty(),
            "rayon used outside par.rs: {offenders:?}"
        );
        let own = std::fs::read_to_string(here).expect("par.rs");
        // (The needle is split so that this line does not match itself.)
        let reexport = concat!("pub use ", "rayon");
        assert!(!own.contains(reexport), "par.rs must not re-export rayon");
    }

    #[test]
    fn items_until_stop_are_a_prefix_and_each_worker_takes_one() {
        let mut locals = vec![Vec::new(); threads().max(1)];
        let done = for_each_local_until(&mut locals, 1000, || true, |i, l| l.push(i));
        let mut all: Vec<usize> = locals.concat();
        all.sort_unstable();
        assert_eq!(all, (0..done).collect::<Vec<_>>());
        assert!(done >= 1 && done <= locals.len());
        let done = for_each_local_until(&mut locals, 3, || false, |i, l| l.push(i));
        assert_eq!(done, 3);
    }

    #[test]
    fn fill_chunks_and_reduce_cover_every_index() {
        let mut v = vec![0usize; 100_003];
        fill(&mut v, |i| 3 * i);
        assert!(v.iter().enumerate().all(|(i, &x)| x == 3 * i));
        for_each_chunk_mut(&mut v, 4096, |at, c| {
            c.iter_mut().enumerate().for_each(|(k, x)| *x = at + k)
        });
        assert!(v.iter().enumerate().all(|(i, &x)| x == i));
        let sum = reduce(100_003, || (), |_, i| i as u64, || 0, |a, b| a + b);
        assert_eq!(sum, 100_002 * 100_003 / 2);
        assert_eq!(reduce(0, || (), |_, i| i, || 7, |a, b| a + b), 7);
    }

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
