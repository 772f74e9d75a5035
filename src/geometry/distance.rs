//! Signed distances of the analytic solids, negative inside: an
//! axis-aligned box, an upright (y) capped cylinder, and an open glass (a
//! cylinder shell with a floor).

use nalgebra::Vector3;

/// Signed distance from `p` to the box `min..max`.
pub fn box_distance(p: &Vector3<f64>, min: &Vector3<f64>, max: &Vector3<f64>) -> f64 {
    let c = (min + max) * 0.5;
    let e = (max - min) * 0.5;
    let d = (p - c).abs() - e;
    let outside = Vector3::new(d.x.max(0.0), d.y.max(0.0), d.z.max(0.0)).norm();
    outside + d.max().min(0.0)
}

/// Signed distance from `p` to the upright capped cylinder of `radius`
/// about the vertical through `base`, from height `y0` up to `y1`.
pub fn cylinder_distance(p: &Vector3<f64>, base: &Vector3<f64>, radius: f64, y0: f64, y1: f64) -> f64 {
    let dr = ((p.x - base.x).powi(2) + (p.z - base.z).powi(2)).sqrt() - radius;
    let dy = (y0 - p.y).max(p.y - y1);
    let outside = (dr.max(0.0).powi(2) + dy.max(0.0).powi(2)).sqrt();
    outside + dr.max(dy).min(0.0)
}

/// Signed distance from `p` to an open glass: inside `radius` and `height`
/// above the inside floor at `floor`, walls and floor `thickness` thick.
/// The outer cylinder minus the inside (open at the top); above the rim it
/// bounds the distance rather than giving it exactly.
pub fn glass_distance(p: &Vector3<f64>, floor: &Vector3<f64>, radius: f64, height: f64, thickness: f64) -> f64 {
    let outer = cylinder_distance(p, floor, radius + thickness, floor.y - thickness, floor.y + height);
    let inner = cylinder_distance(p, floor, radius, floor.y, floor.y + height + 2.0 * thickness);
    outer.max(-inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance_inside_beside_and_off_an_edge() {
        let (lo, hi) = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 2.0, 3.0));
        assert!((box_distance(&Vector3::new(0.5, 1.0, 1.5), &lo, &hi) + 0.5).abs() < 1e-12);
        assert!((box_distance(&Vector3::new(2.0, 1.0, 1.5), &lo, &hi) - 1.0).abs() < 1e-12);
        assert!((box_distance(&Vector3::new(2.0, 3.0, 1.5), &lo, &hi) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn cylinder_distance_off_the_wall_the_caps_and_the_rim() {
        let base = Vector3::new(1.0, 0.0, -1.0);
        let d = |x: f64, y: f64| cylinder_distance(&Vector3::new(1.0 + x, y, -1.0), &base, 0.5, 0.0, 2.0);
        assert!((d(0.0, 1.0) + 0.5).abs() < 1e-12, "axis: the wall is nearest");
        assert!((d(0.0, 1.9) + 0.1).abs() < 1e-12, "near the top cap");
        assert!((d(1.5, 1.0) - 1.0).abs() < 1e-12, "beside the wall");
        assert!((d(0.0, -0.25) - 0.25).abs() < 1e-12, "below the base");
        assert!((d(0.8, 2.4) - 0.5).abs() < 1e-12, "off the rim: 0.3 out, 0.4 up");
    }

    #[test]
    fn glass_distance_in_the_liquid_the_wall_and_the_floor() {
        let f = Vector3::zeros();
        let g = |x: f64, y: f64| glass_distance(&Vector3::new(x, y, 0.0), &f, 0.04, 0.1, 0.01);
        assert!((g(0.0, 0.05) - 0.04).abs() < 1e-12, "on the axis: the wall is 4 cm off");
        assert!((g(0.0, 0.005) - 0.005).abs() < 1e-12, "just above the inside floor");
        assert!((g(0.045, 0.05) + 0.005).abs() < 1e-12, "in the middle of the wall");
        assert!((g(0.0, -0.005) + 0.005).abs() < 1e-12, "in the middle of the floor");
        assert!((g(0.06, 0.05) - 0.01).abs() < 1e-12, "outside the wall");
    }
}
