//! A wrapper around a bitmap backend that rasterises its text from the bundled font itself.
//!
//! plotters' `ab_glyph` text puts each glyph's ink box at the pen position, losing the side
//! bearings (the "T" and "h" of "Thumb" collide, the "." of "Thumb.R" moves), and rounds each
//! glyph's height on its own. This draws the same strings with ab_glyph's own placement, at the
//! metrics of plotters' default `ttf` text (an em of `size / 1.24` pixels, a layout box one em
//! tall with the baseline at 0.76 em), so the PNGs look as they did when the text came through
//! fontconfig. Everything else goes to the wrapped backend untouched; the SVGs need none of this,
//! since their viewer draws the text.

use crate::font;
use ab_glyph::{Font, FontRef, PxScale, PxScaleFont, ScaleFont, point};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// plotters' `ttf` text size: pixels per em for a style's `size`.
const EM_PER_SIZE: f64 = 1.0 / 1.24;
/// plotters' `ttf` baseline, in ems below the top of the layout box.
const BASELINE_EM: f32 = 0.76;

/// A drawing backend that draws text with [`font::face`] and delegates the rest to `B`.
pub(crate) struct BitmapText<B>(pub(crate) B);

/// The bundled font at the size plotters' `ttf` text gives `size`.
fn scaled(face: &'static FontRef<'static>, size: f64) -> PxScaleFont<&'static FontRef<'static>> {
    let em = (size * EM_PER_SIZE) as f32;
    // ab_glyph scales by the ascent-to-descent height, plotters by the em.
    let units_per_em = face.units_per_em().unwrap_or(2048.0);
    face.as_scaled(PxScale::from(em * face.height_unscaled() / units_per_em))
}

fn em(size: f64) -> i32 {
    (size * EM_PER_SIZE) as i32
}

/// The pen advance over `text`, kerning included: the layout box's width.
fn advance(font: &PxScaleFont<&FontRef<'_>>, text: &str) -> f32 {
    let mut x = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            x += font.kern(p, id);
        }
        x += font.h_advance(id);
        prev = Some(id);
    }
    x
}

impl<B: DrawingBackend> DrawingBackend for BitmapText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    // The layout must be measured with the metrics the text is drawn with, or centred and
    // right-aligned labels drift by the difference.
    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
        let Some(face) = font::face() else {
            return self.0.estimate_text_size(text, style);
        };
        let width = advance(&scaled(face, style.size()), text);
        Ok((width as u32, em(style.size()).max(0) as u32))
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        let color = style.color();
        let Some(face) = font::face() else {
            return self.0.draw_text(text, style, pos);
        };
        if color.alpha == 0.0 {
            return Ok(());
        }
        let font = scaled(face, style.size());
        let (width, height) = (advance(&font, text) as i32, em(style.size()));
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -width / 2,
            HPos::Right => -width,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let baseline = BASELINE_EM * height as f32;
        let transform = style.transform();
        let mut failed = None;
        let mut pen = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                pen += font.kern(p, id);
            }
            prev = Some(id);
            let glyph = id.with_scale_and_position(font.scale(), point(pen, baseline));
            pen += font.h_advance(id);
            let Some(outline) = font.outline_glyph(glyph) else {
                continue; // a space
            };
            let min = outline.px_bounds().min;
            outline.draw(|x, y, coverage| {
                if coverage <= 0.0 || failed.is_some() {
                    return;
                }
                let (x, y) =
                    transform.transform(min.x as i32 + x as i32 + dx, min.y as i32 + y as i32 + dy);
                let ink = BackendColor {
                    alpha: color.alpha * f64::from(coverage.min(1.0)),
                    rgb: color.rgb,
                };
                if let Err(e) = self.0.draw_pixel((pos.0 + x, pos.1 + y), ink) {
                    failed = Some(e);
                }
            });
            if let Some(e) = failed {
                return Err(e);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;
    use plotters::style::text_anchor::Pos;

    const W: u32 = 400;
    const H: u32 = 200;

    /// Draws `text` at `size` anchored at `at` on white and returns the inked pixels' bounds
    /// `(min_x, min_y, max_x, max_y)` and the text's measured size.
    fn ink(
        text: &str,
        size: u32,
        anchor: Pos,
        at: (i32, i32),
    ) -> ((u32, u32, u32, u32), (u32, u32)) {
        let mut buf = vec![255u8; (W * H * 3) as usize];
        let size = {
            let mut backend = BitmapText(BitMapBackend::with_buffer(&mut buf, (W, H)));
            let style = TextStyle::from((font::FAMILY, size).into_font()).pos(anchor);
            let size = backend.estimate_text_size(text, &style).unwrap();
            backend.draw_text(text, &style, at).unwrap();
            backend.present().unwrap();
            size
        };
        let mut b = (W, H, 0, 0);
        for (i, px) in buf.chunks(3).enumerate() {
            if px[0] < 128 {
                let (x, y) = (i as u32 % W, i as u32 / W);
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
            }
        }
        (b, size)
    }

    #[test]
    fn text_is_drawn_where_its_measured_box_is_anchored() {
        assert_eq!(font::register(), Ok(()));
        let top_left = Pos::new(HPos::Left, VPos::Top);
        let ((x0, y0, x1, y1), (w, h)) = ink("Thumb.R", 30, top_left, (50, 50));
        // An em of 30 / 1.24 px; the ink fills the box but for the side bearings.
        assert_eq!(h, 24);
        assert!(w > 80 && w < 120, "width {w}");
        assert!((50..=53).contains(&x0) && (x1 as i32 - (50 + w as i32)).abs() <= 3);
        assert!(
            (49..=53).contains(&y0) && y1 < 50 + h,
            "ink rows {y0}..={y1}"
        );

        let centre = Pos::new(HPos::Center, VPos::Center);
        let ((cx0, cy0, cx1, cy1), _) = ink("Thumb.R", 30, centre, (200, 100));
        assert!(
            ((cx0 + cx1) as i32 / 2 - 200).abs() <= 2,
            "centred: {cx0}..={cx1}"
        );
        assert!(
            ((cy0 + cy1) as i32 / 2 - 100).abs() <= 3,
            "centred: {cy0}..={cy1}"
        );
    }

    #[test]
    fn glyphs_keep_their_side_bearings() {
        assert_eq!(font::register(), Ok(()));
        let top_left = Pos::new(HPos::Left, VPos::Top);
        // DejaVu's "l" starts 0.094 em right of the pen: 9 px at this size.
        let font = scaled(font::face().unwrap(), 120.0);
        let bearing = font.h_side_bearing(font.glyph_id('l'));
        assert!(bearing > 8.0, "{bearing}");
        let ((x0, _, _, _), _) = ink("l", 120, top_left, (10, 10));
        assert!(
            (x0 as f32 - 10.0 - bearing).abs() <= 1.0,
            "\"l\" inked from x = {x0}"
        );
    }
}
