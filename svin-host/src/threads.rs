//! The worker pool of a command's `--threads` option.

use anyhow::{Context, Result};

/// Runs `work` on a rayon pool of `threads` workers (every core when `None`), so that the
/// parallel loops inside it use the pool the user asked for rather than the global one.
pub fn with_threads<R: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> Result<R> + Send,
) -> Result<R> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("starting worker threads")?
        .install(work)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_runs_on_a_pool_of_the_given_size() {
        assert_eq!(
            with_threads(Some(3), || Ok(rayon::current_num_threads())).unwrap(),
            3
        );
        let all = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(
            with_threads(None, || Ok(rayon::current_num_threads())).unwrap(),
            all
        );
        let e = with_threads(Some(1), || -> Result<()> { anyhow::bail!("inner") });
        assert_eq!(e.unwrap_err().to_string(), "inner");
    }
}
