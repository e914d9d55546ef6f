//! The addresses of the instances this library created and has not freed: the one process-wide
//! state of the layer. A component is looked up here before it is dereferenced, so a pointer
//! that is not a live instance (a small integer, freed memory, an FMU state, a stack buffer)
//! is refused without its memory being read.
//!
//! Sharded by address, each shard a mutex on its own cache line: instances used by different
//! threads mostly lock different shards, and an uncontended lock is two atomic instructions.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::{Mutex, MutexGuard};

const SHARDS: usize = 16;

/// Hashes an address by a multiplication (Fibonacci hashing): addresses are distinct already,
/// they only need their low, aligned-away bits mixed with the rest.
#[derive(Default)]
struct AddressHasher(u64);

impl Hasher for AddressHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8 | u64::from(b)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }

    fn write_usize(&mut self, address: usize) {
        self.0 = (address as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

type Addresses = HashSet<usize, BuildHasherDefault<AddressHasher>>;

#[repr(align(64))]
struct Shard(Mutex<Addresses>);

static LIVE: [Shard; SHARDS] = [const { Shard(Mutex::new(HashSet::with_hasher(BuildHasherDefault::new()))) }; SHARDS];

fn shard(address: usize) -> MutexGuard<'static, Addresses> {
    // The top bits of the Fibonacci hash: every bit of the address counts.
    let index = ((address as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 60) as usize % SHARDS;
    // No code panics while holding a shard, so a poisoned one still holds the truth.
    LIVE[index].0.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Records a newly created instance.
pub fn insert(address: usize) {
    shard(address).insert(address);
}

/// Whether `address` is a live instance of this library.
pub fn contains(address: usize) -> bool {
    shard(address).contains(&address)
}

/// Forgets an instance about to be freed; false if it was not live (so it is freed once). An
/// emptied shard gives its memory back, so a library unloaded after its last instance is
/// freed leaves nothing allocated.
pub fn remove(address: usize) -> bool {
    let mut live = shard(address);
    let removed = live.remove(&address);
    if live.is_empty() {
        live.shrink_to_fit();
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_address_is_live_from_insert_to_remove_and_removed_once() {
        let address = Box::into_raw(Box::new(0u64)) as usize;
        assert!(!contains(address));
        insert(address);
        assert!(contains(address));
        assert!(!contains(address + 8), "a neighbouring address is not live");
        assert!(remove(address));
        assert!(!contains(address));
        // Another test's threads may share the shard; once it is empty it holds no memory.
        let live = shard(address);
        assert!(!live.is_empty() || live.capacity() == 0, "the emptied shard holds no memory");
        drop(live);
        assert!(!remove(address), "a second removal finds nothing");
        // SAFETY: the box leaked above, freed once.
        drop(unsafe { Box::from_raw(address as *mut u64) });
    }

    #[test]
    fn threads_register_and_remove_their_own_addresses_concurrently() {
        let threads: Vec<_> = (0..8)
            .map(|t| {
                std::thread::spawn(move || {
                    let base = 0x7000_0000_0000 + t * 0x10_0000;
                    for k in 0..1000 {
                        insert(base + 16 * k);
                    }
                    let all_live = (0..1000).all(|k| contains(base + 16 * k));
                    let all_removed = (0..1000).all(|k| remove(base + 16 * k));
                    all_live && all_removed && (0..1000).all(|k| !contains(base + 16 * k))
                })
            })
            .collect();
        for thread in threads {
            assert!(thread.join().unwrap());
        }
    }
}
