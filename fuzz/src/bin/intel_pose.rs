//! AFL++ target `intel_pose`: [`handpose_fuzz::intel_pose`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::intel_pose(data);
    });
}
