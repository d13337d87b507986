//! Embedding caches: a bounded in-memory LRU and a folder of files on disk.
//!
//! Disk entries are keyed by the image content hash and the encoder model file hash, so
//! changing either the photo or the model can never return a stale embedding. Each file
//! (`<image hash><model hash>.emb`, little-endian) is:
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic `ASHEMB01` |
//! | 16 + 16 | image hash, model hash (must match the name asked for) |
//! | 4 + 4 | original image width, height |
//! | 4 | rank `r` (1..=8) |
//! | 8 · r | dimensions |
//! | 16 | SipHash-1-3 128 of the payload |
//! | 4 · Π dims | f32 payload |
//!
//! Anything that does not check out is reported as [`DiskLookup::Corrupt`]; the caller
//! recomputes and overwrites it. Files are written atomically.

use std::collections::VecDeque;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{Embedding, bytes_hash};
use crate::io::write_atomically;

/// File magic and format version.
const MAGIC: &[u8; 8] = b"ASHEMB01";

/// A bounded least-recently-used map.
pub struct MemoryCache<K, V> {
    capacity: usize,
    entries: VecDeque<(K, Arc<V>)>,
}

impl<K: PartialEq + Clone, V> MemoryCache<K, V> {
    /// A cache holding at most `capacity` entries (at least one).
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            entries: VecDeque::new(),
        }
    }

    /// The entry for `key`, marking it most recently used.
    pub fn get(&mut self, key: &K) -> Option<Arc<V>> {
        let index = self.entries.iter().position(|(k, _)| k == key)?;
        let entry = self.entries.remove(index)?;
        let value = entry.1.clone();
        self.entries.push_back(entry);
        Some(value)
    }

    /// Whether `key` is cached (does not touch the order).
    pub fn contains(&self, key: &K) -> bool {
        self.entries.iter().any(|(k, _)| k == key)
    }

    /// Inserts or replaces `key`, evicting the least recently used entry when full.
    pub fn insert(&mut self, key: K, value: Arc<V>) {
        self.entries.retain(|(k, _)| k != &key);
        if self.entries.len() == self.capacity {
            self.entries.pop_front();
        }
        self.entries.push_back((key, value));
    }

    /// Number of cached entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// What a disk lookup found.
#[derive(Debug)]
pub enum DiskLookup {
    /// A valid entry.
    Hit(Embedding),
    /// No entry.
    Miss,
    /// An entry that failed validation, and why.
    Corrupt(String),
}

/// A folder of cached embeddings.
#[derive(Clone, Debug)]
pub struct DiskCache {
    dir: PathBuf,
}

impl DiskCache {
    /// A cache in `dir` (created on first store).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// `ASHLAR_CACHE_DIR`, else `$XDG_CACHE_HOME/ashlar/embeddings`, else
    /// `~/.cache/ashlar/embeddings`.
    pub fn default_dir() -> PathBuf {
        let var = |name: &str| {
            std::env::var_os(name)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        if let Some(dir) = var("ASHLAR_CACHE_DIR") {
            return dir;
        }
        crate::util::cache_root::user_cache_root()
            .unwrap_or_else(|| std::env::temp_dir().join("ashlar"))
            .join("embeddings")
    }

    /// The file holding the entry for this key.
    pub fn path(&self, image_hash: u128, model_hash: u128) -> PathBuf {
        self.dir
            .join(format!("{image_hash:032x}{model_hash:032x}.emb"))
    }

    /// Reads and validates the entry for this key.
    pub fn load(&self, image_hash: u128, model_hash: u128) -> DiskLookup {
        let path = self.path(image_hash, model_hash);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return DiskLookup::Miss,
            Err(e) => return DiskLookup::Corrupt(format!("{}: {e}", path.display())),
        };
        match parse(&bytes, image_hash, model_hash) {
            Ok(embedding) => DiskLookup::Hit(embedding),
            Err(reason) => DiskLookup::Corrupt(format!("{}: {reason}", path.display())),
        }
    }

    /// Writes the entry for this key atomically.
    pub fn store(
        &self,
        image_hash: u128,
        model_hash: u128,
        embedding: &Embedding,
    ) -> Result<(), String> {
        std::fs::create_dir_all(&self.dir).map_err(|e| format!("{}: {e}", self.dir.display()))?;
        let payload: Vec<u8> = embedding
            .data
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let path = self.path(image_hash, model_hash);
        write_atomically(&path, |w| {
            w.write_all(MAGIC)?;
            w.write_all(&image_hash.to_le_bytes())?;
            w.write_all(&model_hash.to_le_bytes())?;
            w.write_all(&embedding.image_size.0.to_le_bytes())?;
            w.write_all(&embedding.image_size.1.to_le_bytes())?;
            w.write_all(&(embedding.shape.len() as u32).to_le_bytes())?;
            for &d in &embedding.shape {
                w.write_all(&(d as u64).to_le_bytes())?;
            }
            w.write_all(&bytes_hash(&payload).to_le_bytes())?;
            w.write_all(&payload)
        })
        .map_err(|e| e.to_string())
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// Reads little-endian fields off the front of a byte slice.
struct Reader<'a> {
    bytes: &'a [u8],
    offset: usize,
}

impl<'a> Reader<'a> {
    /// The next `n` bytes.
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .offset
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(format!("truncated at byte {}", self.offset));
        };
        let out = &self.bytes[self.offset..end];
        self.offset = end;
        Ok(out)
    }

    /// The next `N` bytes as an array.
    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }
}

/// Validates and decodes one cache file.
fn parse(bytes: &[u8], image_hash: u128, model_hash: u128) -> Result<Embedding, String> {
    let mut r = Reader { bytes, offset: 0 };
    if r.take(8)? != MAGIC {
        return Err("not an Ashlar embedding cache file".into());
    }
    if u128::from_le_bytes(r.array()?) != image_hash
        || u128::from_le_bytes(r.array()?) != model_hash
    {
        return Err("key does not match the file name".into());
    }
    let image_size = (
        u32::from_le_bytes(r.array()?),
        u32::from_le_bytes(r.array()?),
    );
    let rank = u32::from_le_bytes(r.array()?) as usize;
    if !(1..=8).contains(&rank) {
        return Err(format!("bad rank {rank}"));
    }
    let mut shape = Vec::with_capacity(rank);
    for _ in 0..rank {
        shape.push(usize::try_from(u64::from_le_bytes(r.array()?)).map_err(|e| e.to_string())?);
    }
    let checksum = u128::from_le_bytes(r.array()?);
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or("shape overflows")?;
    let payload = r.take(count.checked_mul(4).ok_or("shape overflows")?)?;
    if r.offset != bytes.len() {
        return Err(format!("{} trailing bytes", bytes.len() - r.offset));
    }
    if bytes_hash(payload) != checksum {
        return Err("checksum mismatch".into());
    }
    let data = payload
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(Embedding {
        shape,
        data,
        image_size,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lru_evicts_the_least_recently_used() {
        let mut cache = MemoryCache::new(2);
        cache.insert(1, Arc::new("a"));
        cache.insert(2, Arc::new("b"));
        assert!(cache.get(&1).is_some());
        cache.insert(3, Arc::new("c"));
        assert!(cache.contains(&1) && cache.contains(&3) && !cache.contains(&2));
        assert_eq!(cache.len(), 2);
    }

    #[test]
    fn disk_entries_round_trip_and_damage_is_detected() {
        let dir = std::env::temp_dir().join(format!("ashlar-embcache-{}", std::process::id()));
        let cache = DiskCache::new(&dir);
        let embedding = Embedding {
            shape: vec![1, 2, 3],
            data: vec![0.5, -1.0, 2.0, 3.5, 4.0, -0.25],
            image_size: (640, 480),
        };
        assert!(matches!(cache.load(7, 9), DiskLookup::Miss));
        cache.store(7, 9, &embedding).unwrap();
        match cache.load(7, 9) {
            DiskLookup::Hit(e) => assert_eq!(e, embedding),
            other => panic!("{other:?}"),
        }
        let path = cache.path(7, 9);
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 0x40;
        std::fs::write(&path, &bytes).unwrap();
        assert!(matches!(cache.load(7, 9), DiskLookup::Corrupt(r) if r.contains("checksum")));
        std::fs::write(&path, &bytes[..20]).unwrap();
        assert!(matches!(cache.load(7, 9), DiskLookup::Corrupt(r) if r.contains("truncated")));
        // A file renamed onto another key is stale, not a hit.
        cache.store(7, 9, &embedding).unwrap();
        std::fs::rename(&path, cache.path(7, 10)).unwrap();
        assert!(matches!(cache.load(7, 10), DiskLookup::Corrupt(r) if r.contains("key")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
