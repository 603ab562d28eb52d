//! The files every HTML page of rollgen loads, bundled into the binary and written into the
//! output folder's `assets/` (so a page opens from the file system with no network).
//!
//! Vendored (see `assets/vendor/README.md` for versions and how they were made): KaTeX (its
//! script, style sheet and WOFF2 fonts) and three.js (an IIFE bundle defining `THREE`).
//! Ours: `rollgen.css`, `rollgen.js` (formulas, sortable tables) and `scene.js` (the 3-D view).

use crate::output::OutDir;

macro_rules! asset {
    ($rel:literal) => {
        ($rel, include_bytes!(concat!("assets/", $rel)) as &[u8])
    };
}

/// Every bundled file, by its path under `assets/`.
pub const ASSETS: &[(&str, &[u8])] = &[
    asset!("rollgen.css"),
    asset!("rollgen.js"),
    asset!("scene.js"),
    asset!("vendor/README.md"),
    asset!("vendor/katex/LICENSE"),
    asset!("vendor/katex/katex.min.css"),
    asset!("vendor/katex/katex.min.js"),
    asset!("vendor/katex/fonts/KaTeX_AMS-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Caligraphic-Bold.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Caligraphic-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Fraktur-Bold.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Fraktur-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Main-Bold.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Main-BoldItalic.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Main-Italic.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Main-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Math-BoldItalic.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Math-Italic.woff2"),
    asset!("vendor/katex/fonts/KaTeX_SansSerif-Bold.woff2"),
    asset!("vendor/katex/fonts/KaTeX_SansSerif-Italic.woff2"),
    asset!("vendor/katex/fonts/KaTeX_SansSerif-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Script-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Size1-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Size2-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Size3-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Size4-Regular.woff2"),
    asset!("vendor/katex/fonts/KaTeX_Typewriter-Regular.woff2"),
    asset!("vendor/three/LICENSE"),
    asset!("vendor/three/three.iife.min.js"),
];

/// Write every bundled file into `OUT/assets/` (unchanged files are recognised by content
/// and left alone by [`OutDir`]).
pub fn write_assets(out: &mut OutDir) -> Result<(), String> {
    for (rel, bytes) in ASSETS {
        out.write(&format!("assets/{rel}"), bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_font_the_style_sheet_names_in_woff2_is_bundled() {
        let css = std::str::from_utf8(
            super::ASSETS
                .iter()
                .find(|a| a.0.ends_with("katex.min.css"))
                .unwrap()
                .1,
        )
        .unwrap();
        let mut named = 0;
        for part in css.split("url(").skip(1) {
            let url = &part[..part.find(')').unwrap()];
            if url.ends_with(".woff2") {
                named += 1;
                let rel = format!("vendor/katex/{url}");
                assert!(super::ASSETS.iter().any(|a| a.0 == rel), "{rel} is not bundled");
            }
        }
        assert_eq!(named, 20);
    }
}
