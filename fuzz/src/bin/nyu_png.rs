//! AFL++ target `nyu_png`: [`handpose_fuzz::nyu_png`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::nyu_png(data);
    });
}
