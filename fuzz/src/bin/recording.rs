//! AFL++ target `recording`: [`handpose_fuzz::recording`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::recording(data);
    });
}
