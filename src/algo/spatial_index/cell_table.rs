//! An open-addressing hash table from a fine cell's Morton key to its cell number.
//!
//! Linear probing at a load factor ≤ 2/3 with Fibonacci hashing (Knuth, TAOCP vol. 3
//! §6.4): the occupied cells of a surface scan are sparse in their bounding box, so a dense
//! 3D array would not fit, and lookups of empty neighbour cells must stay cheap. Between
//! 1/3 and 2/3 full, the table is half the size it was at 1/4 to 1/2 (24 MiB instead of
//! 48 for the 1.1 M cells of the 8 M-point benchmark), and k-NN was no slower.

/// Marks an empty slot; Morton keys use 63 bits, so no key equals it.
const EMPTY: u64 = u64::MAX;

/// Key → cell number map.
#[derive(Clone, Debug, Default)]
pub struct CellTable {
    keys: Vec<u64>,
    cells: Vec<u32>,
    shift: u32,
}

impl CellTable {
    /// Builds the table for `keys` (unique), mapping `keys[i]` to `i`.
    pub fn new(keys: &[u64]) -> Self {
        let capacity = (3 * keys.len() / 2).next_power_of_two().max(16);
        let mut table = Self {
            keys: vec![EMPTY; capacity],
            cells: vec![0; capacity],
            shift: 64 - capacity.trailing_zeros(),
        };
        let mask = capacity - 1;
        for (cell, &key) in keys.iter().enumerate() {
            let mut slot = table.home(key);
            while table.keys[slot] != EMPTY {
                slot = (slot + 1) & mask;
            }
            table.keys[slot] = key;
            table.cells[slot] = cell as u32;
        }
        table
    }

    /// The home slot of a key.
    fn home(&self, key: u64) -> usize {
        (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> self.shift) as usize
    }

    /// The cell number of `key`, if that cell holds points.
    pub fn get(&self, key: u64) -> Option<u32> {
        if self.keys.is_empty() {
            return None;
        }
        let mask = self.keys.len() - 1;
        let mut slot = self.home(key);
        loop {
            let stored = self.keys[slot];
            if stored == key {
                return Some(self.cells[slot]);
            }
            if stored == EMPTY {
                return None;
            }
            slot = (slot + 1) & mask;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_key_and_rejects_absent_ones() {
        let keys: Vec<u64> = (0..5000u64)
            .map(|i| i * 7919 + (i % 13) * (1 << 40))
            .collect();
        let table = CellTable::new(&keys);
        for (i, &k) in keys.iter().enumerate() {
            assert_eq!(table.get(k), Some(i as u32));
        }
        assert_eq!(table.get(1), None);
        assert_eq!(CellTable::default().get(3), None);
    }
}
