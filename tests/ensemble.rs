//! `flip ensemble` without its scheduler: the plan (members' scenes, the
//! same for the same seed), the spec's errors naming their fields, and the
//! reduction of members' rasters into the maps (members given done records
//! and rasters by hand, so no bake and no Python runs). The bakes on Ray
//! and in the local pool are python/tests/test_ensemble.py's.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

fn flip() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flip"))
}

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/breach_valley")
}

/// The sample's spec with `edit` applied, written beside a copy of its
/// scene and DEM in `dir`.
fn spec_in(dir: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    for f in ["scene_breach.json", "valley.asc", "valley.prj"] {
        std::fs::copy(sample().join(f), dir.join(f)).unwrap();
    }
    let mut spec: Value =
        serde_json::from_str(&std::fs::read_to_string(sample().join("ensemble.json")).unwrap())
            .unwrap();
    edit(&mut spec);
    let p = dir.join("spec.json");
    std::fs::write(&p, serde_json::to_string_pretty(&spec).unwrap()).unwrap();
    p
}

fn run(args: &[&Path], extra: &[&str]) -> std::process::Output {
    let mut c = flip();
    c.arg("ensemble");
    for a in args {
        c.arg(a);
    }
    c.args(extra).output().unwrap()
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn the_same_seed_plans_the_same_members_and_each_scene_carries_its_draws() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_in(dir.path(), |_| {});
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let o = run(&[&spec, Path::new("-o"), out], &["--plan-only"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let e = read_json(&a.join("ensemble.json"));
    let members = e["members"].as_array().unwrap();
    assert_eq!(members.len(), 20);
    let mut strata = Vec::new();
    for m in members {
        let d = m["dir"].as_str().unwrap();
        let sa = std::fs::read(a.join(d).join("scene.json")).unwrap();
        assert_eq!(
            sa,
            std::fs::read(b.join(d).join("scene.json")).unwrap(),
            "{d}"
        );
        let scene: Value = serde_json::from_slice(&sa).unwrap();
        let w = m["parameters"]["breach_width"].as_f64().unwrap();
        let n = m["parameters"]["manning_n"].as_f64().unwrap();
        assert_eq!(scene["obstacles"][1]["breach"]["width"].as_f64(), Some(w));
        assert_eq!(scene["physics"]["manning_n"].as_f64(), Some(n));
        assert!((0.02..=0.06).contains(&n), "{n} outside the truncation");
        assert_eq!(scene["output"]["frames"], 121, "the spec's `set`");
        // The DEM by an absolute path: a member bakes from its own folder.
        let dem = scene["obstacles"][0]["dem"].as_str().unwrap();
        assert!(
            Path::new(dem).is_absolute() && Path::new(dem).is_file(),
            "{dem}"
        );
        strata.push(((w - 8.0) / 24.0 * 20.0) as usize);
        assert_eq!(m["status"], "pending");
    }
    strata.sort();
    assert_eq!(
        strata,
        (0..20).collect::<Vec<_>>(),
        "one width per 1/20 stratum"
    );
    // Another seed, other members.
    let other = spec_in(dir.path(), |s| s["seed"] = json!(1960));
    let c = dir.path().join("c");
    assert!(run(&[&other, Path::new("-o"), &c], &["--plan-only"])
        .status
        .success());
    assert_ne!(
        std::fs::read(c.join("members/0000/scene.json")).unwrap(),
        std::fs::read(a.join("members/0000/scene.json")).unwrap()
    );
}

#[test]
fn a_bad_spec_names_its_field_and_writes_nothing() {
    let cases: Vec<(&str, Box<dyn Fn(&mut Value)>, &str)> = vec![
        (
            "unknown field",
            Box::new(|s| s["memebrs"] = json!(3)),
            "memebrs",
        ),
        (
            "no members",
            Box::new(|s| s["members"] = json!(0)),
            "members",
        ),
        (
            "pointer past the obstacles",
            Box::new(|s| s["parameters"][0]["path"] = json!("/obstacles/5/breach/width")),
            "parameters[0].path",
        ),
        (
            "normal without spread",
            Box::new(|s| s["parameters"][1]["distribution"]["normal"]["sd"] = json!(0)),
            "parameters[1].distribution",
        ),
        (
            "a quantile of 1",
            Box::new(|s| s["maps"]["quantiles"] = json!([0.5, 1.0])),
            "maps.quantiles[1]",
        ),
        (
            "draws the scene refuses",
            Box::new(|s| {
                s["parameters"][1]["distribution"] = json!({"uniform": {"min": -2, "max": -1}})
            }),
            "manning_n",
        ),
    ];
    for (what, edit, needle) in cases {
        let dir = tempfile::tempdir().unwrap();
        let spec = spec_in(dir.path(), edit);
        let out = dir.path().join("out");
        let o = run(&[&spec, Path::new("-o"), &out], &["--plan-only"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{what}: accepted");
        assert!(
            err.contains(needle),
            "{what}: does not name {needle}: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(!out.exists(), "{what}: wrote {}", out.display());
    }
}

fn asc(values_north_first: &[f32], ncols: usize) -> String {
    let nrows = values_north_first.len() / ncols;
    let mut s = format!(
        "ncols {ncols}\nnrows {nrows}\nxllcorner 500000\nyllcorner 4000000\ncellsize 4\nNODATA_value -9999\n"
    );
    for r in values_north_first.chunks(ncols) {
        let row: Vec<String> = r.iter().map(|v| v.to_string()).collect();
        s.push_str(&row.join(" "));
        s.push('\n');
    }
    s
}

fn body(path: &Path) -> Vec<f32> {
    let t = std::fs::read_to_string(path).unwrap();
    t.lines()
        .skip(6)
        .flat_map(|l| {
            l.split_whitespace()
                .map(|v| v.parse::<f32>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Three members whose rasters are given: the maps hold the probabilities
/// and type-1 quantiles worked out by hand, and no bake runs for members
/// whose records say done.
#[test]
fn done_members_are_reduced_into_the_maps_worked_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_in(dir.path(), |s| {
        s["members"] = json!(3);
        s["maps"] = json!({"depths": [0.5], "quantiles": [0.5, 0.95]});
    });
    let out = dir.path().join("out");
    assert!(run(&[&spec, Path::new("-o"), &out], &["--plan-only"])
        .status
        .success());
    // Members to bake and no scheduler: named before any work starts.
    let o = run(
        &[&spec, Path::new("-o"), &out],
        &["--python", "/nonexistent/python"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("/nonexistent/python") && err.contains("--python"),
        "{err}"
    );
    // Two columns, one row: column 0 wet in every member, column 1 in one.
    let depths = [[1.0, 0.0], [0.2, 0.0], [2.0, 0.7]];
    let arrivals = [[10.0, -9999.0], [30.0, -9999.0], [20.0, 40.0]];
    for k in 0..3 {
        let m = out.join(format!("members/000{k}"));
        let flood = m.join("flood");
        std::fs::create_dir_all(&flood).unwrap();
        std::fs::write(flood.join("max_depth.asc"), asc(&depths[k], 2)).unwrap();
        std::fs::write(flood.join("arrival_time.asc"), asc(&arrivals[k], 2)).unwrap();
        std::fs::write(
            m.join("record.json"),
            json!({"status": "done", "flood": "flood", "attempts": 1}).to_string(),
        )
        .unwrap();
    }
    // The scheduler must not be started: no member is left to bake.
    let o = run(
        &[&spec, Path::new("-o"), &out],
        &["--python", "/nonexistent/python"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("3 done, 0 to bake"), "{err}");
    let maps = out.join("maps");
    assert_eq!(
        body(&maps.join("p_depth_gt_0.5.asc")),
        vec![2.0 / 3.0, 1.0 / 3.0]
    );
    // ranks ceil(q 3) - 1: 1 (q 0.5), 2 (q 0.95)
    assert_eq!(body(&maps.join("max_depth_p50.asc")), vec![1.0, 0.0]);
    assert_eq!(body(&maps.join("max_depth_p95.asc")), vec![2.0, 0.7]);
    assert_eq!(
        body(&maps.join("arrival_time_p50.asc")),
        vec![20.0, -9999.0]
    );
    assert_eq!(
        body(&maps.join("arrival_time_p95.asc")),
        vec![30.0, -9999.0]
    );
    for ext in ["png", "tif"] {
        assert!(maps.join(format!("max_depth_p50.{ext}")).is_file(), "{ext}");
    }
    let e = read_json(&out.join("ensemble.json"));
    assert_eq!(e["complete"], true);
    assert_eq!(e["maps"]["arrival_time_p95"], "maps/arrival_time_p95.asc");
    // A member on another grid is refused, naming its file.
    std::fs::write(
        out.join("members/0002/flood/max_depth.asc"),
        asc(&[1.0, 2.0, 3.0], 3),
    )
    .unwrap();
    let o = run(
        &[&spec, Path::new("-o"), &out],
        &["--python", "/nonexistent/python"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("members/0002/flood/max_depth.asc") && err.contains("share"),
        "{err}"
    );
}
