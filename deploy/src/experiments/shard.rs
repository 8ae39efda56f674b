//! `--shard I/N`: the I-th of N disjoint parts of a sweep, so a campaign can run on many
//! machines (a Slurm array, one part per task) and be joined by `disasm merge` into what one
//! machine would have written.
//!
//! A part is a set of seeds, not of rows: trial `i` of every point (seed `seed + i`) belongs
//! to part `i mod N + 1`. So a seed's trials at every sigma run in one part, every part has
//! every point (the slow points are spread over all parts), and the assignment does not move
//! when a resumed run asks for more trials per point.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One of `count` parts of a sweep; `index` counts from 1, as `--shard 1/4` ... `4/4` do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole sweep: the one part of one.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Part `index` (from 1) of `count`; `None` unless `1 <= index <= count`.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (1..=count)
            .contains(&index)
            .then_some(Self { index, count })
    }

    /// Which part this is, from 1.
    pub fn index(self) -> usize {
        self.index
    }

    /// How many parts the sweep is cut into.
    pub fn count(self) -> usize {
        self.count
    }

    /// Whether this is the whole sweep.
    pub fn is_whole(self) -> bool {
        self.count == 1
    }

    /// Whether trial `i` of a point (its seed minus the first seed) is this part's.
    pub fn takes(self, i: u64) -> bool {
        i % self.count as u64 == (self.index - 1) as u64
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("'{s}' is not a part I/N with 1 <= I <= N (for example 2/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Shard::new(i, n).ok_or_else(bad)
    }
}

impl Serialize for Shard {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Shard {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

impl Default for Shard {
    fn default() -> Self {
        Shard::WHOLE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_trial_is_in_exactly_one_part() {
        for count in 1..=7 {
            for i in 0..50u64 {
                let owners: Vec<usize> = (1..=count)
                    .filter(|&k| Shard::new(k, count).unwrap().takes(i))
                    .collect();
                assert_eq!(owners.len(), 1, "trial {i} of {count} parts: {owners:?}");
            }
        }
    }

    #[test]
    fn parts_are_read_from_one_to_n_and_bad_ones_are_refused() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard::new(2, 4).unwrap()));
        assert_eq!("1/1".parse::<Shard>(), Ok(Shard::WHOLE));
        for bad in ["0/4", "5/4", "4", "a/4", "2/0", "-1/4", "1/4/2", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("I/N"), "{bad}: {e}");
        }
        let json = serde_json::to_string(&Shard::new(3, 8).unwrap()).unwrap();
        assert_eq!(json, "\"3/8\"");
        assert_eq!(
            serde_json::from_str::<Shard>(&json).unwrap(),
            Shard::new(3, 8).unwrap()
        );
        assert!(serde_json::from_str::<Shard>("\"9/8\"").is_err());
    }
}
