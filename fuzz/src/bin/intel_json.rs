//! AFL++ target `intel_json`: [`handpose_fuzz::intel_json`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::intel_json(data);
    });
}
