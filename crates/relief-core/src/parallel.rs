//! Spreading independent jobs of very different sizes (a model's primitives) over a few threads,
//! with nothing but `std::thread::scope`.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads worth using on this machine (at least 1).
pub fn available_threads() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// Runs `work(job, threads_for_this_job)` for every job and returns the results in job order.
///
/// Jobs whose `size` reaches `split_at` are run one after another, each given all `threads` so it
/// can split itself (one huge mesh would otherwise leave the other threads idle); the rest are
/// shared among `threads` workers, largest first, each run single-threaded. A panic in `work`
/// propagates to the caller, as it would without the threads.
pub fn run_jobs<J, R>(
    jobs: Vec<J>,
    threads: usize,
    split_at: usize,
    size: impl Fn(&J) -> usize,
    work: impl Fn(J, usize) -> R + Sync,
) -> Vec<R>
where
    J: Send,
    R: Send,
{
    let threads = threads.max(1);
    let count = jobs.len();
    let mut results: Vec<Option<R>> = (0..count).map(|_| None).collect();
    let mut small = Vec::new();
    for (index, job) in jobs.into_iter().enumerate() {
        if threads > 1 && size(&job) >= split_at {
            results[index] = Some(work(job, threads));
        } else {
            small.push((size(&job), index, job));
        }
    }
    if threads == 1 || small.len() <= 1 {
        for (_, index, job) in small {
            results[index] = Some(work(job, 1));
        }
    } else {
        // Largest first, so one big job started last cannot leave the others waiting on it.
        small.sort_by_key(|s| std::cmp::Reverse(s.0));
        let queue: Vec<Mutex<Option<(usize, J)>>> =
            small.into_iter().map(|(_, index, job)| Mutex::new(Some((index, job)))).collect();
        let next = AtomicUsize::new(0);
        let done = Mutex::new(Vec::with_capacity(queue.len()));
        std::thread::scope(|scope| {
            for _ in 0..threads.min(queue.len()) {
                scope.spawn(|| {
                    loop {
                        let at = next.fetch_add(1, Ordering::Relaxed);
                        let Some(slot) = queue.get(at) else { break };
                        let taken = slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
                        if let Some((index, job)) = taken {
                            let result = work(job, 1);
                            done.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push((index, result));
                        }
                    }
                });
            }
        });
        for (index, result) in done.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner) {
            results[index] = Some(result);
        }
    }
    // Every index was filled exactly once above (scope joins all workers and re-raises panics).
    results.into_iter().flatten().collect()
}

/// Runs `work(chunk_index)` for `0..chunks` on up to `chunks` threads and returns the results in order.
pub fn run_chunks<R: Send>(chunks: usize, work: impl Fn(usize) -> R + Sync) -> Vec<R> {
    if chunks <= 1 {
        return (0..chunks).map(&work).collect();
    }
    std::thread::scope(|scope| {
        let work = &work;
        let handles: Vec<_> = (0..chunks).map(|c| scope.spawn(move || work(c))).collect();
        handles
            .into_iter()
            .map(|h| match h.join() {
                Ok(r) => r,
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::sync::Mutex;

    #[test]
    fn results_come_back_in_job_order_with_big_jobs_given_every_thread() {
        let seen_threads = Mutex::new(HashSet::new());
        let jobs: Vec<usize> = vec![5, 100, 1, 7, 300, 2, 9];
        let out = run_jobs(
            jobs.clone(),
            4,
            100,
            |&j| j,
            |j, threads| {
                seen_threads.lock().unwrap().insert(std::thread::current().id());
                (j * 2, threads)
            },
        );
        let expected: Vec<(usize, usize)> = jobs.iter().map(|&j| (j * 2, if j >= 100 { 4 } else { 1 })).collect();
        assert_eq!(out, expected);
        // The small jobs ran on worker threads, not (only) the caller's.
        assert!(seen_threads.lock().unwrap().len() > 1);
    }

    #[test]
    fn one_thread_runs_everything_in_place() {
        let caller = std::thread::current().id();
        let out = run_jobs(vec![3, 1000, 4], 1, 10, |&j| j, |j, t| (j, t, std::thread::current().id() == caller));
        assert_eq!(out, vec![(3, 1, true), (1000, 1, true), (4, 1, true)]);
        assert!(run_jobs(Vec::<u8>::new(), 8, 1, |_| 0, |j, _| j).is_empty());
    }

    #[test]
    fn chunks_return_in_order() {
        assert_eq!(run_chunks(5, |c| c * c), vec![0, 1, 4, 9, 16]);
        assert_eq!(run_chunks(1, |c| c + 7), vec![7]);
        assert!(run_chunks(0, |c| c).is_empty());
    }
}
