//! AFL++ target `forest`: [`handpose_fuzz::forest`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::forest(data);
    });
}
