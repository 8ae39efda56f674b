//! Duplicate detection: every distinct state gets a dense id, and its packed words are stored
//! once in one contiguous arena.
//!
//! The table is open addressing over state ids (linear probing, power-of-two size, 50% max
//! load) keyed by [`hash_words`] of the packed state, so a lookup hashes the words once and
//! compares them only on a hash match. Ids are handed out in insertion order whatever the
//! hash, and nothing here depends on a random seed, so ids, and with them every search
//! decision, are the same in every run.

use std::hash::{Hash, Hasher};

use rustc_hash::FxHasher;

const EMPTY: u32 = u32::MAX;

/// The hash of a packed state: rustc-hash's `FxHasher` fed the words as one slice (their
/// length, then their bytes at once, through its string hash).
///
/// Measured with `cargo bench -p planner --bench state_hash` (AMD EPYC, 2 vCPU shared with
/// other builds, load 7 to 11) on the first 200 000 states of breadth-first searches of six
/// tasks (1 to 6 words), three runs: this took a median 0.82 of the time of the former copy
/// of FxHash 1 with a Murmur finaliser (0.63 to 1.26, faster in 15 of 18), and it spreads as
/// well as that copy (1.31 slots probed per lookup, what a random hash gives at the table's
/// load). `write_u64` a word, the crate's other way, was as fast but clustered on
/// depot/task05 (2.30 slots a lookup). In a whole blind A* (2.2 million states generated on
/// a 20-bolt pack, 0.86 million on logistics/task04) both hashes take the same time within
/// the machine's noise (1.73 against 1.69 s, 0.51 against 0.52 s, medians of five).
#[inline]
pub fn hash_words(words: &[u64]) -> u64 {
    let mut h = FxHasher::default();
    words.hash(&mut h);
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
