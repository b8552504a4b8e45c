//! Row-parallel batch evaluation shared by every batch call.
//!
//! A batch is a row-major `(N, n_in)` input and a row-major `(N, n_out)` output;
//! each output row depends on its input row only. Small batches run on the calling
//! thread (spawning costs more than the work); large ones are split into chunks of
//! rows over rayon's pool. Every row is computed by the same function either way, so
//! batch results equal one-configuration results bit for bit.

use rayon::prelude::*;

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
    let threads = rayon::current_num_threads().max(1);
    let chunk_rows = (rows / (threads * 8)).clamp(256, 65_536);
    input
        .par_chunks(chunk_rows * n_in)
        .zip(output.par_chunks_mut(chunk_rows * n_out))
        .for_each(|(qc, oc)| f(qc, oc));
}
