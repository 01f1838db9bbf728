//! An indexed binary min-heap over particles keyed by their next event time.
//! Every particle with a finite event time is in the heap exactly once; a
//! particle at rest with nothing to hit is absent (it costs nothing).
//! O(log N) update; entries keep the key next to the index so comparisons
//! stay in the heap's own cache lines.

const ABSENT: u32 = u32::MAX;

#[derive(Clone, Debug, Default)]
pub struct EventQueue {
    heap: Vec<(f64, u32)>,
    slot: Vec<u32>,
}

impl EventQueue {
    pub fn new(n: usize) -> Self {
        Self {
            heap: Vec::with_capacity(n),
            slot: vec![ABSENT; n],
        }
    }

    pub fn len(&self) -> usize {
        self.heap.len()
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// The particle with the earliest event and its time.
    #[inline(always)]
    pub fn top(&self) -> Option<(f64, usize)> {
        self.heap.first().map(|&(t, i)| (t, i as usize))
    }

    /// Sets particle `i`'s key to `t`, inserting or removing (t = inf) as needed.
    #[inline]
    pub fn set(&mut self, i: usize, t: f64) {
        let s = self.slot[i];
        if t == f64::INFINITY {
            if s != ABSENT {
                self.remove_at(s as usize);
            }
            return;
        }
        if s == ABSENT {
            let k = self.heap.len();
            self.heap.push((t, i as u32));
            self.slot[i] = k as u32;
            self.sift_up(k);
        } else {
            let k = s as usize;
            let old = self.heap[k].0;
            self.heap[k].0 = t;
            if t < old {
                self.sift_up(k);
            } else {
                self.sift_down(k);
            }
        }
    }

    /// Subtracts `dt` from every key (time-origin shift; order is unchanged).
    pub fn shift(&mut self, dt: f64) {
        for e in &mut self.heap {
            e.0 -= dt;
        }
    }

    fn remove_at(&mut self, k: usize) {
        let last = self.heap.len() - 1;
        let removed = self.heap[k].1 as usize;
        self.heap.swap(k, last);
        self.heap.pop();
        self.slot[removed] = ABSENT;
        if k < self.heap.len() {
            self.slot[self.heap[k].1 as usize] = k as u32;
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
            self.slot[self.heap[k].1 as usize] = k as u32;
            k = parent;
        }
        self.heap[k] = item;
        self.slot[item.1 as usize] = k as u32;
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
            self.slot[self.heap[k].1 as usize] = k as u32;
            k = c;
        }
        self.heap[k] = item;
        self.slot[item.1 as usize] = k as u32;
    }

    pub fn bytes_per_particle(&self) -> usize {
        let n = self.slot.len().max(1);
        (self.heap.capacity() * 16 + self.slot.capacity() * 4) / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_time_order_with_updates() {
        let mut q = EventQueue::new(6);
        for (i, t) in [5.0, 3.0, 8.0, 1.0, 9.0, 2.0].into_iter().enumerate() {
            q.set(i, t);
        }
        q.set(2, 0.5); // decrease
        q.set(3, 7.0); // increase
        q.set(4, f64::INFINITY); // remove
        let mut order = vec![];
        while let Some((_, i)) = q.top() {
            order.push(i);
            q.set(i, f64::INFINITY);
        }
        assert_eq!(order, vec![2, 5, 1, 0, 3]);
    }
}
