//! AFL++ target `model_json`: [`handpose_fuzz::model_json`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::model_json(data);
    });
}
