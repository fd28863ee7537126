//! A memo keyed by exact keys (`Vec<u64>`, never a hash of them: a hit is always the same
//! analysis) with a bound on the bytes it holds. When an insertion would exceed the bound the
//! memo is emptied first, so memory stays bounded whatever the run's length or the swarm's
//! size (the keys of a 12-UAV baseline are kilobytes long).

use std::collections::HashMap;

/// A byte-bounded memo.
#[derive(Debug)]
pub struct BoundedCache<V> {
    map: HashMap<Vec<u64>, V>,
    bytes: usize,
    limit: usize,
}

impl<V> BoundedCache<V> {
    /// An empty memo that holds at most about `limit` bytes of keys and values.
    pub fn new(limit: usize) -> Self {
        Self {
            map: HashMap::new(),
            bytes: 0,
            limit,
        }
    }

    /// The value stored under `key`.
    pub fn get(&self, key: &[u64]) -> Option<&V> {
        self.map.get(key)
    }

    /// Stores `value` (whose heap and inline size is `value_bytes`) under `key`; an entry
    /// larger than the whole bound is not stored.
    pub fn insert(&mut self, key: Vec<u64>, value: V, value_bytes: usize) {
        let size = entry_bytes(&key, value_bytes);
        if size > self.limit {
            return;
        }
        if self.bytes + size > self.limit {
            self.clear();
        }
        if self.map.insert(key, value).is_none() {
            self.bytes += size;
        }
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.map.clear();
        self.bytes = 0;
    }

    /// Bytes held (keys, values and the map's per-entry overhead), as accounted.
    #[cfg(test)]
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// Number of entries.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether the memo is empty.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

/// The accounted size of one entry: key words, value, and the map's slot.
fn entry_bytes(key: &[u64], value_bytes: usize) -> usize {
    const SLOT: usize = 64;
    key.len() * 8 + value_bytes + SLOT
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_what_fits_and_empties_before_overflowing() {
        // Each entry: 2 words (16) + 100 + 64 = 180 bytes; the bound holds 5 of them.
        let mut c = BoundedCache::new(900);
        for k in 0..5u64 {
            c.insert(vec![k, k], k, 100);
        }
        assert_eq!(c.len(), 5);
        assert_eq!(c.bytes(), 900);
        assert_eq!(c.get(&[3, 3]), Some(&3));
        // The sixth does not fit: the memo is emptied, then holds only the newcomer.
        c.insert(vec![9, 9], 9, 100);
        assert_eq!(c.len(), 1);
        assert_eq!(c.bytes(), 180);
        assert_eq!(c.get(&[3, 3]), None);
        assert_eq!(c.get(&[9, 9]), Some(&9));
    }

    #[test]
    fn replacing_a_key_does_not_count_twice_and_oversized_entries_are_skipped() {
        let mut c = BoundedCache::new(500);
        c.insert(vec![1], 1, 10);
        c.insert(vec![1], 2, 10);
        assert_eq!((c.len(), c.bytes(), c.get(&[1])), (1, 82, Some(&2)));
        c.insert(vec![2], 3, 10_000);
        assert_eq!(c.get(&[2]), None);
        assert_eq!(c.len(), 1);
        c.clear();
        assert!(c.is_empty());
        assert_eq!(c.bytes(), 0);
    }
}
