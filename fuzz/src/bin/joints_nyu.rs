//! AFL++ target `joints_nyu`: [`handpose_fuzz::joints_nyu`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::joints_nyu(data);
    });
}
