//! The checks of `[preview]`: picture size, what the colours show, the
//! colour bar's range and the splat size.

use super::{err, positive, Checked};
use crate::scene::origin::Loaded;
use crate::scene::schema::PREVIEW_COLORS;
use crate::scene::suggest::nearest;

/// `[preview]`: a size of 1 to 8192 pixels a side, a known `color_by`
/// (a `fraction:` of one of the scene's fluids), a finite increasing
/// `range`, a splat of more than 0 and at most 10 spacings.
pub(super) fn preview(l: &Loaded) -> Checked {
    let p = &l.scene.preview;
    if !(1..=8192).contains(&p.width) || !(1..=8192).contains(&p.height) {
        let message = format!("picture size {}x{} must be 1 to 8192 pixels a side", p.width, p.height);
        return Err(err(l, if (1..=8192).contains(&p.width) { "preview.height" } else { "preview.width" }, message));
    }
    color_by(l, &p.color_by)?;
    if let Some([lo, hi]) = p.range {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(err(l, "preview.range", format!("must be [min, max] with min < max, got [{lo}, {hi}]")));
        }
    }
    positive(l, "preview.splat", p.splat)?;
    if p.splat > 10.0 {
        return Err(err(l, "preview.splat", format!("{} spacings is more than 10", p.splat)));
    }
    Ok(())
}

/// `preview.color_by`: a word of [`PREVIEW_COLORS`], or `fraction:` and a
/// fluid's name; a near miss names the nearest.
fn color_by(l: &Loaded, c: &str) -> Checked {
    let fluids: Vec<&str> = l.scene.fluids.iter().map(|f| f.name.as_str()).collect();
    if let Some(name) = c.strip_prefix("fraction:") {
        if fluids.contains(&name) {
            return Ok(());
        }
        let hint = nearest(name, &fluids).map(|n| format!("; did you mean `fraction:{n}`?")).unwrap_or_default();
        let message = format!("no fluid named `{name}`{hint} (have: {})", fluids.join(", "));
        return Err(err(l, "preview.color_by", message));
    }
    if PREVIEW_COLORS[..4].contains(&c) {
        return Ok(());
    }
    let mut words: Vec<String> = PREVIEW_COLORS[..4].iter().map(|w| w.to_string()).collect();
    words.extend(fluids.iter().map(|f| format!("fraction:{f}")));
    let refs: Vec<&str> = words.iter().map(String::as_str).collect();
    let hint = nearest(c, &refs).map(|n| format!("; did you mean `{n}`?")).unwrap_or_default();
    let message = format!("unknown colouring `{c}`{hint} (fluid, speed, pressure, density or fraction:<fluid>)");
    Err(err(l, "preview.color_by", message))
}
