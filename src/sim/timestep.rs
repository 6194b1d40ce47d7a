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

/// Substeps a frame may take, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubstepCap {
    pub cap: u32,
    /// Whether the cap was derived (`physics.max_substeps` absent).
    pub derived: bool,
    /// The scene's fastest plausible speed, m/s (`Scene::plausible_speed`).
    pub plausible_speed: f64,
}

/// The derived cap never falls below this (the fixed cap scenes had: a
/// run that fitted it still fits).
const CAP_FLOOR: u32 = 64;

/// Impacts, jets and a frame's last two half substeps: the derived cap
/// allows twice the substeps the plausible speed needs.
const CAP_HEADROOM: f64 = 2.0;

/// The substep cap per frame: `physics.max_substeps`, or, when it is
/// absent, twice the substeps the scene's fastest plausible speed needs at
/// its `cfl`, at least 64. A fixed cap of 64 stopped fine, fast runs that
/// were not blowing up: 20 m/s at 1/128 m needs about 90 a frame at cfl 1.
pub fn substep_cap(scene: &crate::scene::Scene) -> SubstepCap {
    let v = scene.plausible_speed();
    if let Some(cap) = scene.physics.max_substeps {
        return SubstepCap {
            cap,
            derived: false,
            plausible_speed: v,
        };
    }
    let g_norm = scene.physics.gravity_norm();
    let dt = max_dt(v, scene.domain.cell_size, g_norm, scene.physics.cfl);
    let need = match dt > 0.0 {
        true => CAP_HEADROOM / (scene.output.fps * dt),
        false => f64::INFINITY,
    };
    SubstepCap {
        cap: need.ceil().clamp(CAP_FLOOR as f64, u32::MAX as f64) as u32,
        derived: true,
        plausible_speed: v,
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
    #[test]
    fn the_cap_follows_the_fastest_plausible_speed() {
        use crate::scene::Scene;
        use std::path::Path;
        let scene = |extra: &str| {
            let text = format!(
                r#"{{"domain":{{"min":[0,0,0],"max":[1,0.5,1],"cell_size":0.0078125}},
                   "fluid":[{{"box":{{"min":[0,0,0],"max":[0.5,0.5,0.5]}}}}]{extra}}}"#
            );
            Scene::parse(&text, Path::new("s.json")).unwrap()
        };
        // 1 m high: free fall 4.43 m/s, plausible 8.86; at 1/128 m and
        // 30 fps that needs 40.5 substeps a frame, 81 with the headroom.
        let cap = substep_cap(&scene(""));
        assert!((cap.plausible_speed - 2.0 * (2.0f64 * 9.81).sqrt()).abs() < 1e-9);
        assert_eq!((cap.cap, cap.derived), (81, true));
        // A 20 m/s source raises it: 40 m/s plausible.
        let fast = substep_cap(&scene(
            r#","sources":[{"box":{"min":[0,0,0.5],"max":[0.1,0.5,0.6]},"velocity":[20,0,0],"hydrograph":[[0,0.01],[1,0.01]]}]"#,
        ));
        assert!((fast.plausible_speed - 40.0).abs() < 1e-9);
        assert!(fast.cap > 2 * 88, "{fast:?}");
        // A coarse, slow scene keeps the floor; a set cap is the cap.
        let coarse = Scene::parse(
            r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25},"fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.5,0.5]}}]}"#,
            Path::new("s.json"),
        )
        .unwrap();
        assert_eq!(substep_cap(&coarse).cap, CAP_FLOOR);
        let set = substep_cap(&scene(r#","physics":{"max_substeps":7}"#));
        assert_eq!((set.cap, set.derived), (7, false));
    }
}
