//! A small SVG writer for the figures: plot panels with linear axes, and
//! the few shapes the figures use. Every element carries a `class` naming
//! what it shows, so a test (or a stylesheet) can find it.

use std::fmt::Write as _;

/// Escapes `&`, `<`, `>` and `"` for XML text and attributes.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// The font the figures name; [`super::png`] embeds it, so the PNG looks
/// the same on a machine without fonts.
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// An SVG document being written.
#[derive(Clone, Debug)]
pub struct Svg {
    width: f64,
    height: f64,
    body: String,
}

/// How a shape is stroked and filled.
#[derive(Clone, Debug)]
pub struct Style {
    /// Stroke colour (any SVG colour), `none` for no outline.
    pub stroke: String,
    /// Stroke width (px).
    pub width: f64,
    /// Fill colour, `none` for no fill.
    pub fill: String,
    /// Opacity of the whole shape in `[0, 1]`.
    pub opacity: f64,
    /// Dash pattern (`stroke-dasharray`), if dashed.
    pub dash: Option<String>,
}

impl Style {
    /// An outline of `stroke` colour, `width` px, no fill.
    pub fn stroke(stroke: &str, width: f64) -> Self {
        Self {
            stroke: stroke.into(),
            width,
            fill: "none".into(),
            opacity: 1.0,
            dash: None,
        }
    }

    /// The same, filled with `fill`.
    pub fn filled(mut self, fill: &str) -> Self {
        self.fill = fill.into();
        self
    }

    /// The same, dashed with pattern `dash` (e.g. `"4 3"`).
    pub fn dashed(mut self, dash: &str) -> Self {
        self.dash = Some(dash.into());
        self
    }

    /// The same, with opacity `opacity`.
    pub fn opacity(mut self, opacity: f64) -> Self {
        self.opacity = opacity;
        self
    }

    fn attributes(&self) -> String {
        let mut a = format!(
            r#"stroke="{}" stroke-width="{:.2}" fill="{}""#,
            escape(&self.stroke),
            self.width,
            escape(&self.fill)
        );
        if self.opacity < 1.0 {
            let _ = write!(a, r#" opacity="{:.3}""#, self.opacity);
        }
        if let Some(d) = &self.dash {
            let _ = write!(a, r#" stroke-dasharray="{}""#, escape(d));
        }
        a
    }
}

fn points(points: &[(f64, f64)]) -> String {
    let mut s = String::new();
    for (i, (x, y)) in points.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{x:.2},{y:.2}");
    }
    s
}

/// Text anchoring.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Left-aligned at the point.
    Start,
    /// Centred on the point.
    Middle,
    /// Right-aligned at the point.
    End,
}

impl Svg {
    /// An empty white document of `width × height` px.
    pub fn new(width: f64, height: f64) -> Self {
        let mut svg = Self {
            width,
            height,
            body: String::new(),
        };
        svg.rect(
            "background",
            (0.0, 0.0),
            (width, height),
            &Style::stroke("none", 0.0).filled("white"),
        );
        svg
    }

    /// A rectangle from corner `at` of `size` px.
    pub fn rect(&mut self, class: &str, at: (f64, f64), size: (f64, f64), style: &Style) {
        let _ = writeln!(
            self.body,
            r#"<rect class="{}" x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" {}/>"#,
            escape(class),
            at.0,
            at.1,
            size.0,
            size.1,
            style.attributes()
        );
    }

    /// A straight segment.
    pub fn line(&mut self, class: &str, from: (f64, f64), to: (f64, f64), style: &Style) {
        let _ = writeln!(
            self.body,
            r#"<line class="{}" x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" {}/>"#,
            escape(class),
            from.0,
            from.1,
            to.0,
            to.1,
            style.attributes()
        );
    }

    /// An open polyline through `pts` (px).
    pub fn polyline(&mut self, class: &str, pts: &[(f64, f64)], style: &Style) {
        let _ = writeln!(
            self.body,
            r#"<polyline class="{}" points="{}" stroke-linejoin="round" {}/>"#,
            escape(class),
            points(pts),
            style.attributes()
        );
    }

    /// A closed polygon through `pts` (px).
    pub fn polygon(&mut self, class: &str, pts: &[(f64, f64)], style: &Style) {
        let _ = writeln!(
            self.body,
            r#"<polygon class="{}" points="{}" {}/>"#,
            escape(class),
            points(pts),
            style.attributes()
        );
    }

    /// A circle of radius `r` px.
    pub fn circle(&mut self, class: &str, centre: (f64, f64), r: f64, style: &Style) {
        let _ = writeln!(
            self.body,
            r#"<circle class="{}" cx="{:.2}" cy="{:.2}" r="{:.2}" {}/>"#,
            escape(class),
            centre.0,
            centre.1,
            r,
            style.attributes()
        );
    }

    /// A × of half-size `r` px, as one path.
    pub fn cross(&mut self, class: &str, at: (f64, f64), r: f64, style: &Style) {
        let (x, y) = at;
        let _ = writeln!(
            self.body,
            r#"<path class="{}" d="M{:.2},{:.2}L{:.2},{:.2}M{:.2},{:.2}L{:.2},{:.2}" {}/>"#,
            escape(class),
            x - r,
            y - r,
            x + r,
            y + r,
            x - r,
            y + r,
            x + r,
            y - r,
            style.attributes()
        );
    }

    /// Text at `at` (px), `size` px high, turned by `rotate_deg` about `at`.
    pub fn text(&mut self, at: (f64, f64), size: f64, anchor: Anchor, rotate_deg: f64, text: &str) {
        let anchor = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let transform = if rotate_deg == 0.0 {
            String::new()
        } else {
            format!(
                r#" transform="rotate({rotate_deg:.1} {:.2} {:.2})""#,
                at.0, at.1
            )
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" font-family="{FONT_FAMILY}" font-size="{size:.1}" text-anchor="{anchor}"{transform}>{}</text>"#,
            at.0,
            at.1,
            escape(text)
        );
    }

    /// The document's text.
    pub fn finish(&self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">\n{}</svg>\n",
            self.body,
            w = self.width,
            h = self.height
        )
    }
}

/// A plot panel: a pixel rectangle and the data ranges it shows, `y`
/// upwards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    /// Left edge (px).
    pub left: f64,
    /// Top edge (px).
    pub top: f64,
    /// Width (px).
    pub width: f64,
    /// Height (px).
    pub height: f64,
    /// Data range along `x`.
    pub x: (f64, f64),
    /// Data range along `y`.
    pub y: (f64, f64),
}

impl Panel {
    /// The pixel position of data point `(x, y)`.
    pub fn at(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = (x - self.x.0) / (self.x.1 - self.x.0);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0);
        (
            self.left + fx * self.width,
            self.top + (1.0 - fy) * self.height,
        )
    }

    /// A panel whose data ranges are `x` and `y` scaled equally (the same
    /// metres per pixel along both axes), centred in the pixel rectangle.
    pub fn equal_aspect(
        left: f64,
        top: f64,
        width: f64,
        height: f64,
        x: (f64, f64),
        y: (f64, f64),
    ) -> Self {
        let scale = (width / (x.1 - x.0)).min(height / (y.1 - y.0));
        let (w, h) = (scale * (x.1 - x.0), scale * (y.1 - y.0));
        Self {
            left: left + 0.5 * (width - w),
            top: top + 0.5 * (height - h),
            width: w,
            height: h,
            x,
            y,
        }
    }

    /// The frame, ticks at `x_ticks` and `y_ticks` with labels formatted
    /// by `label`, axis titles and a panel title.
    pub fn axes(
        &self,
        svg: &mut Svg,
        x_ticks: &[f64],
        y_ticks: &[f64],
        label: &dyn Fn(f64) -> String,
        titles: (&str, &str, &str),
    ) {
        let grid = Style::stroke("#dddddd", 0.8);
        let ink = Style::stroke("black", 1.0);
        for &t in x_ticks {
            let (px, _) = self.at(t, self.y.0);
            svg.line("grid", (px, self.top), (px, self.top + self.height), &grid);
            let bottom = self.top + self.height;
            svg.line("tick", (px, bottom), (px, bottom + 4.0), &ink);
            svg.text((px, bottom + 16.0), 11.0, Anchor::Middle, 0.0, &label(t));
        }
        for &t in y_ticks {
            let (_, py) = self.at(self.x.0, t);
            svg.line("grid", (self.left, py), (self.left + self.width, py), &grid);
            svg.line("tick", (self.left - 4.0, py), (self.left, py), &ink);
            svg.text(
                (self.left - 7.0, py + 4.0),
                11.0,
                Anchor::End,
                0.0,
                &label(t),
            );
        }
        svg.rect(
            "frame",
            (self.left, self.top),
            (self.width, self.height),
            &ink,
        );
        let (x_title, y_title, title) = titles;
        svg.text(
            (self.left + 0.5 * self.width, self.top + self.height + 34.0),
            12.0,
            Anchor::Middle,
            0.0,
            x_title,
        );
        svg.text(
            (self.left - 42.0, self.top + 0.5 * self.height),
            12.0,
            Anchor::Middle,
            -90.0,
            y_title,
        );
        svg.text(
            (self.left + 0.5 * self.width, self.top - 10.0),
            13.0,
            Anchor::Middle,
            0.0,
            title,
        );
    }
}

/// About `count` round tick values covering `[lo, hi]` (steps of 1, 2 or 5
/// times a power of ten).
pub fn ticks(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo || count == 0 {
        return Vec::new();
    }
    let raw = (hi - lo) / count as f64;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * power)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * power);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = ticks(0.0, 0.17, 4);
        assert!(t.len() >= 3 && t[0] == 0.0 && *t.last().unwrap_or(&1.0) <= 0.17);
        assert!(ticks(1.0, 1.0, 4).is_empty());
    }

    #[test]
    fn panel_maps_corners_and_flips_y() {
        let p = Panel {
            left: 10.0,
            top: 20.0,
            width: 100.0,
            height: 50.0,
            x: (0.0, 1.0),
            y: (0.0, 2.0),
        };
        assert_eq!(p.at(0.0, 0.0), (10.0, 70.0));
        assert_eq!(p.at(1.0, 2.0), (110.0, 20.0));
    }

    #[test]
    fn text_is_escaped() {
        let mut svg = Svg::new(10.0, 10.0);
        svg.text((0.0, 0.0), 10.0, Anchor::Start, 0.0, "a<b & \"c\"");
        assert!(svg.finish().contains("a&lt;b &amp; &quot;c&quot;"));
    }
}
