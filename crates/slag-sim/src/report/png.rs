//! SVG to PNG, with resvg and an embedded font.
//!
//! The figures are written as SVG first; PNG is the same drawing
//! rasterised by resvg (pure Rust: usvg parses, tiny-skia paints). Text
//! needs a font, and a fresh machine may have none, so the font database
//! holds only DejaVu Sans from the `dejavu` crate, compiled into the
//! binary: the PNG is the same on every machine.

use std::path::Path;
use std::sync::Arc;

use resvg::{tiny_skia, usvg};

use super::svg::FONT_FAMILY;
use crate::error::SimError;

fn render_error(path: &Path, reason: impl std::fmt::Display) -> SimError {
    SimError::Io {
        path: path.display().to_string(),
        reason: format!("cannot render PNG: {reason}"),
    }
}

/// Rasterises the SVG document `svg` at `scale` pixels per SVG pixel.
/// `path` names the output in errors.
pub fn svg_to_png(svg: &str, scale: f32, path: &Path) -> Result<Vec<u8>, SimError> {
    let mut fonts = usvg::fontdb::Database::new();
    fonts.load_font_data(dejavu::sans::regular().to_vec());
    fonts.set_sans_serif_family(FONT_FAMILY);
    let options = usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        fontdb: Arc::new(fonts),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| render_error(path, e))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or_else(|| render_error(path, format!("cannot scale the drawing by {scale}")))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| render_error(path, "empty drawing"))?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| render_error(path, e))
}

/// Writes `svg` to `svg_path` and, when given, its rasterisation (twice
/// the SVG's pixel size) to `png_path`.
pub fn write_svg_png(svg: &str, svg_path: &Path, png_path: Option<&Path>) -> Result<(), SimError> {
    let io = |path: &Path, e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    if let Some(parent) = svg_path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| io(svg_path, e))?;
    }
    std::fs::write(svg_path, svg).map_err(|e| io(svg_path, e))?;
    if let Some(png_path) = png_path {
        let png = svg_to_png(svg, 2.0, png_path)?;
        std::fs::write(png_path, png).map_err(|e| io(png_path, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::svg::{Anchor, Svg};

    /// Dark pixels in a PNG (alpha-weighted, RGBA).
    fn ink(png: &[u8]) -> usize {
        let Ok(pixmap) = tiny_skia::Pixmap::decode_png(png) else {
            return 0;
        };
        pixmap
            .pixels()
            .iter()
            .filter(|p| p.alpha() > 128 && p.red() < 100)
            .count()
    }

    #[test]
    fn text_renders_with_the_embedded_font() {
        let blank = Svg::new(120.0, 40.0);
        let mut with_text = blank.clone();
        with_text.text((10.0, 28.0), 20.0, Anchor::Start, 0.0, "error 1 cm");
        let path = Path::new("test.png");
        let blank = svg_to_png(&blank.finish(), 1.0, path);
        let text = svg_to_png(&with_text.finish(), 1.0, path);
        let (Ok(blank), Ok(text)) = (blank, text) else {
            panic!("rendering failed");
        };
        assert_eq!(ink(&blank), 0);
        assert!(ink(&text) > 50, "the text drew {} dark pixels", ink(&text));
    }

    #[test]
    fn malformed_svg_is_an_error_naming_the_file() {
        let err = svg_to_png("<svg", 1.0, Path::new("out.png"));
        assert!(matches!(err, Err(SimError::Io { path, .. }) if path == "out.png"));
    }
}
