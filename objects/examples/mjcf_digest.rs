//! Print a digest of every benchmark instance's MJCF (to check that a generator change leaves the
//! benchmark's instances as they were).
fn main() {
    let mut all = 0xcbf2_9ce4_8422_2325u64;
    for id in flowbot_objects::benchmark::ids() {
        let x = flowbot_objects::benchmark::build(&id).unwrap().to_mjcf();
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for b in x.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        all = (all ^ h).wrapping_mul(0x0000_0100_0000_01b3);
        println!("{id} {h:016x}");
    }
    println!("all {all:016x}");
}
