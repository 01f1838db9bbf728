//! A calendar (bucket) queue for event times, after Paul, J. Comput. Phys.
//! 221, 615 (2007): time is cut into buckets; the bucket holding the
//! present is ordered, later buckets are unsorted, and events beyond the
//! buckets' window wait in an overflow list.
//!
//! Changed from Paul's doubly linked lists with one `next`/`prev` per
//! particle, where every insertion and removal touched the entries of two or
//! three other particles, i.e. random memory (cache misses) at large N:
//!
//! * **Lazy deletion.** An entry is `(time, particle, stamp)` packed in one
//!   `u128`; each particle keeps only the stamp of its live entry (4 bytes),
//!   stamps being drawn from one counter. `set` writes the new stamp and
//!   pushes a new entry; the old entry dies without being touched (no other
//!   per-particle memory is read: the stamp, 0 without an entry, also keeps
//!   `len`). Dead entries are
//!   dropped when their bucket becomes current, or by an amortised
//!   compaction once they outnumber the live ones (memory stays bounded).
//! * **Batched validation.** When a bucket becomes current, all its entries
//!   are checked against the stamps in one branch-free pass, whose
//!   independent loads overlap in memory; after that only entries of
//!   particles `set` since then can be dead, and a small bit filter of those
//!   particles spares `top` the stamp lookup (a likely cache miss) of
//!   almost every event.
//! * **Few, large buckets** (M <= `MAX_BUCKETS`, from about
//!   `MIN_PER_BUCKET` to a few thousand events each; Paul's had about
//!   two), stored as linked chunks of `CHUNK` contiguous
//!   entries from one pool: a push writes to its bucket's last chunk, whose
//!   cache line is usually hot, and memory follows the number of entries,
//!   not the peak of every bucket.
//! * **A rolling window** of M buckets (`current <= k < current + M`)
//!   spanning about `WINDOW_LEADS` mean lead times, instead of fixed years;
//!   the overflow is scanned every M/2 buckets.
//! * **The current bucket** is sorted once when it becomes current and
//!   popped from the end; events predicted inside it go to a small binary
//!   heap beside it. Bucket indices are a saturating cast, not `floor`.
//!
//! Order: smallest time first, ties by smallest particle index (the packed
//! key), so the sequence of events depends only on the live `(time,
//! particle)` pairs, not on the queue's history, memory addresses or
//! threads. Each particle has at most one live event; a particle with
//! nothing to do (at rest, nothing approaching) is absent.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// At most this many buckets (their headers and last chunks stay in cache).
const MAX_BUCKETS: usize = 2048;
/// At least about this many events per bucket at the front.
const MIN_PER_BUCKET: usize = 128;
/// The buckets' window spans about this many mean lead times.
const WINDOW_LEADS: usize = 4;
/// Entries per pool chunk.
const CHUNK: usize = 16;
const NIL: u32 = u32::MAX;
/// Bucket indices are clamped here (far-future times).
const K_MAX: u64 = 1 << 62;
/// Never a stored entry (its time bits would be a NaN).
const NONE: u128 = u128::MAX;

/// A bucket: a stack of pool chunks, `head` the one being filled.
#[derive(Clone, Copy, Debug)]
struct Bucket {
    head: u32,
    fill: u32,
}

const EMPTY: Bucket = Bucket {
    head: NIL,
    fill: CHUNK as u32,
};

#[derive(Clone, Debug)]
pub struct EventQueue {
    /// Per particle: the stamp of its live entry, 0 if it has none.
    stamp: Vec<u32>,
    next_stamp: u32,
    /// When `next_stamp` reaches this, live entries are renumbered.
    stamp_limit: u32,
    /// The current bucket's entries, sorted descending (top at the end).
    cur: Vec<u128>,
    /// Entries inserted into the current bucket after it was sorted.
    soon: BinaryHeap<Reverse<u128>>,
    /// Bit `i & filter_mask` is set when particle `i` was set since the
    /// current bucket was drained: entries in `cur`/`soon` are live unless
    /// their particle's bit is set (then the stamp decides).
    touched: Vec<u64>,
    filter_mask: usize,
    buckets: Vec<Bucket>,
    /// Chunks of `CHUNK` entries each.
    pool: Vec<u128>,
    /// Per chunk: the next (older) chunk of its bucket, or of the free list.
    chunk_next: Vec<u32>,
    free: u32,
    overflow: Vec<u128>,
    /// Start time of bucket 0.
    base: f64,
    inv_width: f64,
    /// M - 1 (M, the number of buckets, a power of two).
    mask: u64,
    /// Absolute index of the current bucket.
    current: u64,
    /// The overflow is scanned again once `current` reaches this.
    next_scan: u64,
    /// Entries (live or dead) in buckets.
    in_buckets: usize,
    /// Overflow entries after its last compaction.
    overflow_mark: usize,
    len: usize,
}

#[inline(always)]
fn order_bits(t: f64) -> u64 {
    let b = t.to_bits();
    if b >> 63 == 0 {
        b | 1 << 63
    } else {
        !b
    }
}

#[inline(always)]
fn time_of(e: u128) -> f64 {
    let k = (e >> 64) as u64;
    f64::from_bits(if k >> 63 != 0 { k & !(1 << 63) } else { !k })
}

#[inline(always)]
fn particle_of(e: u128) -> usize {
    (e >> 32) as u32 as usize
}

#[inline(always)]
fn stamp_of(e: u128) -> u32 {
    e as u32
}

#[inline(always)]
fn with_stamp(e: u128, s: u32) -> u128 {
    e & !(u32::MAX as u128) | s as u128
}

impl EventQueue {
    /// A queue for particles `0..n` starting at time `now`; `width` is about
    /// two mean times between events of the whole system (so that a
    /// particle's next event is typically `n * width / 2` ahead). The
    /// buckets are made wider so that M of them span `WINDOW_LEADS` such
    /// lead times with at least `MIN_PER_BUCKET` events each.
    pub fn new(n: usize, now: f64, width: f64) -> Self {
        let width = if width.is_finite() && width > 0.0 {
            width
        } else {
            1.0
        };
        let m = ((WINDOW_LEADS * n / MIN_PER_BUCKET + 1).next_power_of_two() / 2)
            .clamp(16, MAX_BUCKETS);
        let per_bucket = ((WINDOW_LEADS * n) as f64 / m as f64).max(1.0);
        let width = width * (per_bucket / 2.0);
        // About 1.5 sets per event: 16 bits per set keeps false hits rare.
        let filter_bits = (24.0 * per_bucket).max(1024.0).min((1 << 20) as f64) as usize;
        let filter_bits = filter_bits.next_power_of_two();
        let chunks = (n * 5 / 4).div_ceil(CHUNK) + m / 2;
        Self {
            stamp: vec![0; n],
            next_stamp: 1,
            stamp_limit: u32::MAX,
            cur: Vec::with_capacity(2 * per_bucket as usize),
            soon: BinaryHeap::new(),
            touched: vec![0; filter_bits / 64],
            filter_mask: filter_bits - 1,
            buckets: vec![EMPTY; m],
            pool: Vec::with_capacity(chunks * CHUNK),
            chunk_next: Vec::with_capacity(chunks),
            free: NIL,
            overflow: Vec::new(),
            base: now,
            inv_width: 1.0 / width,
            mask: m as u64 - 1,
            current: 0,
            next_scan: m as u64 / 2,
            in_buckets: 0,
            overflow_mark: 0,
            len: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Entries stored, live or dead (diagnostics; `len()` are live).
    pub fn entries(&self) -> usize {
        self.cur.len() + self.soon.len() + self.in_buckets + self.overflow.len()
    }

    /// Monotone in `t`; times before `base` land in bucket 0.
    #[inline(always)]
    fn bucket_index(&self, t: f64) -> u64 {
        // Saturating cast: negative -> 0, huge -> u64::MAX.
        (((t - self.base) * self.inv_width) as u64).min(K_MAX)
    }

    #[inline(always)]
    fn touched(&self, i: usize) -> bool {
        let b = i & self.filter_mask;
        self.touched[b / 64] >> (b % 64) & 1 != 0
    }

    #[inline(always)]
    fn is_live(&self, e: u128) -> bool {
        self.stamp[particle_of(e)] == stamp_of(e)
    }

    /// The particle with the earliest event and its time.
    #[inline]
    pub fn top(&mut self) -> Option<(f64, usize)> {
        loop {
            let c = self.cur.last().copied().unwrap_or(NONE);
            let s = self.soon.peek().map_or(NONE, |r| r.0);
            let e = c.min(s);
            if e == NONE {
                if self.len == 0 {
                    return None;
                }
                self.advance_bucket();
                continue;
            }
            if !self.touched(particle_of(e)) || self.is_live(e) {
                return Some((time_of(e), particle_of(e)));
            }
            if c < s {
                self.cur.pop();
            } else {
                self.soon.pop();
            }
        }
    }

    /// The particle of the `k`-th entry after the top of the current
    /// bucket (`k = 0`: the top itself, unless the small heap holds an
    /// earlier one), if any. The entry may be dead and later events may
    /// still come before it: a guess of what comes next, for prefetching.
    #[inline(always)]
    pub fn upcoming(&self, k: usize) -> Option<usize> {
        let n = self.cur.len();
        (k < n).then(|| particle_of(self.cur[n - 1 - k]))
    }

    /// Sets particle `i`'s event time, inserting or removing (t = inf) as needed.
    #[inline]
    pub fn set(&mut self, i: usize, t: f64) {
        debug_assert!(!t.is_nan());
        let b = i & self.filter_mask;
        self.touched[b / 64] |= 1 << (b % 64);
        // The common case: `i` is the event just handled (any entry of `i`
        // may go: the live one is being replaced).
        if self.cur.last().is_some_and(|&e| particle_of(e) == i) {
            self.cur.pop();
        } else if self.soon.peek().is_some_and(|r| particle_of(r.0) == i) {
            self.soon.pop();
        }
        self.len -= usize::from(self.stamp[i] != 0);
        if t == f64::INFINITY {
            self.stamp[i] = 0;
            return;
        }
        self.len += 1;
        if self.next_stamp >= self.stamp_limit {
            self.renumber();
        }
        let s = self.next_stamp;
        self.next_stamp += 1;
        self.stamp[i] = s;
        let e = (order_bits(t) as u128) << 64 | (i as u128) << 32 | s as u128;
        let k = self.bucket_index(t);
        if k <= self.current {
            self.soon.push(Reverse(e));
        } else if k <= self.current + self.mask {
            self.push_bucket((k & self.mask) as usize, e);
        } else {
            self.overflow.push(e);
            if self.overflow.len() > 2 * self.overflow_mark + 1024 {
                self.compact_overflow();
            }
        }
        if self.entries() > 2 * self.len + CHUNK * self.buckets.len() + 1024 {
            self.compact();
        }
    }

    #[inline(always)]
    fn push_bucket(&mut self, b: usize, e: u128) {
        let mut h = self.buckets[b];
        if h.fill as usize == CHUNK {
            let c = self.new_chunk();
            self.chunk_next[c as usize] = h.head;
            h = Bucket { head: c, fill: 0 };
        }
        self.pool[h.head as usize * CHUNK + h.fill as usize] = e;
        h.fill += 1;
        self.buckets[b] = h;
        self.in_buckets += 1;
    }

    fn new_chunk(&mut self) -> u32 {
        if self.free != NIL {
            let c = self.free;
            self.free = self.chunk_next[c as usize];
            return c;
        }
        let c = self.chunk_next.len();
        if self.pool.len() == self.pool.capacity() {
            // Grow by an eighth, not double: the pool is most of the memory.
            self.pool
                .reserve_exact((self.pool.len() / 8).max(64 * CHUNK));
            self.chunk_next
                .reserve_exact(self.pool.capacity() / CHUNK - self.chunk_next.len());
        }
        self.pool.resize(self.pool.len() + CHUNK, 0);
        self.chunk_next.push(NIL);
        c as u32
    }

    /// Moves bucket `b`'s entries to `out` (unordered), freeing its chunks.
    fn drain_bucket(&mut self, b: usize, out: &mut Vec<u128>) {
        let h = self.buckets[b];
        self.buckets[b] = EMPTY;
        let (mut c, mut n) = (h.head, h.fill as usize);
        while c != NIL {
            let at = c as usize * CHUNK;
            out.extend_from_slice(&self.pool[at..at + n]);
            self.in_buckets -= n;
            let next = self.chunk_next[c as usize];
            self.chunk_next[c as usize] = self.free;
            self.free = c;
            c = next;
            n = CHUNK;
        }
    }

    /// Makes the next bucket current (called with `cur` and `soon` empty).
    fn advance_bucket(&mut self) {
        debug_assert!(self.cur.is_empty() && self.soon.is_empty());
        self.current += 1;
        if self.in_buckets == 0 {
            // Nothing in the window: jump to the earliest overflow event.
            let kmin = self
                .overflow
                .iter()
                .map(|&e| self.bucket_index(time_of(e)))
                .min()
                .unwrap_or(self.current);
            self.current = self.current.max(kmin);
            self.scan_overflow();
        } else if self.current >= self.next_scan {
            self.scan_overflow();
        }
        let mut cur = std::mem::take(&mut self.cur);
        self.drain_bucket((self.current & self.mask) as usize, &mut cur);
        // Drop dead entries in one pass of independent loads (they overlap
        // in memory), branch-free; then nothing in `cur` is dead until set.
        let mut w = 0;
        for r in 0..cur.len() {
            let e = cur[r];
            cur[w] = e;
            w += usize::from(self.is_live(e));
        }
        cur.truncate(w);
        cur.sort_unstable_by(|a, b| b.cmp(a));
        self.cur = cur;
        self.touched.fill(0);
    }

    /// Moves the overflow entries that now fall in the window into buckets
    /// (those of the current bucket into `cur`, before it is validated).
    /// Every overflow entry had k >= current + M when pushed, and the scan
    /// is repeated before `current` advances M/2 buckets, so each one is in
    /// its bucket before that bucket becomes current.
    fn scan_overflow(&mut self) {
        let mut of = std::mem::take(&mut self.overflow);
        of.retain(|&e| {
            let k = self.bucket_index(time_of(e));
            if k <= self.current {
                self.cur.push(e);
            } else if k <= self.current + self.mask {
                self.push_bucket((k & self.mask) as usize, e);
            } else {
                return true;
            }
            false
        });
        self.overflow = of;
        self.overflow_mark = self.overflow_mark.min(self.overflow.len());
        self.next_scan = self.current + self.buckets.len() as u64 / 2;
    }

    /// Drops the overflow's dead entries (amortised: it doubled since).
    fn compact_overflow(&mut self) {
        let mut of = std::mem::take(&mut self.overflow);
        of.retain(|&e| self.is_live(e));
        self.overflow = of;
        self.overflow_mark = self.overflow.len();
    }

    /// Drops every dead entry (amortised: dead entries outnumber live ones).
    fn compact(&mut self) {
        let mut cur = std::mem::take(&mut self.cur);
        cur.retain(|&e| self.is_live(e));
        self.cur = cur;
        let mut soon = std::mem::take(&mut self.soon).into_vec();
        soon.retain(|r| self.is_live(r.0));
        self.soon = soon.into();
        self.compact_overflow();
        let mut tmp = Vec::new();
        for b in 0..self.buckets.len() {
            if self.buckets[b].head == NIL {
                continue;
            }
            tmp.clear();
            self.drain_bucket(b, &mut tmp);
            for &e in &tmp {
                if self.is_live(e) {
                    self.push_bucket(b, e);
                }
            }
        }
    }

    /// Drops dead entries and gives every live entry stamp 1, so that the
    /// counter can start again without meeting an old stamp.
    fn renumber(&mut self) {
        self.compact();
        for s in self.stamp.iter_mut() {
            *s = u32::from(*s != 0);
        }
        // Only one entry per particle is left, so the order is unchanged.
        self.cur.iter_mut().for_each(|e| *e = with_stamp(*e, 1));
        self.overflow
            .iter_mut()
            .for_each(|e| *e = with_stamp(*e, 1));
        let soon: Vec<_> = std::mem::take(&mut self.soon)
            .into_vec()
            .into_iter()
            .map(|r| Reverse(with_stamp(r.0, 1)))
            .collect();
        self.soon = soon.into();
        // Free chunks and unfilled slots are rewritten too: harmless.
        self.pool.iter_mut().for_each(|e| *e = with_stamp(*e, 1));
        self.next_stamp = 2;
    }

    pub fn bytes_per_particle(&self) -> usize {
        let n = self.stamp.len().max(1);
        (self.stamp.capacity() * 4
            + self.cur.capacity() * 16
            + self.soon.capacity() * 16
            + self.touched.capacity() * 8
            + self.buckets.capacity() * 8
            + self.pool.capacity() * 16
            + self.chunk_next.capacity() * 4
            + self.overflow.capacity() * 16)
            / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Stream;

    /// Random inserts, updates and removals, checked against a sorted reference.
    #[test]
    fn agrees_with_a_sorted_reference() {
        let n = 300;
        let mut q = EventQueue::new(n, 0.0, 0.01);
        let mut reference = vec![f64::INFINITY; n];
        let mut rng = Stream::new(9);
        let mut now = 0.0;
        for step in 0..20_000 {
            let i = rng.below(n);
            let t = if rng.uniform() < 0.1 {
                f64::INFINITY
            } else if rng.uniform() < 0.05 {
                now + 1e3 * rng.uniform() // far future: overflow
            } else {
                now + rng.uniform() * 2.0
            };
            q.set(i, t);
            reference[i] = t;
            if step % 3 == 0 {
                let best = reference
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.is_finite())
                    .min_by(|a, b| a.1.partial_cmp(b.1).unwrap());
                match (q.top(), best) {
                    (Some((tq, iq)), Some((ib, tb))) => {
                        assert_eq!(tq, *tb);
                        assert_eq!(reference[iq], tq, "queue returned {iq}, reference {ib}");
                        now = tq;
                        // Consume it, as the event loop would.
                        let nt = now + rng.uniform();
                        q.set(iq, nt);
                        reference[iq] = nt;
                    }
                    (None, None) => {}
                    (a, b) => panic!("queue {a:?} vs reference {b:?}"),
                }
            }
        }
        assert_eq!(q.len(), reference.iter().filter(|t| t.is_finite()).count());
    }

    /// Lazy deletion, compaction, stamp renumbering and far-future
    /// (overflow) events: many updates of few particles, times spread from
    /// the current bucket to far beyond the window, against a reference.
    #[test]
    fn lazy_deletion_compaction_and_overflow() {
        let n = 1000;
        let width = 0.01;
        let mut q = EventQueue::new(n, 5.0, width);
        q.stamp_limit = 20_000; // renumber a few times
        let mut reference = vec![f64::INFINITY; n];
        let mut rng = Stream::new(11);
        let mut now = 5.0;
        let (mut compared, mut far) = (0, 0);
        let bound = |q: &EventQueue| 2 * q.len() + CHUNK * q.buckets.len() + 1024 + 64;
        for step in 0..200_000 {
            // A few particles get most updates: their old entries die.
            let i = if rng.uniform() < 0.5 {
                rng.below(20)
            } else {
                rng.below(n)
            };
            let u = rng.uniform();
            let t = if u < 0.05 {
                f64::INFINITY
            } else if u < 0.10 {
                far += 1;
                now + 1e6 * width * rng.uniform() // far beyond the window
            } else if u < 0.12 {
                now + 1e-3 * width * rng.uniform() // inside the current bucket
            } else if u < 0.13 {
                now - 1e-12 // round-off: slightly in the past
            } else {
                now + 3.0 * n as f64 * width * rng.uniform()
            };
            q.set(i, t);
            reference[i] = t;
            assert!(
                q.entries() <= bound(&q),
                "step {step}: {} entries",
                q.entries()
            );
            // A burst of updates without events: dead entries pile up.
            let burst = (100_000..120_000).contains(&step);
            if step % 2 == 0 && !burst {
                let best = reference
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.is_finite())
                    .min_by(|a, b| a.1.partial_cmp(b.1).unwrap().then(a.0.cmp(&b.0)));
                match (q.top(), best) {
                    (Some((tq, iq)), Some((ib, &tb))) => {
                        assert_eq!((tq, iq), (tb, ib), "step {step}");
                        compared += 1;
                        now = tq;
                        if rng.uniform() < 0.3 {
                            q.set(iq, f64::INFINITY);
                            reference[iq] = f64::INFINITY;
                        }
                    }
                    (None, None) => {}
                    (a, b) => panic!("queue {a:?} vs reference {b:?}"),
                }
            }
            assert_eq!(q.len(), reference.iter().filter(|t| t.is_finite()).count());
        }
        assert!(compared > 80_000 && far > 5_000);
        // Drain: only far-future events are left after removing the rest.
        for i in 0..n {
            if reference[i] < now + 1e4 * width {
                q.set(i, f64::INFINITY);
                reference[i] = f64::INFINITY;
            }
        }
        let mut order: Vec<(f64, usize)> = reference
            .iter()
            .enumerate()
            .filter(|(_, t)| t.is_finite())
            .map(|(i, &t)| (t, i))
            .collect();
        order.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert!(order.len() > 10);
        for &(t, i) in &order {
            assert_eq!(q.top(), Some((t, i)));
            q.set(i, f64::INFINITY);
        }
        assert_eq!(q.top(), None);
        assert!(q.is_empty());
    }

    /// Equal times come out by particle index, whatever the insertion order.
    #[test]
    fn ties_by_particle_index() {
        for forward in [true, false] {
            let mut q = EventQueue::new(64, 0.0, 0.1);
            let ids: Vec<usize> = if forward {
                (0..64).collect()
            } else {
                (0..64).rev().collect()
            };
            for &i in &ids {
                q.set(i, if i % 2 == 0 { 1.0 } else { 0.5 });
            }
            let mut got = vec![];
            while let Some((t, i)) = q.top() {
                got.push((t, i));
                q.set(i, f64::INFINITY);
            }
            let want: Vec<(f64, usize)> = (1..64)
                .step_by(2)
                .map(|i| (0.5, i))
                .chain((0..64).step_by(2).map(|i| (1.0, i)))
                .collect();
            assert_eq!(got, want);
        }
    }
}
