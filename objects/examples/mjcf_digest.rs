//! Print a digest of every benchmark instance's MJCF (to check that a generator change leaves the
//! benchmark's instances as they were). The digests come from std's `DefaultHasher`: compare
//! runs built with the same toolchain.
use std::hash::{DefaultHasher, Hash, Hasher};

fn main() {
    let mut all = DefaultHasher::new();
    for id in flowbot_objects::benchmark::ids() {
        let mjcf = flowbot_objects::benchmark::build(&id).unwrap().to_mjcf();
        let mut h = DefaultHasher::new();
        mjcf.hash(&mut h);
        h.finish().hash(&mut all);
        println!("{id} {:016x}", h.finish());
    }
    println!("all {:016x}", all.finish());
}
