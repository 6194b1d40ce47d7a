//! Substeps of a frame from the CFL condition: no particle travels more than
//! `cfl` cells per substep. Bridson's bound adds sqrt(5 h |g|) to the speed so
//! a fluid at rest does not take one huge first step under gravity. A frame
//! is split into equal substeps so frame times are hit exactly.

/// Number of equal substeps for a frame of length `frame_dt`.
pub fn substeps(frame_dt: f64, max_speed: f64, cell_size: f64, gravity: f64, cfl: f64) -> u64 {
    let u = max_speed + (5.0 * cell_size * gravity.abs()).sqrt();
    if !(u.is_finite()) {
        return u64::MAX;
    }
    let dt_max = cfl * cell_size / u.max(1e-9);
    (frame_dt / dt_max).ceil().max(1.0) as u64
}

#[cfg(test)]
mod tests {
    #[test]
    fn faster_flows_take_more_substeps() {
        let slow = super::substeps(1.0 / 30.0, 0.0, 0.05, 9.81, 2.0);
        let fast = super::substeps(1.0 / 30.0, 20.0, 0.05, 9.81, 2.0);
        assert_eq!(slow, 1);
        assert!(fast >= 7, "{fast}");
        assert_eq!(super::substeps(1.0, f64::NAN, 0.05, 9.81, 2.0), u64::MAX);
    }
}
