//! AFL++ target `joints_msra`: [`handpose_fuzz::joints_msra`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::joints_msra(data);
    });
}
