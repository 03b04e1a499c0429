//! The TrueType font of the PNGs xtask draws (plots, the FMU's model.png): DejaVu Sans, loaded
//! at run time (`HPIS_STUDY_FONT` overrides the path); if it is missing, pictures are drawn
//! without text, with a warning.

use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const FAMILY: &str = "sans-serif";

/// Register the font once; whether text can be drawn.
pub fn text_available() -> bool {
    static AVAILABLE: OnceLock<Result<(), String>> = OnceLock::new();
    AVAILABLE
        .get_or_init(|| {
            let path = std::env::var("HPIS_STUDY_FONT").unwrap_or_else(|_| FONT_PATH.into());
            let bytes = std::fs::read(&path).map_err(|e| format!("{path}: {e}"))?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FAMILY, FontStyle::Normal, bytes)
                .map_err(|_| format!("{path}: not a usable TrueType font"))
        })
        .is_ok()
}

/// Why text is missing (for the warning), if it is.
pub fn font_problem() -> Option<String> {
    if text_available() {
        None
    } else {
        let path = std::env::var("HPIS_STUDY_FONT").unwrap_or_else(|_| FONT_PATH.into());
        Some(format!(
            "cannot load the font {path}: plots are drawn without text \
             (install fonts-dejavu-core, or set HPIS_STUDY_FONT to a .ttf)"
        ))
    }
}

/// The font at `size` pixels.
pub fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}
