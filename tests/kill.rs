//! A stage killed with SIGKILL at any point and run again with the same
//! command ends with the bytes of an uninterrupted run: `froth simulate`
//! (particle, state and bubble files), `froth surface` and `froth volume`.
//!
//! The test runs the binary and kills it at three kinds of point: just after
//! a frame's files are all in place (found by watching the output folder);
//! inside the write of a frame's first file, nothing of the frame in place;
//! inside the write of a later file, the frame's earlier files in place.
//! froth writes each file as `.<name>.tmp-<pid>` and renames it into place;
//! the test puts a named pipe at that name, so the write blocks once the
//! pipe is full and the kill lands inside it however loaded the machine is,
//! then leaves the bytes written under the temporary name, as a kill inside
//! a write does. (The VDB writer seeks, which a pipe cannot; its temporary
//! file is watched for instead, through the milliseconds of its encoding.)
//! Where each run stopped is read from the folder once it is dead, never
//! assumed, and every kind of point must be hit twice. Linux only: the pipe's
//! size is set with Linux's `F_SETPIPE_SZ`.
#![cfg(target_os = "linux")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;

/// Two polar liquids that mix, surface tension and bubbles: every file a
/// frame has, most of them tens of kilobytes (about 650 particles).
fn scene_text() -> String {
    common::TwoLiquids {
        name: "killed",
        frames: 6,
        spacing: 0.01,
        nucleation: 3e4,
        soda_top: 0.05,
        syrup_y: 0.07,
        syrup_gas: true,
        wall: 0.03,
    }
    .toml("")
}

const FRAMES: u32 = 6;
/// Frames of the volume stage, the slowest per frame.
const VOLUME_FRAMES: u32 = 4;

/// Where a run is killed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Point {
    /// Every file of a frame in place, none of the next frame's.
    AfterFrame,
    /// Inside the write of a frame's first file: nothing of the frame in
    /// place, its temporary file half written.
    FirstFile,
    /// Inside the write of a later file: the frame's earlier files in
    /// place, not this one nor any after it.
    LaterFile,
}

/// A named pipe where a run will write a temporary file, so the test can
/// kill it inside that write whatever the machine's load: the pipe holds
/// 4 KB; froth's write fills it and waits for the test to read, which reads
/// one pipe-full and kills the run, still writing, with at least 4 KB of
/// the file unwritten.
mod trap {
    use std::ffi::{c_char, c_int, CString};
    use std::fs::File;
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::io::AsRawFd;
    use std::path::Path;

    extern "C" {
        fn mkfifo(path: *const c_char, mode: u32) -> c_int;
        fn fcntl(fd: c_int, cmd: c_int, ...) -> c_int;
    }

    /// Linux's `F_SETPIPE_SZ`.
    const SET_PIPE_SIZE: c_int = 1031;
    /// The pipe's size: one page, Linux's smallest.
    pub const PIPE: usize = 4096;

    /// The pipe at `path`, opened for reading and writing (which does not
    /// wait for a writer), its buffer cut to [`PIPE`] bytes.
    pub fn set(path: &Path) -> File {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let c = CString::new(path.as_os_str().as_bytes()).unwrap();
        // SAFETY: `c` is a NUL-terminated path that outlives the call.
        let made = unsafe { mkfifo(c.as_ptr(), 0o600) };
        assert_eq!(made, 0, "mkfifo {}: {}", path.display(), std::io::Error::last_os_error());
        let f = std::fs::OpenOptions::new().read(true).write(true).open(path).unwrap();
        // SAFETY: an open descriptor and an integer argument, as fcntl wants.
        let sized = unsafe { fcntl(f.as_raw_fd(), SET_PIPE_SIZE, PIPE as c_int) };
        assert!(sized >= PIPE as c_int, "F_SETPIPE_SZ: {}", std::io::Error::last_os_error());
        f
    }
}

/// A stage as the test runs it: its command, per frame the files it writes
/// in the order it writes them (relative to the output folder), and the
/// folder of an uninterrupted run, whose file sizes say which writes a trap
/// can stop.
struct Stage {
    args: Vec<String>,
    out: PathBuf,
    files: fn(u32) -> Vec<String>,
    frames: u32,
    whole: PathBuf,
    /// Its writer seeks, so no pipe can stand for its files.
    seeks: bool,
}

fn simulate_files(f: u32) -> Vec<String> {
    vec![
        format!("state/state.{f:04}.bin"),
        format!("bubbles/bubbles.{f:04}.ply"),
        format!("particles/fluid.{f:04}.ply"),
    ]
}

/// Each mesh's include, OBJ, then PLY; the meshes in order.
fn surface_files(f: u32) -> Vec<String> {
    ["soda", "syrup", "interface"]
        .iter()
        .flat_map(|m| ["inc", "obj", "ply"].map(|e| format!("surface/{m}.{f:04}.{e}")))
        .collect()
}

fn volume_files(f: u32) -> Vec<String> {
    vec![format!("volume/killed.{f:04}.vdb")]
}

fn temporary(out: &Path, file: &str, pid: u32) -> PathBuf {
    let p = out.join(file);
    let name = p.file_name().unwrap().to_string_lossy().to_string();
    p.with_file_name(format!(".{name}.tmp-{pid}"))
}

impl Stage {
    fn new(stage: &str, out: &Path, files: fn(u32) -> Vec<String>, frames: u32, whole: &Path) -> Stage {
        let scene = out.join("killed.toml");
        std::fs::create_dir_all(out).unwrap();
        std::fs::write(&scene, scene_text()).unwrap();
        let args = ["--threads", "1", stage, scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
        let mut args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        args.extend(["--frames".to_string(), format!("1-{frames}")]);
        Stage { args, out: out.to_path_buf(), files, frames, whole: whole.to_path_buf(), seeks: stage == "volume" }
    }

    fn spawn(&self) -> Child {
        Command::new(env!("CARGO_BIN_EXE_froth"))
            .args(&self.args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    }

    fn run_to_end(&self) {
        let o = Command::new(env!("CARGO_BIN_EXE_froth")).args(&self.args).output().unwrap();
        assert!(o.status.success(), "{:?}: {}", self.args, String::from_utf8_lossy(&o.stderr));
    }

    fn exists(&self, file: &str) -> bool {
        self.out.join(file).exists()
    }

    fn done(&self, f: u32) -> bool {
        self.exists((self.files)(f).last().unwrap())
    }

    fn first_not_done(&self) -> Option<u32> {
        (1..=self.frames).find(|&f| !self.done(f))
    }

    /// The file of frame `f` a trap at `point` stops, by its index: one
    /// the uninterrupted run wrote with at least three pipe-fulls, so the
    /// write cannot end while the test reads one.
    fn target(&self, point: Point, f: u32) -> Option<usize> {
        let big = |i: &usize| {
            let size = std::fs::metadata(self.whole.join(&(self.files)(f)[*i])).unwrap().len();
            size >= 3 * trap::PIPE as u64
        };
        let n = (self.files)(f).len();
        match point {
            Point::FirstFile => Some(0).filter(big),
            Point::LaterFile => (1..n).rev().find(big),
            Point::AfterFrame => None,
        }
    }

    /// Run the stage and kill it at `point` (the first frame where it can
    /// be), then find from the folder whether it stopped there.
    fn kill_at(&self, point: Point) -> Option<(Point, u32)> {
        let first = self.first_not_done()?;
        if point == Point::AfterFrame {
            // After the last frame there is nothing to kill.
            return (first < self.frames).then(|| self.kill_after(first)).flatten();
        }
        // A frame whose trapped file and those after it are not there yet
        // (a file an earlier run left would prove nothing of this one).
        let fresh = |f: u32, i: usize| (self.files)(f)[i..].iter().all(|n| !self.exists(n));
        let (f, i) =
            (first..=self.frames).find_map(|f| self.target(point, f).filter(|&i| fresh(f, i)).map(|i| (f, i)))?;
        if self.seeks {
            self.kill_in_temporary(f, i)
        } else {
            self.kill_in_write(f, i)
        }
    }

    /// Kill the stage inside its write of frame `f`'s file `i`, through a
    /// pipe at the file's temporary name; where it stopped.
    fn kill_in_write(&self, f: u32, i: usize) -> Option<(Point, u32)> {
        let mut child = self.spawn();
        let file = &(self.files)(f)[i];
        let tmp = temporary(&self.out, file, child.id());
        let pipe = trap::set(&tmp);
        let mut reader = pipe.try_clone().unwrap();
        let read = std::thread::spawn(move || {
            let mut buf = vec![0u8; trap::PIPE];
            let n = std::io::Read::read(&mut reader, &mut buf).unwrap();
            buf.truncate(n);
            buf
        });
        while !read.is_finished() {
            if let Some(status) = child.try_wait().unwrap() {
                std::io::Write::write_all(&mut &pipe, b"!").unwrap();
                read.join().unwrap();
                panic!("{:?} ended ({status}) without writing {file}", self.args);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        // What a kill inside the write leaves: the start of the file under
        // its temporary name.
        let start = read.join().unwrap();
        drop(pipe);
        std::fs::remove_file(&tmp).unwrap();
        std::fs::write(&tmp, start).unwrap();
        let files = (self.files)(f);
        let before_in_place = files[..i].iter().all(|n| self.exists(n));
        let rest_missing = files[i..].iter().all(|n| !self.exists(n));
        let point = if i == 0 { Point::FirstFile } else { Point::LaterFile };
        (before_in_place && rest_missing).then_some((point, f))
    }

    /// Kill the stage as soon as the temporary file of frame `f`'s file
    /// `i` appears: for a writer that seeks (the VDB writer goes back to
    /// fill in offsets), which a pipe cannot hold. Its window is the
    /// file's whole encoding, milliseconds.
    fn kill_in_temporary(&self, f: u32, i: usize) -> Option<(Point, u32)> {
        let mut child = self.spawn();
        let file = &(self.files)(f)[i];
        let tmp = temporary(&self.out, file, child.id());
        while !tmp.exists() {
            if let Some(status) = child.try_wait().unwrap() {
                assert!(status.success(), "{:?} failed", self.args);
                return None;
            }
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let files = (self.files)(f);
        let in_write = tmp.exists() && files[i..].iter().all(|n| !self.exists(n));
        in_write.then_some((if i == 0 { Point::FirstFile } else { Point::LaterFile }, f))
    }

    /// Kill the stage as soon as frame `f` is done; where it stopped.
    fn kill_after(&self, f: u32) -> Option<(Point, u32)> {
        let mut child = self.spawn();
        let pid = child.id();
        while !self.done(f) {
            if let Some(status) = child.try_wait().unwrap() {
                panic!("{:?} ended ({status}) before frame {f} was done", self.args);
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        // Killed while it worked on the next frame, before writing any of it.
        let next = (self.files)(f + 1);
        let untouched = next.iter().all(|n| !self.exists(n) && !temporary(&self.out, n, pid).exists());
        untouched.then_some((Point::AfterFrame, f))
    }
}

/// Kill the stage at each point in turn until every point was hit twice
/// (or four rounds went by); run it once more to its end; return the
/// points hit.
fn kill_until_done(stage: &Stage, points: &[Point]) -> Vec<(Point, u32)> {
    let mut hits: Vec<(Point, u32)> = Vec::new();
    for &p in points.iter().cycle().take(4 * points.len()) {
        if points.iter().all(|p| hits.iter().filter(|(h, _)| h == p).count() >= 2) {
            break;
        }
        hits.extend(stage.kill_at(p));
    }
    stage.run_to_end();
    eprintln!("{}: killed at {hits:?}", stage.args[2]);
    hits
}

/// Every point of `points` was hit twice.
fn assert_hit(hits: &[(Point, u32)], points: &[Point]) {
    for p in points {
        let n = hits.iter().filter(|(h, _)| h == p).count();
        assert!(n >= 2, "runs killed at {p:?}: {n}, not 2; hits {hits:?}");
    }
}

/// The files of the folder `sub` of `dir`, named `sub/<file>`, and apart
/// from them its temporary files.
fn listing(dir: &Path, sub: &str) -> (Vec<String>, Vec<String>) {
    let mut files = Vec::new();
    let mut temps = Vec::new();
    for e in std::fs::read_dir(dir.join(sub)).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        if name.starts_with('.') {
            assert!(name.contains(".tmp-"), "{sub}/{name} is neither a frame file nor a temporary one");
            temps.push(name);
        } else {
            files.push(format!("{sub}/{name}"));
        }
    }
    files.sort();
    (files, temps)
}

/// The same frame files, byte for byte, in the folders `sub` of `a` and `b`.
fn assert_same_files(a: &Path, b: &Path, sub: &str) -> usize {
    let (fa, _) = listing(a, sub);
    let (fb, _) = listing(b, sub);
    assert_eq!(fa, fb, "{sub}: the same files");
    for f in &fa {
        assert!(std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(), "{f} differs");
    }
    fa.len()
}

fn root() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| common::scratch("kill")).clone()
}

/// The uninterrupted simulation, once.
fn reference() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = root().join("reference");
        let _ = std::fs::remove_dir_all(&dir);
        Stage::new("simulate", &dir, simulate_files, FRAMES, &dir).run_to_end();
        dir
    })
}

/// A fresh folder holding the reference's particle cache.
fn with_cache(name: &str) -> PathBuf {
    let dir = root().join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("particles")).unwrap();
    for e in std::fs::read_dir(reference().join("particles")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.join("particles").join(e.file_name())).unwrap();
    }
    dir
}

/// Kill `stage` at `points` until each was hit twice, finish it, and
/// compare the folders `subs` with the uninterrupted run's: the same
/// files, byte for byte, beside one half-written temporary file per trap.
fn killed_and_resumed(stage: &Stage, points: &[Point], subs: &[&str], files: usize) {
    let hits = kill_until_done(stage, points);
    assert_hit(&hits, points);
    let mut temps = 0;
    for sub in subs {
        assert_eq!(assert_same_files(&stage.whole, &stage.out, sub), files, "{sub}");
        temps += listing(&stage.out, sub).1.len();
    }
    let trapped = hits.iter().filter(|(p, _)| *p != Point::AfterFrame).count();
    assert_eq!(temps, trapped, "one temporary file left by each kill inside a write");
}

const EVERY_POINT: [Point; 3] = [Point::FirstFile, Point::AfterFrame, Point::LaterFile];

#[test]
fn simulate_killed_anywhere_resumes_to_the_same_bytes() {
    let dir = root().join("simulate");
    let _ = std::fs::remove_dir_all(&dir);
    let stage = Stage::new("simulate", &dir, simulate_files, FRAMES, reference());
    killed_and_resumed(&stage, &EVERY_POINT, &["particles", "state", "bubbles"], FRAMES as usize);
}

#[test]
fn surface_killed_anywhere_resumes_to_the_same_bytes() {
    let (whole, killed) = (with_cache("surface-whole"), with_cache("surface-killed"));
    Stage::new("surface", &whole, surface_files, FRAMES, &whole).run_to_end();
    let stage = Stage::new("surface", &killed, surface_files, FRAMES, &whole);
    killed_and_resumed(&stage, &EVERY_POINT, &["surface"], 9 * FRAMES as usize);
}

#[test]
fn volume_killed_anywhere_resumes_to_the_same_bytes() {
    let (whole, killed) = (with_cache("volume-whole"), with_cache("volume-killed"));
    Stage::new("volume", &whole, volume_files, VOLUME_FRAMES, &whole).run_to_end();
    let stage = Stage::new("volume", &killed, volume_files, VOLUME_FRAMES, &whole);
    // One file a frame: no later file.
    killed_and_resumed(&stage, &[Point::FirstFile, Point::AfterFrame], &["volume"], VOLUME_FRAMES as usize);
}
