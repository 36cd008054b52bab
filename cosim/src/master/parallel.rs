//! Stepping the instances of a parallel stage on the worker pool: the blocks of the units
//! per thread ([`Partition`]), the stage itself ([`advance_masked`]) and the worker kept
//! awake for it ([`KeepAwake`]).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::{Store, Unit};
use crate::slave::Slave;

/// Fewest instances per worker thread for which a stage is stepped on the pool: waking the
/// workers costs a few microseconds a step, about one agent's `fmi2DoStep`, so the paper's
/// nine agents are stepped faster on one thread.
pub(super) const MIN_UNITS_PER_THREAD: usize = 8;

/// Contiguous blocks of the units, one per worker thread, kept from step to step so that an
/// instance stays in the caches of the core that steps it, and moved by the measured time
/// of each block so that the threads finish together on average. (Work stealing of every
/// instance moved them between cores at every step: each of their steps then took 15–30 %
/// longer on two cores.) What one step's noise leaves over, a thread that is done takes
/// from the end of another's block, a chunk at a time ([`advance_masked`]). Which thread
/// steps an instance changes nothing in the results.
#[derive(Clone, Debug, Default)]
pub(super) struct Partition {
    /// `bounds[k]..bounds[k + 1]`: the units of thread k.
    bounds: Vec<usize>,
}

impl Partition {
    /// Equal numbers of selected units per thread, unless already laid out for these.
    pub(super) fn ensure(&mut self, n: usize, mask: Option<&[bool]>, threads: usize) {
        if self.bounds.len() == threads + 1 && self.bounds[threads] == n {
            return;
        }
        let selected: Vec<usize> = (0..n).filter(|&i| mask.is_none_or(|m| m[i])).collect();
        self.bounds = (0..=threads)
            .map(|k| match selected.len() * k / threads {
                0 => 0,
                j if j == selected.len() => n,
                j => selected[j],
            })
            .collect();
    }

    /// Selected units of block `k`.
    fn count(&self, k: usize, mask: Option<&[bool]>) -> usize {
        selected_in(self.bounds[k], self.bounds[k + 1], mask)
    }

    /// Moves each boundary by half the imbalance of the two blocks beside it, estimated from
    /// their seconds per selected unit.
    fn rebalance(&mut self, seconds: &[f64], mask: Option<&[bool]>) {
        for k in 0..seconds.len().saturating_sub(1) {
            let (n0, n1) = (
                selected_in(self.bounds[k], self.bounds[k + 1], mask).max(1),
                selected_in(self.bounds[k + 1], self.bounds[k + 2], mask).max(1),
            );
            let per_unit = seconds[k] / n0 as f64 + seconds[k + 1] / n1 as f64;
            if per_unit.is_nan() || per_unit <= 0.0 {
                continue;
            }
            let shift = (0.5 * (seconds[k] - seconds[k + 1]) / per_unit).round();
            let limit = (n0.min(n1) / 4) as f64;
            let shift = shift.clamp(-limit, limit) as isize;
            let b = self.bounds[k + 1] as isize - shift;
            self.bounds[k + 1] =
                b.clamp(self.bounds[k] as isize + 1, self.bounds[k + 2] as isize - 1) as usize;
        }
    }
}

/// Selected units among `a..b`.
fn selected_in(a: usize, b: usize, mask: Option<&[bool]>) -> usize {
    (a..b).filter(|&i| mask.is_none_or(|m| m[i])).count()
}

/// Runs its closure when dropped, also while a panic unwinds: the signals other threads
/// wait for are given on every path.
struct OnDrop<F: FnMut()>(F);

impl<F: FnMut()> Drop for OnDrop<F> {
    fn drop(&mut self) {
        (self.0)();
    }
}

/// Units per chunk of a block: the unit of work a thread that is done takes from another's
/// block. Small enough to even out one step's noise (an agent's step is some microseconds),
/// large enough that claiming chunks costs nothing measurable.
const CHUNK: usize = 4;

/// A run of consecutive units of one block and the index of its first, handed from thread to
/// thread through its lock.
type Chunk<'a, S> = Mutex<(usize, &'a mut [Unit<S>])>;

/// A thread's time in a parallel stage: for the partition, what its own block would have
/// taken had nobody helped.
struct BlockTime {
    /// `beside` and the units of its own block that it stepped.
    seconds: f64,
    /// Selected units of its own block that it stepped.
    stepped: usize,
    /// The part of `seconds` spent in `beside`.
    beside: f64,
}

/// Advances the units selected by `mask` (`count` of them: set inputs from the store, step,
/// read outputs into their own buffers) on the pool, each thread its block of `part`, or
/// here when there is no pool or too little work for it; each records its outcome in
/// `step_result`. A thread done with its block steps what is left of the others, chunk by
/// chunk from where their owners are, so that one step's noise does not keep the others
/// waiting. `beside` runs at the same time on the pool (it may only read the store): the
/// master takes and hands out the row while the instances step. With `publish`, each thread
/// then copies its block's outputs into the store, once `beside` has taken the row (the
/// slots it reads are the ones published) and its block is stepped, by whomever; this is
/// only right when no selected unit reads what another writes (a Gauss–Seidel stage).
/// Returns whether it published.
#[allow(clippy::too_many_arguments)]
pub(super) fn advance_masked<S: Slave>(
    pool: &Option<std::sync::Arc<rayon::ThreadPool>>,
    part: &mut Partition,
    units: &mut [Unit<S>],
    store: &Store,
    mask: Option<&[bool]>,
    count: usize,
    t: f64,
    h: f64,
    t_next: f64,
    full: bool,
    publish: bool,
    beside: impl FnOnce() + Send,
) -> bool {
    let selected = |i: usize| mask.is_none_or(|m| m[i]);
    // Steps unit `i` if selected; returns whether it did.
    let step = |i: usize, u: &mut Unit<S>| {
        let go = selected(i);
        if go {
            u.step_result = u.advance(store, t, h, t_next, full).err();
        }
        go
    };
    match pool {
        Some(p) if count >= MIN_UNITS_PER_THREAD * p.current_num_threads() => {
            let threads = p.current_num_threads();
            part.ensure(units.len(), mask, threads);
            let bounds = &part.bounds;
            // Each block in chunks; `first[k]..first[k + 1]` are block k's. A chunk is claimed
            // once, through its block's cursor, so its lock is never contended: it only hands
            // the units from one thread to the next.
            let mut chunks: Vec<Chunk<S>> = Vec::with_capacity(units.len() / CHUNK + threads);
            let mut first = Vec::with_capacity(threads + 1);
            let mut rest = units;
            for k in 0..threads {
                first.push(chunks.len());
                let (block, tail) = rest.split_at_mut(bounds[k + 1] - bounds[k]);
                let mut start = bounds[k];
                for c in block.chunks_mut(CHUNK) {
                    let len = c.len();
                    chunks.push(Mutex::new((start, c)));
                    start += len;
                }
                rest = tail;
            }
            first.push(chunks.len());
            let cursor: Vec<AtomicUsize> = first[..threads].iter().map(|&c| AtomicUsize::new(c)).collect();
            let done: Vec<AtomicUsize> = (0..threads).map(|_| AtomicUsize::new(0)).collect();
            // Steps chunk `c` of block `k`; returns the selected units it stepped.
            let run_chunk = |k: usize, c: usize| -> usize {
                // Counted even if a step panics, so that no owner waits forever to publish.
                let _done = OnDrop(|| {
                    done[k].fetch_add(1, Ordering::Release);
                });
                let mut guard = chunks[c].lock().unwrap_or_else(|e| e.into_inner());
                let (start, block) = &mut *guard;
                let start = *start;
                block
                    .iter_mut()
                    .enumerate()
                    .map(|(j, u)| usize::from(step(start + j, u)))
                    .sum()
            };
            // Claims and steps block `k`'s chunks until none is left; returns the units stepped.
            let drain = |k: usize| -> usize {
                let mut n = 0;
                loop {
                    let c = cursor[k].fetch_add(1, Ordering::Relaxed);
                    if c >= first[k + 1] {
                        return n;
                    }
                    n += run_chunk(k, c);
                }
            };
            let beside = Mutex::new(Some(beside));
            let row_taken = AtomicBool::new(false);
            let times = p.broadcast(|ctx| {
                let k = ctx.index();
                let start = Instant::now();
                // The last block holds the UGVs, which step faster than UAVs; the partition
                // adapts to whichever thread this lands on anyway.
                if k + 1 == threads {
                    // Set even if `beside` panics, so that no thread waits forever for it.
                    let _taken = OnDrop(|| row_taken.store(true, Ordering::Release));
                    if let Some(f) = beside.lock().unwrap_or_else(|e| e.into_inner()).take() {
                        f();
                    }
                }
                let beside_s = start.elapsed().as_secs_f64();
                let stepped = drain(k);
                let own = BlockTime {
                    seconds: start.elapsed().as_secs_f64(),
                    stepped,
                    beside: beside_s,
                };
                for d in 1..threads {
                    drain((k + d) % threads);
                }
                if publish {
                    // `beside` takes ~5 % of a block's time: this rarely waits.
                    while !row_taken.load(Ordering::Acquire) {
                        std::thread::yield_now();
                    }
                    // Whoever stepped the last chunks of this block finishes them first.
                    let chunks_k = first[k + 1] - first[k];
                    while done[k].load(Ordering::Acquire) < chunks_k {
                        std::hint::spin_loop();
                    }
                    for chunk in &chunks[first[k]..first[k + 1]] {
                        let guard = chunk.lock().unwrap_or_else(|e| e.into_inner());
                        let (start, block) = &*guard;
                        for (j, u) in block.iter().enumerate() {
                            if selected(*start + j) && u.step_result.is_none() {
                                u.publish(store);
                            }
                        }
                    }
                }
                own
            });
            // What each block took, had its owner stepped all of it at its own pace.
            let seconds: Vec<f64> = times
                .iter()
                .enumerate()
                .map(|(k, b)| {
                    let own = part.count(k, mask);
                    if b.stepped == 0 || b.stepped == own {
                        b.seconds
                    } else {
                        b.beside + (b.seconds - b.beside) * own as f64 / b.stepped as f64
                    }
                })
                .collect();
            part.rebalance(&seconds, mask);
            publish
        }
        _ => {
            beside();
            for (i, u) in units.iter_mut().enumerate() {
                step(i, u);
            }
            false
        }
    }
}

/// A job that keeps one worker of the pool spinning until released (or dropped). A worker
/// that went to sleep between two parallel stages costs tens of microseconds to wake on a
/// virtual machine (its vCPU is halted); spawned before a step's serial stages, this job
/// wakes a worker while the serial work runs, and the parallel stage then starts on a
/// thread that is awake.
pub(super) struct KeepAwake(std::sync::Arc<AtomicBool>);

impl KeepAwake {
    pub(super) fn spawn(pool: &rayon::ThreadPool) -> KeepAwake {
        let done = std::sync::Arc::new(AtomicBool::new(false));
        let flag = std::sync::Arc::clone(&done);
        pool.spawn(move || {
            // Bounded, should the parallel stage never come (the guard releases on every path).
            let start = std::time::Instant::now();
            while !flag.load(Ordering::Acquire) && start.elapsed() < std::time::Duration::from_millis(20) {
                std::hint::spin_loop();
            }
        });
        KeepAwake(done)
    }

    /// Lets the spinning job return: the parallel stage is next.
    pub(super) fn release(&self) {
        self.0.store(true, Ordering::Release);
    }
}

impl Drop for KeepAwake {
    fn drop(&mut self) {
        self.release();
    }
}
