//! Substeps from the CFL condition: no particle travels more than `cfl`
//! cells per substep. Bridson's bound adds sqrt(5 h |g|) to the speed so a
//! fluid at rest does not take one huge first step under gravity. The
//! substep is chosen again before every substep from the maximum speed the
//! previous one read back (an impact jet cannot overrun a length fixed at
//! the start of the frame), and the last substeps of a frame are shaped so
//! that frame times are hit exactly without a sliver of a step.

/// Largest substep the CFL condition allows at `max_speed`.
pub fn max_dt(max_speed: f64, cell_size: f64, gravity: f64, cfl: f64) -> f64 {
    let u = max_speed + (5.0 * cell_size * gravity.abs()).sqrt();
    if !u.is_finite() {
        return 0.0;
    }
    cfl * cell_size / u.max(1e-9)
}

/// The next substep when `remaining` seconds are left in the frame: the
/// CFL step, the rest of the frame when it fits, or half of it when one CFL
/// step would leave less than another one behind.
pub fn next_dt(remaining: f64, max_speed: f64, cell_size: f64, gravity: f64, cfl: f64) -> f64 {
    let dt = max_dt(max_speed, cell_size, gravity, cfl);
    if remaining <= dt {
        remaining
    } else if remaining < 2.0 * dt {
        0.5 * remaining
    } else {
        dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faster_flows_take_shorter_substeps() {
        let frame = 1.0 / 30.0;
        assert_eq!(next_dt(frame, 0.0, 0.05, 9.81, 1.0), frame / 2.0);
        let fast = next_dt(frame, 20.0, 0.05, 9.81, 1.0);
        assert!(fast < frame / 7.0, "{fast}");
        assert_eq!(max_dt(f64::NAN, 0.05, 9.81, 1.0), 0.0);
    }

    #[test]
    fn substeps_add_up_to_the_frame() {
        let (frame, mut left, mut n) = (1.0 / 30.0, 1.0 / 30.0, 0);
        while left > 0.0 {
            let dt = next_dt(left, 3.0, 0.05, 9.81, 1.0);
            assert!(dt <= max_dt(3.0, 0.05, 9.81, 1.0) + 1e-15);
            left -= dt;
            n += 1;
        }
        assert!(left.abs() < 1e-15 * frame && n >= 3, "{left} {n}");
    }
}
