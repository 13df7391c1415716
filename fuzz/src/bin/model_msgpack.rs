//! AFL++ target `model_msgpack`: [`handpose_fuzz::model_msgpack`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::model_msgpack(data);
    });
}
