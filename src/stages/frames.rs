//! What every stage shares: frame ranges, frame file names, progress.
//!
//! Frame files are `<out>/<kind>/<name>.<frame:04>.<ext>`; frame `f` is
//! time `(f - 1) / fps`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `<out>/<kind>/<name>.<frame:04>.<ext>`
pub fn frame_path(out: &Path, kind: &str, name: &str, frame: u32, ext: &str) -> PathBuf {
    out.join(kind).join(format!("{name}.{frame:04}.{ext}"))
}

/// Parse `A-B` or `A` into an inclusive range within `1..=last`.
pub fn parse_range(spec: &str, last: u32) -> Result<(u32, u32), String> {
    let parse = |s: &str| s.trim().parse::<u32>().map_err(|_| format!("--frames {spec}: `{s}` is not a frame number"));
    let (a, b) = match spec.split_once('-') {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let a = parse(spec)?;
            (a, a)
        }
    };
    if a < 1 || b < a {
        return Err(format!("--frames {spec}: expected A-B with 1 <= A <= B"));
    }
    if b > last {
        return Err(format!("--frames {spec}: the scene ends at frame {last} (scene.frames)"));
    }
    Ok((a, b))
}

/// Progress of a frame loop: a bar on a terminal, plain lines otherwise.
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    first: u32,
    last: u32,
    last_tick: Instant,
}

impl Progress {
    pub fn new(stage: &str, first: u32, last: u32) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new((last - first + 1) as u64);
            b.set_style(
                ProgressStyle::with_template(&format!(
                    "{stage} [{{bar:30}}] frame {{pos}}/{{len}} {{msg}} ETA {{eta}}"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b
        });
        Progress { bar, start: Instant::now(), first, last, last_tick: Instant::now() }
    }

    /// Within a frame: update the message at most a few times a second.
    pub fn tick(&mut self, msg: impl FnOnce() -> String) {
        if let Some(b) = &self.bar {
            if self.last_tick.elapsed().as_millis() > 200 {
                b.set_message(msg());
                self.last_tick = Instant::now();
            }
        }
    }

    /// A frame finished.
    pub fn frame_done(&mut self, frame: u32, line: &str) {
        let done = (frame - self.first + 1) as f64;
        let total = (self.last - self.first + 1) as f64;
        let el = self.start.elapsed().as_secs_f64();
        match &self.bar {
            Some(b) => {
                b.set_position(done as u64);
                b.set_message(line.to_string());
            }
            None => {
                let eta = el / done * (total - done);
                eprintln!("frame {frame}/{} {line} elapsed {el:.1}s ETA {eta:.1}s", self.last);
            }
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }

    pub fn println(&self, line: &str) {
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("1-25", 25), Ok((1, 25)));
        assert_eq!(parse_range("7", 25), Ok((7, 7)));
        assert!(parse_range("0-3", 25).is_err());
        assert!(parse_range("5-3", 25).is_err());
        assert!(parse_range("1-30", 25).unwrap_err().contains("scene.frames"));
        assert!(parse_range("a-3", 25).is_err());
        assert_eq!(
            frame_path(Path::new("out/x"), "particles", "fluid", 7, "ply"),
            PathBuf::from("out/x/particles/fluid.0007.ply")
        );
    }
}
