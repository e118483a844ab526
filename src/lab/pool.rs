//! The local executor: a list of runs spread over this machine's threads, one run a worker.
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Run `f(index, item)` on every item, spread over as many workers as rayon has threads: each
/// worker takes the next item when its last run ends, the costliest first (`cost`, larger
/// first; equal costs in the items' order), and runs it on a one-thread pool of its own, so
/// that no run's engine waits on another's steps and no long run is left for the end. The
/// results come back in the items' order; each run's numbers are the same bits as on any
/// number of threads.
pub fn run_all<T: Sync, R: Send>(
    items: &[T],
    cost: impl Fn(&T) -> u32,
    f: impl Fn(usize, &T) -> R + Sync,
) -> Vec<R> {
    let workers = rayon::current_num_threads().min(items.len());
    if workers <= 1 {
        return items.iter().enumerate().map(|(i, x)| f(i, x)).collect();
    }
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&items[i])));
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .expect("a one-thread pool");
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = order.get(k) else { break };
                    let r = pool.install(|| f(i, &items[i]));
                    *slots[i].lock().unwrap() = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().unwrap().expect("every item was run"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::run_all;

    #[test]
    fn run_all_runs_each_item_once_and_returns_them_in_order() {
        let items: Vec<u32> = (0..40).collect();
        let ran = std::sync::Mutex::new(Vec::new());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let out = pool.install(|| {
            run_all(
                &items,
                |x| x % 3,
                |i, x| {
                    ran.lock().unwrap().push(*x);
                    // each run has a pool of one thread
                    (i as u32 * x, rayon::current_num_threads())
                },
            )
        });
        let squares: Vec<u32> = out.iter().map(|o| o.0).collect();
        assert_eq!(squares, items.iter().map(|x| x * x).collect::<Vec<_>>());
        assert!(out.iter().all(|o| o.1 == 1));
        let mut ran = ran.into_inner().unwrap();
        // the costliest (x % 3 == 2) are taken first, by two workers
        assert!(ran[..2].iter().all(|x| x % 3 == 2), "{ran:?}");
        ran.sort();
        assert_eq!(ran, items);
    }
}
