//! The bad-input tests' one check: an error's message names what it must, and the case's row of
//! `docs/reliability.md`'s table is printed from the actual error.

/// Prints `| input | Error::Variant | message |` for `e` and asserts that its message
/// contains every one of `needles` (the file, and the place in it where there is one).
pub fn report<E: std::error::Error>(input: &str, e: &E, needles: &[&str]) {
    let variant = format!("{e:?}");
    let variant = variant
        .split(|c: char| !c.is_alphanumeric())
        .next()
        .unwrap_or_default();
    let message = e.to_string();
    println!(
        "| {input} | `Error::{variant}` | `{}` |",
        message.replace('|', "\\|")
    );
    for n in needles {
        assert!(message.contains(n), "{input}: {message:?} lacks {n:?}");
    }
}
