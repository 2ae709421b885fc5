//! The `--threads` flag: at least one, capped at the machine's cores.

/// Most threads the flag accepts at all; larger values are taken for a typing error.
pub const MAX_THREADS: usize = 1024;

/// Parses `--threads`: a whole number from 1 to [`MAX_THREADS`].
pub fn parse(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number of threads"))?;
    if n == 0 || n > MAX_THREADS {
        return Err(format!(
            "{n} threads: give from 1 to {MAX_THREADS} (leave the flag out for one per core)"
        ));
    }
    Ok(n)
}

/// The threads to run on: `None` gives 0 (one per core); more than the machine's cores are
/// capped to them with a warning (the results do not depend on the count, only the speed,
/// which more threads than cores only lower).
pub fn resolve(asked: Option<usize>) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match asked {
        None => 0,
        Some(n) if n > cores => {
            eprintln!(
                "talus: warning: --threads {n} is more than this machine's {cores} cores: \
                 running on {cores}"
            );
            cores
        }
        Some(n) => n,
    }
}
