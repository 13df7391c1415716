//! AFL++ target `exr`: [`handpose_fuzz::exr`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::exr(data);
    });
}
