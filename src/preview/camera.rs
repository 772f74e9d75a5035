//! The preview's cameras: POV-Ray's pinhole (`angle` the horizontal field
//! of view, square pixels, y up) and orthographic axis views, both in
//! froth's right-handed frame.
//!
//! POV-Ray is left-handed and froth negates z for it; a camera looking
//! from `eye` to `target` then sees froth's frame unmirrored, with
//! `right = forward x up` and `up` the y axis made perpendicular to the
//! view, which is what [`Camera::look`] builds: from the default camera on
//! the +z side, +x is to the right.

/// Which projection a [`Camera`] makes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Pinhole: pixels per metre at unit depth (the focal length in pixels).
    Perspective { focal: f64 },
    /// Parallel rays: pixels per metre at any depth.
    Orthographic { scale: f64 },
}

/// A camera over a `width` x `height` picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The eye (perspective) or the centre of the view (orthographic).
    pub eye: [f64; 3],
    /// Unit vectors: the view direction, the picture's right and up.
    pub forward: [f64; 3],
    pub right: [f64; 3],
    pub up: [f64; 3],
    pub projection: Projection,
    pub width: u32,
    pub height: u32,
}

/// A point on the picture: pixel position (x right, y down, pixel centres
/// at half-integers), depth along the view (m) and pixels per metre there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    pub x: f64,
    pub y: f64,
    pub depth: f64,
    pub scale: f64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 1e-12 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Nearest depth a perspective camera draws, m.
const NEAR: f64 = 1e-4;

impl Camera {
    /// The unit frame looking along `forward` with `sky` up: `right =
    /// forward x sky`, `up = right x forward`. A sky along the view falls
    /// back to -z (a view straight down has the front at the bottom).
    fn frame(forward: [f64; 3], sky: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let f = unit(forward).unwrap_or([0.0, 0.0, -1.0]);
        let r = unit(cross(f, sky)).or_else(|| unit(cross(f, [0.0, 0.0, -1.0]))).unwrap_or([1.0, 0.0, 0.0]);
        (f, r, cross(r, f))
    }

    /// POV-Ray's camera at `eye` looking at `target` with a horizontal
    /// field of view of `angle` degrees.
    pub fn look(eye: [f64; 3], target: [f64; 3], angle: f64, width: u32, height: u32) -> Camera {
        let (forward, right, up) = Camera::frame(sub(target, eye), [0.0, 1.0, 0.0]);
        let focal = 0.5 * width as f64 / (0.5 * angle.to_radians()).tan();
        Camera { eye, forward, right, up, projection: Projection::Perspective { focal }, width, height }
    }

    /// An orthographic view of the box `lo..hi` down `axis` (0 x, 1 y,
    /// 2 z) from its positive side, the box filling the picture with a
    /// margin of `margin` (1.15: 15% to spare) on its tighter side.
    pub fn axis(axis: usize, lo: [f64; 3], hi: [f64; 3], margin: f64, width: u32, height: u32) -> Camera {
        let mut forward = [0.0; 3];
        forward[axis.min(2)] = -1.0;
        let (forward, right, up) = Camera::frame(forward, [0.0, 1.0, 0.0]);
        let centre = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let half = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]).abs());
        let extent = |d: [f64; 3]| dot(half, d.map(f64::abs)).max(1e-6);
        let scale = (0.5 * width as f64 / extent(right)).min(0.5 * height as f64 / extent(up)) / margin;
        Camera { eye: centre, forward, right, up, projection: Projection::Orthographic { scale }, width, height }
    }

    /// Where `p` lands on the picture; `None` behind a perspective camera.
    pub fn project(&self, p: [f64; 3]) -> Option<Projected> {
        let d = sub(p, self.eye);
        let (xc, yc, depth) = (dot(d, self.right), dot(d, self.up), dot(d, self.forward));
        let scale = match self.projection {
            Projection::Perspective { focal } if depth > NEAR => focal / depth,
            Projection::Perspective { .. } => return None,
            Projection::Orthographic { scale } => scale,
        };
        let x = 0.5 * self.width as f64 + xc * scale;
        let y = 0.5 * self.height as f64 - yc * scale;
        Some(Projected { x, y, depth, scale })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_camera_sees_x_to_the_right_and_y_up() {
        let c = Camera::look([0.0, 0.0, 1.0], [0.0; 3], 90.0, 200, 100);
        let centre = c.project([0.0; 3]).unwrap();
        assert!((centre.x - 100.0).abs() < 1e-9 && (centre.y - 50.0).abs() < 1e-9);
        let right = c.project([1.0, 0.0, 0.0]).unwrap();
        // 90 degrees across: x = 1 at depth 1 is the picture's right edge.
        assert!((right.x - 200.0).abs() < 1e-9, "{right:?}");
        assert!(c.project([0.0, 0.5, 0.0]).unwrap().y < 50.0);
        assert!(c.project([0.0, 0.0, 2.0]).is_none());
    }

    #[test]
    fn axis_views_fit_the_box() {
        let (lo, hi) = ([0.0, 0.0, 0.0], [1.0, 0.5, 0.2]);
        let c = Camera::axis(2, lo, hi, 1.0, 100, 100);
        let a = c.project(lo).unwrap();
        let b = c.project(hi).unwrap();
        assert!((a.x - 0.0).abs() < 1e-9 && (b.x - 100.0).abs() < 1e-9, "{a:?} {b:?}");
        assert!(a.y > b.y);
        let top = Camera::axis(1, lo, hi, 1.0, 100, 100);
        // Looking down, the front (+z) is at the bottom.
        assert!(top.project([0.5, 0.0, 0.2]).unwrap().y > top.project([0.5, 0.0, 0.0]).unwrap().y);
        let side = Camera::axis(0, lo, hi, 1.0, 100, 100);
        assert!(side.project([0.0, 0.0, 0.0]).unwrap().x > side.project([0.0, 0.0, 0.2]).unwrap().x);
    }
}
