//! A team of threads for the phases of one MPM step, which stay awake between phases.
//!
//! A step is a short sequence of parallel phases (clear, P2G in two colours, grid solve, G2P) a
//! few hundred microseconds each, with a little serial work between them. A general pool puts
//! an idle thread to sleep quickly and wakes it through the kernel; on this project's 2-core VM
//! each such sleep and wake costs 25-45 us, and with a dozen tasks per phase the last task
//! leaves a thread idle for about half a task. Both were measured at 8 % of a 2-thread step at
//! 204,800 points (the busy time of the tasks against the phases' wall time).
//!
//! So the team's helper threads wait for the next phase spinning (then yielding, then, after
//! [`PARK_AFTER`] without work, parked on a condition variable, so an idle model costs nothing),
//! and the calling thread works in the phase too. Tasks are claimed one at a time from a shared
//! counter, so a thread that finishes early takes the next task. Which thread runs a task never
//! changes a result: the tasks of a phase write disjoint data, and [`Team::map_reduce`] combines
//! the tasks' results in task order.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A helper without work for this long parks until the next phase.
pub const PARK_AFTER: Duration = Duration::from_millis(2);
/// A helper spins (rather than yields) for this long after a phase.
const SPIN_FOR: Duration = Duration::from_micros(100);

/// One phase: `count` tasks of `f`.
struct Job<'a> {
    f: &'a (dyn Fn(usize) + Sync),
    count: usize,
}

/// The phase protocol. The caller publishes the job and opens the phase; a helper that sees a
/// new phase enters it (`active += 1`) and works only if the phase is still open. The caller
/// works, waits until every task is `done`, closes the phase and waits until no helper is
/// `active`: so the job (on the caller's stack) outlives every use, and a helper that the
/// operating system has descheduled holds up a phase only if it holds one of its tasks.
struct Shared {
    /// Phase number; a helper looks at each new one.
    phase: AtomicUsize,
    /// The current phase's job, on the calling thread's stack while the phase runs.
    job: AtomicPtr<Job<'static>>,
    /// Next task to claim.
    next: AtomicUsize,
    /// Tasks finished in the current phase.
    done: AtomicUsize,
    /// The current phase takes no more helpers.
    closed: AtomicBool,
    /// Helpers inside the current phase.
    active: AtomicUsize,
    quit: AtomicBool,
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

impl Shared {
    /// Claims and runs tasks until none is left; a panicking task counts as done (its panic is
    /// kept for the caller).
    fn work(&self, job: &Job) {
        loop {
            let k = self.next.fetch_add(1, Ordering::Relaxed);
            if k >= job.count {
                break;
            }
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| (job.f)(k))) {
                self.keep_panic(p);
            }
            self.done.fetch_add(1, Ordering::Release);
        }
    }

    fn keep_panic(&self, p: Box<dyn Any + Send>) {
        let mut slot = self.panic.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_none() {
            *slot = Some(p);
        }
    }
}

/// The threads of a model: the caller of [`Team::for_each`] and `threads - 1` helpers.
/// `Send` but not `Sync`: one thread at a time drives a team, and a task (a `Sync` closure)
/// cannot reach its own team.
pub struct Team {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
    _not_sync: std::marker::PhantomData<std::cell::Cell<()>>,
}

impl Team {
    /// A team of `threads` (>= 2) threads, the caller included.
    pub fn new(threads: usize) -> std::io::Result<Team> {
        assert!(threads >= 2, "a team has at least 2 threads");
        let shared = Arc::new(Shared {
            phase: AtomicUsize::new(0),
            job: AtomicPtr::new(std::ptr::null_mut()),
            next: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            closed: AtomicBool::new(true),
            active: AtomicUsize::new(0),
            quit: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            panic: Mutex::new(None),
        });
        let mut team = Team {
            shared,
            helpers: Vec::with_capacity(threads - 1),
            _not_sync: std::marker::PhantomData,
        };
        for k in 1..threads {
            let s = Arc::clone(&team.shared);
            let h = std::thread::Builder::new()
                .name(format!("seaice-mpm-{k}"))
                .spawn(move || helper(&s))?;
            team.helpers.push(h);
        }
        Ok(team)
    }

    /// Threads in the team, the caller included.
    pub fn threads(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Runs `f(k)` for every `k < count` on the team; returns when all are done. A panic in a
    /// task is re-raised here, after every thread has left the phase. Not re-entrant: a task
    /// must not call into its own team. The tasks are handed out one at a time in increasing
    /// `k` (one shared counter), so a task may wait for a task of lower index, which has
    /// started (the ordered bands of the MPM step rely on this; chunked hand-out or work
    /// stealing would let them deadlock).
    pub fn for_each(&self, count: usize, f: &(dyn Fn(usize) + Sync)) {
        if count <= 1 {
            // nothing to share: no phase
            (0..count).for_each(f);
            return;
        }
        let s = &*self.shared;
        let job = Job { f, count };
        s.next.store(0, Ordering::Relaxed);
        s.done.store(0, Ordering::Relaxed);
        // SAFETY of the lifetime erasure: a helper touches the job only while `active`, inside
        // an open phase, and this function returns only after closing the phase and seeing no
        // helper active.
        s.job
            .store(&job as *const Job as *mut Job<'static>, Ordering::Relaxed);
        s.closed.store(false, Ordering::SeqCst);
        s.phase.fetch_add(1, Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        s.work(&job);
        wait_until(|| s.done.load(Ordering::Acquire) >= count);
        s.closed.store(true, Ordering::SeqCst);
        wait_until(|| s.active.load(Ordering::SeqCst) == 0);
        if let Some(p) = s.panic.lock().unwrap_or_else(|e| e.into_inner()).take() {
            resume_unwind(p);
        }
    }

    /// `f(0) ⊕ f(1) ⊕ ... ⊕ f(count - 1)` with `⊕ = merge`, folded from `id` in task order
    /// whichever thread ran each task.
    pub fn map_reduce<T: Send>(
        &self,
        count: usize,
        id: T,
        f: impl Fn(usize) -> T + Sync,
        merge: impl Fn(T, T) -> T,
    ) -> T {
        let slots: Vec<Slot<T>> = (0..count).map(|_| Slot(UnsafeCell::new(None))).collect();
        self.for_each(count, &|k| {
            let v = f(k);
            // SAFETY: task k alone writes slot k, and nothing reads the slots during the phase
            unsafe { *slots[k].0.get() = Some(v) };
        });
        slots
            .into_iter()
            .map(|s| s.0.into_inner().expect("every task ran"))
            .fold(id, merge)
    }
}

/// `f(k, chunk)` over the chunks of `len` items of `data` (the last may be shorter), on `team`
/// if given, else in order on the calling thread.
pub fn chunks_mut<T: Send>(
    team: Option<&Team>,
    data: &mut [T],
    len: usize,
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    let Some(team) = team else {
        data.chunks_mut(len).enumerate().for_each(|(k, c)| f(k, c));
        return;
    };
    let (n, p) = (data.len(), Ptr(data.as_mut_ptr()));
    team.for_each(n.div_ceil(len), &|k| {
        let lo = k * len;
        let p = p.get();
        // SAFETY: the chunks are disjoint and inside `data`, which this call borrows mutably
        f(k, unsafe {
            std::slice::from_raw_parts_mut(p.add(lo), len.min(n - lo))
        })
    });
}

/// `f(0) ⊕ ... ⊕ f(count - 1)` ([`Team::map_reduce`]) on `team` if given, else in order on the
/// calling thread.
pub fn map_reduce<T: Send>(
    team: Option<&Team>,
    count: usize,
    id: T,
    f: impl Fn(usize) -> T + Sync,
    merge: impl Fn(T, T) -> T,
) -> T {
    match team {
        Some(team) => team.map_reduce(count, id, f, merge),
        None => (0..count).map(f).fold(id, merge),
    }
}

/// A raw pointer that tasks may share: the caller keeps what the tasks reach through it
/// disjoint (chunks of a slice, the bands of one colour, the points of one piece).
pub(crate) struct Ptr<T>(pub(crate) *mut T);
impl<T> Clone for Ptr<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Ptr<T> {}
// SAFETY: see the type's contract
unsafe impl<T> Send for Ptr<T> {}
unsafe impl<T> Sync for Ptr<T> {}
impl<T> Ptr<T> {
    #[inline(always)]
    pub(crate) fn get(self) -> *mut T {
        self.0
    }
}

struct Slot<T>(UnsafeCell<Option<T>>);
// SAFETY: see `map_reduce`: each slot is written by one task, read after the phase
unsafe impl<T: Send> Sync for Slot<T> {}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.quit.store(true, Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({} threads)", self.threads())
    }
}

/// Spins, then yields, until `ready`.
pub(crate) fn wait_until(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < 1 << 12 {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

/// A helper's loop: wait for a new phase (spin, yield, park), enter it, work if it is open.
fn helper(s: &Shared) {
    let mut seen = 0;
    loop {
        let t0 = Instant::now();
        let mut k = 0u32;
        loop {
            if s.quit.load(Ordering::Relaxed) {
                return;
            }
            if s.phase.load(Ordering::Acquire) != seen {
                break;
            }
            k = k.wrapping_add(1);
            if !k.is_multiple_of(64) {
                std::hint::spin_loop();
                continue;
            }
            let idle = t0.elapsed();
            if idle < SPIN_FOR {
                continue;
            }
            if idle < PARK_AFTER {
                std::thread::yield_now();
                continue;
            }
            let mut g = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.sleepers.fetch_add(1, Ordering::SeqCst);
            while s.phase.load(Ordering::SeqCst) == seen && !s.quit.load(Ordering::SeqCst) {
                g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
            }
            s.sleepers.fetch_sub(1, Ordering::SeqCst);
            drop(g);
        }
        s.active.fetch_add(1, Ordering::SeqCst);
        // the phase cannot change while this helper is active: the caller waits for it
        seen = s.phase.load(Ordering::SeqCst);
        if !s.closed.load(Ordering::SeqCst) {
            // SAFETY: the phase is open and this helper active: the caller keeps the job alive
            let job = unsafe { &*s.job.load(Ordering::Acquire) };
            s.work(job);
        }
        s.active.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_task_runs_once_and_results_fold_in_task_order() {
        let team = Team::new(2).unwrap();
        for count in [0usize, 1, 2, 7, 300] {
            let hits: Vec<AtomicUsize> = (0..count).map(|_| AtomicUsize::new(0)).collect();
            team.for_each(count, &|k| {
                hits[k].fetch_add(1, Ordering::Relaxed);
            });
            assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
            // a non-commutative fold: the task order is kept
            let s = team.map_reduce(count, String::new(), |k| format!("{k},"), |a, b| a + &b);
            let want: String = (0..count).map(|k| format!("{k},")).collect();
            assert_eq!(s, want);
        }
    }

    #[test]
    fn a_panicking_task_is_re_raised_and_the_team_still_works() {
        let team = Team::new(3).unwrap();
        // several tasks panic, on whichever threads: one panic is re-raised, and none is left
        // over for the next phase
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.for_each(50, &|k| {
                std::thread::sleep(Duration::from_micros(50));
                if k % 7 == 3 {
                    panic!("task {k}");
                }
            })
        }));
        assert!(r.is_err());
        let n = AtomicUsize::new(0);
        team.for_each(10, &|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(n.load(Ordering::Relaxed), 10);
    }

    #[test]
    fn a_parked_helper_wakes_for_the_next_phase() {
        let team = Team::new(2).unwrap();
        team.for_each(4, &|_| {});
        // the helper parks PARK_AFTER after the phase (later on a loaded machine)
        let t0 = Instant::now();
        while team.shared.sleepers.load(Ordering::SeqCst) == 0 {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "the helper never parked"
            );
            std::thread::sleep(PARK_AFTER);
        }
        let seen = Mutex::new(std::collections::HashSet::new());
        // each task waits (up to a deadline) until both threads have run one: only a helper
        // that woke lets the phase end early
        let t0 = Instant::now();
        team.for_each(8, &|_| {
            seen.lock().unwrap().insert(std::thread::current().id());
            while seen.lock().unwrap().len() < 2 && t0.elapsed() < Duration::from_secs(20) {
                std::thread::sleep(Duration::from_micros(100));
            }
        });
        assert_eq!(
            seen.lock().unwrap().len(),
            2,
            "the parked helper did not wake"
        );
    }
}
