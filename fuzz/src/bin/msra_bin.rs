//! AFL++ target `msra_bin`: [`handpose_fuzz::msra_bin`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::msra_bin(data);
    });
}
