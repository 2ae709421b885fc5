//! The replay page of a run: one self-contained HTML file that shows the run in 3D in a browser
//! (the bricks' real shapes, the supports, colour by speed or by dissipated energy, play/pause,
//! a time slider, an orbit camera), from the frames the run wrote (`docs/viewer.md`).
//!
//! The page is the run's data ([`data::ViewData`] as JSON) and the viewer script, a three.js
//! bundle built by npm from `viewer/` and embedded into this crate at build time when
//! `viewer/dist/viewer.js` exists ([`bundle`]); nothing is fetched when the page is viewed. A
//! talus built without the bundle still builds and runs: [`page`] then fails with
//! [`BUILD_HINT`].

#![warn(missing_docs)]

pub mod data;
pub mod supports;

use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/bundle.rs"));

/// The page's file name in the run folder.
pub const PAGE_FILE: &str = "view.html";

/// What to do when this talus was built without the viewer script.
pub const BUILD_HINT: &str = "this talus was built without the viewer's script: build it with \
     `npm ci --prefix viewer && npm run build --prefix viewer` (Node.js and npm needed), then \
     build talus again (`cargo build --release`)";

/// The viewer script embedded at build time, if `viewer/dist/viewer.js` existed then.
pub fn bundle() -> Option<&'static str> {
    BUNDLE
}

/// A page and what it holds.
#[derive(Clone, Debug)]
pub struct Page {
    /// The HTML text.
    pub html: String,
    /// Free bodies (bricks) replayed.
    pub bricks: usize,
    /// Frames replayed.
    pub frames: usize,
    /// Bytes of the run's data in the page (the rest is the viewer script).
    pub data_bytes: usize,
}

/// The replay page of the run folder `run_dir`.
pub fn page(run_dir: &Path) -> Result<Page, String> {
    let script = bundle().ok_or_else(|| BUILD_HINT.to_string())?;
    let data = data::read_run(run_dir)?;
    let json = serde_json::to_string(&data).map_err(|e| format!("cannot encode the page: {e}"))?;
    Ok(Page {
        html: assemble(&data.name, &json, script),
        bricks: data.ids.len(),
        frames: data.times.len(),
        data_bytes: json.len(),
    })
}

/// Writes the replay page of `run_dir` to `out`.
pub fn write(run_dir: &Path, out: &Path) -> Result<Page, String> {
    let p = page(run_dir)?;
    talus_core::output::write_atomic(out, p.html.as_bytes())
        .map_err(|e| format!("cannot write the page: {e}"))?; // `e` names the file
    Ok(p)
}

/// The HTML page: the data in an inert JSON script element, then the viewer script.
fn assemble(title: &str, json: &str, script: &str) -> String {
    // Inside <script>, only `</script` (any case) ends the element early; `<\/` means `</` to
    // JSON (an escaped solidus) and to JavaScript in the strings, regular expressions and
    // comments where such text can occur.
    let guard = |s: &str| {
        let mut out = String::with_capacity(s.len());
        let mut rest = s;
        while let Some(k) = rest.find("</") {
            let after = &rest[k + 2..];
            let ends = after.len() >= 6 && after.as_bytes()[..6].eq_ignore_ascii_case(b"script");
            out.push_str(&rest[..k]);
            out.push_str(if ends { "<\\/" } else { "</" });
            rest = after;
        }
        out.push_str(rest);
        out
    };
    let title: String = title
        .chars()
        .map(|c| match c {
            '<' => "&lt;".into(),
            '>' => "&gt;".into(),
            '&' => "&amp;".into(),
            c => c.to_string(),
        })
        .collect();
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <link rel=\"icon\" href=\"data:,\">\n\
         <title>{title}: replay</title>\n</head>\n<body>\n\
         <script id=\"talus-run\" type=\"application/json\">{}</script>\n\
         <script>{}</script>\n</body>\n</html>\n",
        guard(json),
        guard(script)
    )
}

#[cfg(test)]
mod tests;
