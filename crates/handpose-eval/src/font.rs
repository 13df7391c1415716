//! The plots' one font, DejaVu Sans, bundled so that drawing text needs no system font.
//!
//! plotters is built with `ab_glyph` instead of its default `ttf` text (font-kit, which links
//! fontconfig and freetype). `ab_glyph` knows no font until one is registered, so every figure
//! calls [`register`] before it draws; the PNGs' text is drawn from [`face`] directly
//! ([`crate::bitmap_text`]). The licence is `assets/DejaVuSans-LICENSE.txt`.

use ab_glyph::FontRef;
use plotters::style::FontStyle;
use std::sync::OnceLock;

/// The family every text style of the plots names. It is also what the SVG files name, so a
/// viewer without DejaVu Sans still shows them in its own sans-serif face.
pub(crate) const FAMILY: &str = "sans-serif";

static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Registers the bundled font as [`FAMILY`] once per process; later calls, from any thread,
/// return the first call's outcome. Other styles (bold, italic) fall back to it in plotters.
pub(crate) fn register() -> Result<(), &'static str> {
    static REGISTERED: OnceLock<Result<(), &'static str>> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
            .map_err(|_| "the bundled font DejaVuSans.ttf does not parse")
    })
}

/// The bundled font, parsed once; `None` only if the embedded file were corrupt.
pub(crate) fn face() -> Option<&'static FontRef<'static>> {
    static FACE: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(DEJAVU_SANS).ok())
        .as_ref()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_font_registers_and_registering_again_is_harmless() {
        assert_eq!(register(), Ok(()));
        assert_eq!(register(), Ok(()));
        let font = plotters::style::FontDesc::new(FAMILY.into(), 20.0, FontStyle::Normal);
        let (w, h) = font.box_size("Mean error (mm)").unwrap();
        assert!(w > 100 && h > 10, "text has a size: {w}x{h}");
        assert!(face().is_some());
    }
}
