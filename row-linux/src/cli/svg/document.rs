//! The SVG document: its style sheet, definitions and body, and the
//! primitives every part of a picture is drawn with.

use super::*;

pub(super) const STYLE: &str = "\
text{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;font-size:11px;fill:#333}\
.t1{font-size:20px;font-weight:bold;fill:#111}.t2{font-size:13px;fill:#222}\
.sm{font-size:10px;fill:#555}.xs{font-size:9px;fill:#555}.lbl{font-size:11px;font-weight:bold}\
.end{text-anchor:end}.mid{text-anchor:middle}\
.frame{fill:none;stroke:#b0b0b0}.grid{stroke:#e6e6e6;stroke-width:1}\
.zero{stroke:#8a8a8a;stroke-width:0.8}.tick{stroke:#8a8a8a}\
.ground{fill:#f7f5ec}.gapz{fill:#ffcf80;fill-opacity:0.5}\
.stk{stroke:#2e7d32;stroke-width:2.8;stroke-linecap:round;fill:none}\
.stn{stroke:#9cc3a0;stroke-width:2.4;stroke-linecap:round;fill:none}\
.lod{stroke:#8d6e63;stroke-width:3;stroke-linecap:round;fill:none}\
.lodl{stroke:#8d6e63;stroke-width:0.8;fill:none}\
.leaf{stroke:#7cb342;stroke-width:0.9;fill:none}\
.weed{stroke:#b5a000;stroke-width:2.2;stroke-linecap:round;fill:none}\
.blade{stroke:#b5a000;stroke-width:0.9;fill:none}\
.fall{stroke:#6d4c41;stroke-width:2.4;stroke-linecap:round;fill:none}\
.ctr{stroke:#a0a0a0;stroke-width:1;stroke-dasharray:6 4;fill:none}\
.body{stroke:#3949ab;stroke-opacity:0.13;stroke-linecap:round;stroke-linejoin:round;fill:none}\
.truth{stroke:#212121;stroke-width:1.5;stroke-linejoin:round;fill:none}\
.measured{stroke:#f57c00;stroke-width:2.6;stroke-opacity:0.85;stroke-linecap:round;fill:none}\
.estimate{stroke:#1e88e5;stroke-width:1.5;stroke-linejoin:round;fill:none}\
.inv{fill:#e53935;fill-opacity:0.8}.vbg{fill:#fafafa}\
.foot{fill-opacity:0.12;stroke-width:1.2}\
.ev{stroke-width:1;stroke-dasharray:4 3;stroke-opacity:0.75;fill:none}\
.restart{stroke:#777;stroke-width:1;stroke-dasharray:2 3}";

/// An SVG document being written: definitions (clip paths) and body.
pub(super) struct Doc {
    pub(super) defs: String,
    pub(super) body: String,
    pub(super) clips: usize,
}

impl Doc {
    pub(super) fn new() -> Doc {
        Doc {
            defs: String::new(),
            body: String::new(),
            clips: 0,
        }
    }

    /// A clip path for the rectangle; returns its id.
    pub(super) fn clip(&mut self, x: f64, y: f64, w: f64, h: f64) -> String {
        self.clips += 1;
        let id = format!("clip{}", self.clips);
        let _ = write!(
            self.defs,
            "<clipPath id=\"{id}\"><rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\"/></clipPath>"
        );
        id
    }

    pub(super) fn push(&mut self, s: &str) {
        self.body.push_str(s);
    }

    pub(super) fn text(&mut self, x: f64, y: f64, class: &str, s: &str) {
        let _ = write!(
            self.body,
            "<text x=\"{x:.1}\" y=\"{y:.1}\" class=\"{class}\">{}</text>",
            escape(s)
        );
    }

    pub(super) fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, class: &str) {
        let _ = write!(
            self.body,
            "<line x1=\"{x0:.1}\" y1=\"{y0:.1}\" x2=\"{x1:.1}\" y2=\"{y1:.1}\" class=\"{class}\"/>"
        );
    }

    pub(super) fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, class: &str) {
        let _ = write!(
            self.body,
            "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" class=\"{class}\"/>"
        );
    }

    pub(super) fn finish(self, height: f64) -> String {
        let mut out = String::with_capacity(self.body.len() + self.defs.len() + 4096);
        let _ = write!(
            out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{PAGE_W}\" height=\"{height:.0}\" \
             viewBox=\"0 0 {PAGE_W} {height:.0}\">\n<style>{STYLE}</style>\n\
             <defs>{}</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n",
            self.defs
        );
        out.push_str(&self.body);
        out.push_str("</svg>\n");
        out
    }
}

pub(super) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Rough width of `s` in pixels at font size `size` (DejaVu Sans, the
/// widest of the fonts named).
pub(super) fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.6
}

/// Rough width of `s` in bold.
#[cfg(feature = "sim")]
pub(super) fn bold_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.69
}
