//! AFL++ target `oni`: [`handpose_fuzz::oni`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::oni(data);
    });
}
