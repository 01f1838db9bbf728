//! A calendar (bucket) queue for event times (after Paul, J. Comput. Phys.
//! 221, 615 (2007)): time is cut into buckets of width `width`; the bucket
//! holding the present lives in a small binary heap, later buckets of the
//! current "year" (M buckets) are unsorted doubly linked lists, and events
//! beyond the year wait in an overflow list that is redistributed once per
//! year. Insertion and removal are O(1); only the few events of the current
//! bucket are ever compared, so the hot data stays in cache at any N.
//!
//! Every particle with a finite event time is stored exactly once; a
//! particle with nothing to do (at rest, nothing approaching) is absent.

const ABSENT: u32 = u32::MAX;
const OVERFLOW: u32 = u32::MAX - 1;
const HEAP: u32 = 1 << 31;
const NIL: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub struct EventQueue {
    /// Where particle i's event is: ABSENT, OVERFLOW, HEAP | index, or a bucket.
    loc: Vec<u32>,
    time: Vec<f64>,
    next: Vec<u32>,
    prev: Vec<u32>,
    bucket_head: Vec<u32>,
    overflow_head: u32,
    /// The current bucket's events, ordered by time.
    heap: Vec<(f64, u32)>,
    /// Start time of bucket 0 of year 0.
    base: f64,
    inv_width: f64,
    /// log2 of the number of buckets M.
    shift: u32,
    /// Absolute index of the current bucket.
    current: i64,
    /// Events in buckets (not heap, not overflow).
    in_buckets: usize,
    len: usize,
}

impl EventQueue {
    /// A queue for particles `0..n` starting at time `now`, with buckets of
    /// width `width` (about the mean time between two events of the system).
    pub fn new(n: usize, now: f64, width: f64) -> Self {
        let m = n.next_power_of_two().clamp(16, 1 << 26);
        let width = if width.is_finite() && width > 0.0 {
            width
        } else {
            1.0
        };
        Self {
            loc: vec![ABSENT; n],
            time: vec![f64::INFINITY; n],
            next: vec![NIL; n],
            prev: vec![NIL; n],
            bucket_head: vec![NIL; m],
            overflow_head: NIL,
            heap: Vec::with_capacity(64),
            base: now,
            inv_width: 1.0 / width,
            shift: m.trailing_zeros(),
            current: 0,
            in_buckets: 0,
            len: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline(always)]
    fn buckets(&self) -> i64 {
        1i64 << self.shift
    }

    #[inline(always)]
    fn bucket_index(&self, t: f64) -> i64 {
        let k = ((t - self.base) * self.inv_width).floor();
        if k < i64::MAX as f64 / 2.0 {
            k as i64
        } else {
            i64::MAX / 2
        }
    }

    /// The particle with the earliest event and its time.
    #[inline]
    pub fn top(&mut self) -> Option<(f64, usize)> {
        if self.len == 0 {
            return None;
        }
        while self.heap.is_empty() {
            self.advance_bucket();
        }
        let (t, i) = self.heap[0];
        Some((t, i as usize))
    }

    fn advance_bucket(&mut self) {
        if self.in_buckets == 0 {
            // Nothing left this year: jump straight to the earliest overflow event's year.
            let mut j = self.overflow_head;
            let mut tmin = f64::INFINITY;
            while j != NIL {
                tmin = tmin.min(self.time[j as usize]);
                j = self.next[j as usize];
            }
            let k = self.bucket_index(tmin).max(self.current + 1);
            self.current = k - 1;
            self.redistribute(k >> self.shift);
        }
        self.current += 1;
        let m = self.buckets();
        if self.current & (m - 1) == 0 {
            self.redistribute(self.current >> self.shift);
        }
        let b = (self.current & (m - 1)) as usize;
        let mut j = self.bucket_head[b];
        self.bucket_head[b] = NIL;
        while j != NIL {
            let ju = j as usize;
            let nx = self.next[ju];
            self.in_buckets -= 1;
            self.heap_push(ju);
            j = nx;
        }
    }

    /// Moves overflow events that fall in `year` into their buckets.
    fn redistribute(&mut self, year: i64) {
        let mut j = self.overflow_head;
        while j != NIL {
            let ju = j as usize;
            let nx = self.next[ju];
            let k = self.bucket_index(self.time[ju]);
            if k >> self.shift <= year {
                self.unlink_overflow(ju);
                self.place(ju);
            }
            j = nx;
        }
    }

    /// Sets particle `i`'s event time, inserting or removing (t = inf) as needed.
    #[inline]
    pub fn set(&mut self, i: usize, t: f64) {
        if self.loc[i] != ABSENT {
            self.remove(i);
        }
        if t == f64::INFINITY {
            return;
        }
        self.time[i] = t;
        self.len += 1;
        self.place(i);
    }

    #[inline]
    fn place(&mut self, i: usize) {
        let k = self.bucket_index(self.time[i]);
        if k <= self.current {
            self.heap_push(i);
        } else if k >> self.shift == self.current >> self.shift {
            let b = (k & (self.buckets() - 1)) as usize;
            let h = self.bucket_head[b];
            self.next[i] = h;
            self.prev[i] = NIL;
            if h != NIL {
                self.prev[h as usize] = i as u32;
            }
            self.bucket_head[b] = i as u32;
            self.loc[i] = b as u32;
            self.in_buckets += 1;
        } else {
            let h = self.overflow_head;
            self.next[i] = h;
            self.prev[i] = NIL;
            if h != NIL {
                self.prev[h as usize] = i as u32;
            }
            self.overflow_head = i as u32;
            self.loc[i] = OVERFLOW;
        }
    }

    #[inline]
    fn remove(&mut self, i: usize) {
        let l = self.loc[i];
        self.len -= 1;
        if l == OVERFLOW {
            self.unlink_overflow(i);
        } else if l & HEAP != 0 {
            self.heap_remove((l & !HEAP) as usize);
        } else {
            let (p, n) = (self.prev[i], self.next[i]);
            if p == NIL {
                self.bucket_head[l as usize] = n;
            } else {
                self.next[p as usize] = n;
            }
            if n != NIL {
                self.prev[n as usize] = p;
            }
            self.in_buckets -= 1;
        }
        self.loc[i] = ABSENT;
    }

    fn unlink_overflow(&mut self, i: usize) {
        let (p, n) = (self.prev[i], self.next[i]);
        if p == NIL {
            self.overflow_head = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NIL {
            self.prev[n as usize] = p;
        }
        self.loc[i] = ABSENT;
    }

    #[inline]
    fn heap_push(&mut self, i: usize) {
        let k = self.heap.len();
        self.heap.push((self.time[i], i as u32));
        self.sift_up(k);
    }

    fn heap_remove(&mut self, k: usize) {
        let last = self.heap.len() - 1;
        self.heap.swap(k, last);
        self.heap.pop();
        if k < self.heap.len() {
            self.loc[self.heap[k].1 as usize] = HEAP | k as u32;
            self.sift_down(k);
            self.sift_up(k);
        }
    }

    #[inline]
    fn sift_up(&mut self, mut k: usize) {
        let item = self.heap[k];
        while k > 0 {
            let parent = (k - 1) / 2;
            if self.heap[parent].0 <= item.0 {
                break;
            }
            self.heap[k] = self.heap[parent];
            self.loc[self.heap[k].1 as usize] = HEAP | k as u32;
            k = parent;
        }
        self.heap[k] = item;
        self.loc[item.1 as usize] = HEAP | k as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut k: usize) {
        let n = self.heap.len();
        let item = self.heap[k];
        loop {
            let l = 2 * k + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let c = if r < n && self.heap[r].0 < self.heap[l].0 {
                r
            } else {
                l
            };
            if self.heap[c].0 >= item.0 {
                break;
            }
            self.heap[k] = self.heap[c];
            self.loc[self.heap[k].1 as usize] = HEAP | k as u32;
            k = c;
        }
        self.heap[k] = item;
        self.loc[item.1 as usize] = HEAP | k as u32;
    }

    pub fn bytes_per_particle(&self) -> usize {
        let n = self.loc.len().max(1);
        (self.loc.capacity() * 4
            + self.time.capacity() * 8
            + self.next.capacity() * 4
            + self.prev.capacity() * 4
            + self.bucket_head.capacity() * 4
            + self.heap.capacity() * 16)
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
}
