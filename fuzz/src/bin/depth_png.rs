//! AFL++ target `depth_png`: [`handpose_fuzz::depth_png`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::depth_png(data);
    });
}
