//! The delay queue: a preallocated, fixed-capacity priority queue keyed by release time.
//!
//! Items live in a slab of `capacity` slots; a binary min-heap of small keys
//! `(release_ns, push order, slot)` orders them, so `pop_due` always yields the earliest due item
//! and items with equal release times come out in push order. An order-preserving link pushes
//! non-decreasing release times, so the queue behaves as a FIFO; a reordering link pushes some
//! earlier ones, which overtake. Nothing allocates after [`DelayQueue::with_capacity`]; a push
//! into a full queue is refused with [`QueueFull`].

use std::cmp::Ordering;

/// Queue slots needed to hold `max_delay_ms` of samples arriving at `input_rate_hz`, with a
/// margin (1/8 + 16) for input-rate wobble and late polling. Never panics: non-finite or
/// negative inputs count as 0; the result is at least 16.
pub fn capacity_for(max_delay_ms: f64, input_rate_hz: f64) -> usize {
    let ms = if max_delay_ms.is_finite() {
        max_delay_ms.max(0.0)
    } else {
        0.0
    };
    let hz = if input_rate_hz.is_finite() {
        input_rate_hz.max(0.0)
    } else {
        0.0
    };
    // Saturating float→int conversion.
    let in_flight = (ms * hz / 1000.0).ceil() as usize;
    let in_flight = in_flight.saturating_add(1);
    in_flight.saturating_add(in_flight / 8).saturating_add(16)
}

/// The queue was full; the item was not stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueFull;

impl std::fmt::Display for QueueFull {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("delay queue full")
    }
}

impl std::error::Error for QueueFull {}

/// An item with its schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry<T> {
    /// When it is due, caller's clock, ns.
    pub release_ns: u64,
    /// When it was pushed, caller's clock, ns.
    pub arrival_ns: u64,
    /// The item.
    pub item: T,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Key {
    release_ns: u64,
    order: u64,
    slot: u32,
}

impl Key {
    #[inline]
    fn before(&self, other: &Key) -> bool {
        (self.release_ns, self.order).cmp(&(other.release_ns, other.order)) == Ordering::Less
    }
}

/// Fixed-capacity queue of `(release_ns, arrival_ns, T)`, earliest release first.
#[derive(Debug, Clone)]
pub struct DelayQueue<T: Copy> {
    slots: Vec<Option<(u64, T)>>,
    free: Vec<u32>,
    heap: Vec<Key>,
    next_order: u64,
}

/// Largest supported capacity (slot indices are `u32`).
pub const MAX_CAPACITY: usize = 1 << 24;

impl<T: Copy> DelayQueue<T> {
    /// A queue holding up to `capacity` items (clamped to 1..=[`MAX_CAPACITY`]); all storage is
    /// allocated here.
    pub fn with_capacity(capacity: usize) -> Self {
        let cap = capacity.clamp(1, MAX_CAPACITY);
        let mut free = Vec::with_capacity(cap);
        // Reverse so slot 0 is used first (not required, just tidy).
        free.extend((0..cap as u32).rev());
        DelayQueue {
            slots: vec![None; cap],
            free,
            heap: Vec::with_capacity(cap),
            next_order: 0,
        }
    }

    /// Number of items the queue can hold.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Number of queued items.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// Whether nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Whether a push would be refused.
    pub fn is_full(&self) -> bool {
        self.free.is_empty()
    }

    /// Queues `item` for `release_ns`. Refused (nothing stored) when full. Never allocates.
    pub fn push(&mut self, release_ns: u64, arrival_ns: u64, item: T) -> Result<(), QueueFull> {
        let Some(slot) = self.free.pop() else {
            return Err(QueueFull);
        };
        match self.slots.get_mut(slot as usize) {
            Some(s) => *s = Some((arrival_ns, item)),
            None => return Err(QueueFull),
        }
        let key = Key {
            release_ns,
            order: self.next_order,
            slot,
        };
        self.next_order = self.next_order.wrapping_add(1);
        // `heap.len() < capacity` because a free slot existed: no reallocation.
        self.heap.push(key);
        self.sift_up(self.heap.len() - 1);
        Ok(())
    }

    /// Release time of the earliest item.
    pub fn peek_release_ns(&self) -> Option<u64> {
        self.heap.first().map(|k| k.release_ns)
    }

    /// Removes and returns the earliest item if it is due (`release_ns <= now_ns`).
    pub fn pop_due(&mut self, now_ns: u64) -> Option<Entry<T>> {
        match self.heap.first() {
            Some(k) if k.release_ns <= now_ns => self.pop(),
            _ => None,
        }
    }

    /// Removes and returns the earliest item, due or not.
    pub fn pop(&mut self) -> Option<Entry<T>> {
        let last = self.heap.len().checked_sub(1)?;
        self.heap.swap(0, last);
        let key = self.heap.pop()?;
        if !self.heap.is_empty() {
            self.sift_down(0);
        }
        let (arrival_ns, item) = self.slots.get_mut(key.slot as usize)?.take()?;
        // The slot came from `free`, so there is room: no reallocation.
        self.free.push(key.slot);
        Some(Entry {
            release_ns: key.release_ns,
            arrival_ns,
            item,
        })
    }

    /// Drops every queued item (no deallocation).
    pub fn clear(&mut self) {
        while self.pop().is_some() {}
    }

    fn sift_up(&mut self, mut i: usize) {
        while i > 0 {
            let parent = (i - 1) / 2;
            if self.heap[i].before(&self.heap[parent]) {
                self.heap.swap(i, parent);
                i = parent;
            } else {
                break;
            }
        }
    }

    fn sift_down(&mut self, mut i: usize) {
        let n = self.heap.len();
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let r = l + 1;
            let child = if r < n && self.heap[r].before(&self.heap[l]) {
                r
            } else {
                l
            };
            if self.heap[child].before(&self.heap[i]) {
                self.heap.swap(i, child);
                i = child;
            } else {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifo_for_equal_release_and_earliest_first() {
        let mut q = DelayQueue::with_capacity(8);
        q.push(10, 0, 'a').unwrap();
        q.push(5, 1, 'b').unwrap();
        q.push(10, 2, 'c').unwrap();
        q.push(7, 3, 'd').unwrap();
        assert_eq!(q.pop_due(4), None);
        let got: Vec<char> = std::iter::from_fn(|| q.pop_due(10))
            .map(|e| e.item)
            .collect();
        assert_eq!(got, vec!['b', 'd', 'a', 'c']);
        assert!(q.is_empty());
    }

    #[test]
    fn full_queue_refuses() {
        let mut q = DelayQueue::with_capacity(2);
        q.push(1, 0, 1u8).unwrap();
        q.push(2, 0, 2u8).unwrap();
        assert_eq!(q.push(3, 0, 3u8), Err(QueueFull));
        assert_eq!(q.pop().map(|e| e.item), Some(1));
        q.push(0, 0, 4u8).unwrap();
        assert_eq!(q.pop().map(|e| e.item), Some(4));
    }

    #[test]
    fn capacity_for_is_sane() {
        assert_eq!(capacity_for(0.0, 1000.0), 17);
        assert!(capacity_for(100.0, 1000.0) >= 101);
        assert_eq!(capacity_for(f64::NAN, f64::INFINITY), 17);
        assert!(capacity_for(f64::MAX, f64::MAX) > 0);
    }
}
