//! Fixtures shared by the controller's integration tests.

/// A flat panel 0.75 m ahead of the robot (the plane x = 0.75, 0.41 × 0.135 m) with a
/// horizontal handle bar 35 mm in front of it; every point is on the part.
pub fn panel_with_handle() -> (Vec<[f64; 3]>, Vec<bool>) {
    let mut pts = Vec::new();
    for iy in 0..30 {
        for iz in 0..10 {
            pts.push([0.75, -0.2 + iy as f64 * 0.0138, 0.95 + iz as f64 * 0.015]);
        }
    }
    for iy in 0..20 {
        pts.push([0.715, -0.09 + iy as f64 * 0.009, 1.02]);
    }
    let mask = vec![true; pts.len()];
    (pts, mask)
}
