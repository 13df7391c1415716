//! AFL++ target `joints_icvl`: [`handpose_fuzz::joints_icvl`] on each input.
fn main() {
    afl::fuzz_nohook!(|data: &[u8]| {
        handpose_fuzz::joints_icvl(data);
    });
}
