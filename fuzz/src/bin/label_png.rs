//! AFL++ target `label_png`: [`handpose_fuzz::label_png`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::label_png(data);
    });
}
