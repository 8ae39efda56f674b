//! Duplicate detection: every distinct state gets a dense id, and its packed words are stored
//! once in one contiguous arena.
//!
//! The table is open addressing over state ids (linear probing, power-of-two size, 50% max
//! load) keyed by [`hash_words`] of the packed state, so a lookup hashes the words once and
//! compares them only on a hash match. Ids are handed out in insertion order whatever the
//! hash, and nothing here depends on a random seed, so ids, and with them every search
//! decision, are the same in every run.

use std::hash::Hasher;

use rustc_hash::FxHasher;

const EMPTY: u32 = u32::MAX;

/// The hash of a packed state (its words in order): rustc-hash's `FxHasher`, one
/// `write_u64` a word. Its `finish` rotates the product's well-mixed high bits down to the
/// low bits the table indexes with, so no finaliser of our own is needed.
#[inline]
pub fn hash_words(words: &[u64]) -> u64 {
    let mut h = FxHasher::default();
    for &w in words {
        h.write_u64(w);
    }
    h.finish()
}

/// Interns packed states.
pub struct StateRegistry {
    words: usize,
    data: Vec<u64>,
    hashes: Vec<u64>,
    table: Vec<u32>,
    mask: usize,
}

impl StateRegistry {
    /// An empty registry for states of `words` words.
    pub fn new(words: usize) -> Self {
        let cap = 1024;
        StateRegistry {
            words,
            data: Vec::new(),
            hashes: Vec::new(),
            table: vec![EMPTY; cap],
            mask: cap - 1,
        }
    }

    /// Number of states stored.
    pub fn len(&self) -> usize {
        self.hashes.len()
    }

    /// True if no state is stored.
    pub fn is_empty(&self) -> bool {
        self.hashes.is_empty()
    }

    /// The packed words of state `id`.
    #[inline]
    pub fn get(&self, id: u32) -> &[u64] {
        let s = id as usize * self.words;
        &self.data[s..s + self.words]
    }

    /// The id of `bits` if it is stored.
    pub fn lookup(&self, bits: &[u64]) -> Option<u32> {
        let h = hash_words(bits);
        let mut slot = h as usize & self.mask;
        loop {
            let id = self.table[slot];
            if id == EMPTY {
                return None;
            }
            if self.hashes[id as usize] == h && self.get(id) == bits {
                return Some(id);
            }
            slot = (slot + 1) & self.mask;
        }
    }

    /// Stores `bits` if new. Returns its id and whether it was new.
    pub fn insert(&mut self, bits: &[u64]) -> (u32, bool) {
        debug_assert_eq!(bits.len(), self.words);
        let h = hash_words(bits);
        let mut slot = h as usize & self.mask;
        loop {
            let id = self.table[slot];
            if id == EMPTY {
                break;
            }
            if self.hashes[id as usize] == h && self.get(id) == bits {
                return (id, false);
            }
            slot = (slot + 1) & self.mask;
        }
        let id = self.hashes.len() as u32;
        self.data.extend_from_slice(bits);
        self.hashes.push(h);
        self.table[slot] = id;
        if self.hashes.len() * 2 > self.table.len() {
            self.grow();
        }
        (id, true)
    }

    fn grow(&mut self) {
        let cap = self.table.len() * 2;
        self.table = vec![EMPTY; cap];
        self.mask = cap - 1;
        for (id, &h) in self.hashes.iter().enumerate() {
            let mut slot = h as usize & self.mask;
            while self.table[slot] != EMPTY {
                slot = (slot + 1) & self.mask;
            }
            self.table[slot] = id as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interns_and_grows() {
        let mut r = StateRegistry::new(2);
        for i in 0..5000u64 {
            assert_eq!(r.insert(&[i, i * 7]), (i as u32, true));
        }
        for i in 0..5000u64 {
            assert_eq!(r.insert(&[i, i * 7]), (i as u32, false));
            assert_eq!(r.lookup(&[i, i * 7]), Some(i as u32));
        }
        assert_eq!(r.lookup(&[1, 1]), None);
        assert_eq!(r.len(), 5000);
    }
}
