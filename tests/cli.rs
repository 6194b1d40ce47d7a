//! The `flip` binary as a user meets it: bad scenes are refused with the
//! field named and no panic; output folders are protected; a missing GPU
//! driver is explained; a cache moved to another folder re-meshes and
//! re-maps byte for byte as where it was baked.

#[path = "common/shapes.rs"]
mod shapes;

use std::path::{Path, PathBuf};
use std::process::Command;

fn flip() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flip"))
}

const GOOD: &str = r#"{ "domain": { "min": [0,0,0], "max": [0.5,0.25,0.25], "cell_size": 0.0625 },
  "fluid": [ { "box": { "min": [0,0,0], "max": [0.125,0.25,0.125] } } ],
  "output": { "frames": 2 } }"#;

fn bake_scene(text: &str, dir: &Path) -> std::process::Output {
    let scene = dir.join("scene.json");
    std::fs::write(&scene, text).unwrap();
    flip()
        .args(["bake", "-q"])
        .arg(&scene)
        .arg("-o")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}

/// Smoke cases through the binary: every scene check is a unit test of
/// `scene.rs`; here a refused scene must exit non-zero, name the field and
/// the file, not panic and write nothing.
#[test]
fn bad_scenes_name_the_field_and_never_panic() {
    let cases: &[(&str, String, &str)] = &[
        (
            "malformed JSON",
            GOOD.replace("\"fluid\":", "\"fluid\" "),
            "line",
        ),
        (
            "fluid outside the domain",
            GOOD.replace("[0.125,0.25,0.125]", "[0.125,0.25,0.75]"),
            "fluid[0].box",
        ),
    ];
    for (what, text, needle) in cases {
        let dir = tempfile::tempdir().unwrap();
        let out = bake_scene(text, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{what}: exit 0");
        assert!(
            err.contains(needle),
            "{what}: message does not name {needle}: {err}"
        );
        assert!(
            err.contains("scene.json"),
            "{what}: message does not name the file: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: panic: {err}");
        assert!(!dir.path().join("out").exists(), "{what}: wrote output");
    }
}

#[test]
fn a_non_empty_folder_that_is_not_a_cache_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    std::fs::write(out_dir.join("thesis.txt"), "precious").unwrap();
    let out = bake_scene(GOOD, dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out_dir.join("thesis.txt")).unwrap(),
        "precious"
    );
    // A cache folder is rebaked in place without --force.
    let scene = dir.path().join("scene.json");
    let cache = dir.path().join("cache");
    for _ in 0..2 {
        let out = flip()
            .args(["bake", "-q"])
            .arg(&scene)
            .arg("-o")
            .arg(&cache)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(cache.join("points/frame_000002.ply").exists());
}

#[test]
fn no_adapter_error_says_how_to_get_one() {
    let out = without_gpu_driver(flip().arg("gpu")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "found an adapter without a driver?");
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The loader pointed at no driver (as on a render node without Mesa):
/// Vulkan finds nothing and the GL backend is not asked.
fn without_gpu_driver(cmd: &mut Command) -> &mut Command {
    cmd.env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
}

/// A CPU bake opens no adapter: `--backend cpu` and `auto` bake with no
/// driver visible, and their frames are byte for byte those of the same
/// bake where lavapipe is present; `--backend gpu` still explains how to
/// get a driver.
#[test]
fn cpu_bake_needs_no_gpu_driver_and_matches_the_bake_with_one() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, GOOD.replace("\"frames\": 2", "\"frames\": 4")).unwrap();
    let bake = |out: &str, backend: &str, driver: bool| {
        let mut cmd = flip();
        cmd.args(["bake", "-q", "--backend", backend])
            .arg(&scene)
            .arg("-o")
            .arg(dir.path().join(out));
        if !driver {
            without_gpu_driver(&mut cmd);
        }
        cmd.output().unwrap()
    };
    let frames = |out: &str| -> Vec<Vec<u8>> {
        (1..=4)
            .map(|f| {
                std::fs::read(dir.path().join(format!("{out}/points/frame_{f:06}.ply"))).unwrap()
            })
            .collect()
    };
    let reference = bake("with_driver", "auto", true);
    assert!(
        reference.status.success(),
        "{}",
        String::from_utf8_lossy(&reference.stderr)
    );
    for backend in ["cpu", "auto"] {
        let out = bake(backend, backend, false);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "--backend {backend} without a driver: {err}"
        );
        assert!(!err.contains("adapter"), "--backend {backend}: {err}");
        assert!(
            frames(backend) == frames("with_driver"),
            "--backend {backend}: frames differ"
        );
    }
    let out = bake("gpu", "gpu", false);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "--backend gpu baked without a driver"
    );
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
}

#[test]
fn ctrl_c_stops_after_the_current_frame_with_a_valid_cache() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, GOOD.replace("\"frames\": 2", "\"frames\": 100000")).unwrap();
    let cache = dir.path().join("cache");
    let mut child = flip()
        .args(["bake", "-q"])
        .arg(&scene)
        .arg("-o")
        .arg(&cache)
        .spawn()
        .unwrap();
    let third = cache.join("points/frame_000003.ply");
    let t0 = std::time::Instant::now();
    while !third.exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(third.exists(), "the bake never reached frame 3");
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "an interrupted bake must not exit 0");
    let c = flip::cache::Cache::open(&cache).unwrap();
    assert!(!c.manifest.complete);
    assert!(c.manifest.frames.len() >= 3);
    for e in &c.manifest.frames {
        assert_eq!(c.points(e.frame).unwrap().len() as u64, e.count);
    }
}

/// Every file under `dir`, relative to it, with its bytes.
fn tree(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_owned();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn copy_tree(from: &Path, to: &Path) {
    for (rel, bytes) in tree(from) {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{cmd:?}: {err}");
    err
}

#[test]
fn a_moved_cache_re_meshes_and_re_maps_byte_identically() {
    let t = tempfile::tempdir().unwrap();
    // The STL sits beside the scene's folder, named with `..`.
    let scenes = t.path().join("project/scenes");
    let meshes = t.path().join("project/meshes");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&meshes).unwrap();
    let block = shapes::cuboid([0.3, -0.1, -0.1], [0.41, 0.35, 0.1]);
    std::fs::write(
        meshes.join("block.stl"),
        flip::collision::stl::to_binary_stl(&block),
    )
    .unwrap();
    let scene = scenes.join("scene.json");
    std::fs::write(
        &scene,
        GOOD.replace(
            r#""output": { "frames": 2 }"#,
            r#""obstacles": [ { "stl": "../meshes/block.stl" } ],
  "output": { "frames": 3 }"#,
        ),
    )
    .unwrap();
    let baked = t.path().join("project/cache");
    run_ok(
        flip()
            .args(["bake", "-q"])
            .arg(&scene)
            .arg("-o")
            .arg(&baked),
    );
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(baked.join("cache.json")).unwrap()).unwrap();
    assert_eq!(m["scene_dir"], "scene", "{m}");
    assert!(baked.join("scene/_up/meshes/block.stl").is_file());
    assert!(baked.join("scene/scene.json").is_file());

    // A copy in another folder, at another depth, and the sources gone.
    let moved = t.path().join("render-node/caches/copy");
    copy_tree(&baked, &moved);
    std::fs::remove_dir_all(t.path().join("project/meshes")).unwrap();
    std::fs::remove_dir_all(&scenes).unwrap();
    for dir in [&baked, &moved] {
        let err = run_ok(flip().args(["mesh", "--smoothing", "1"]).arg(dir));
        assert!(!err.contains("warning"), "{err}");
        run_ok(flip().arg("floodmap").arg(dir));
    }
    let (a, b) = (tree(&baked), tree(&moved));
    assert_eq!(
        a.iter().map(|x| &x.0).collect::<Vec<_>>(),
        b.iter().map(|x| &x.0).collect::<Vec<_>>()
    );
    for ((rel, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{} differs between the caches", rel.display());
    }
    assert!(a.iter().any(|(rel, _)| rel.starts_with("mesh")));
    // inspect checks the bundle too.
    run_ok(flip().arg("inspect").arg(&moved));
    std::fs::remove_file(moved.join("scene/_up/meshes/block.stl")).unwrap();
    let out = flip().arg("inspect").arg(&moved).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("bundled scene file"),
        "{err}"
    );
}

/// A user's file in each folder a bake writes into (and at the top level).
const USER_FILES: [&str; 7] = [
    "thesis.txt",
    "points/notes.txt",
    "mesh/render.blend",
    "flood/my_map.png",
    "flood/gauges/field_readings.csv",
    "checkpoints/README",
    "scene_notes/ideas.md",
];

fn plant_user_files(out: &Path) {
    for f in USER_FILES {
        let p = out.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, format!("precious {f}")).unwrap();
    }
}

fn assert_user_files(out: &Path, when: &str) {
    for f in USER_FILES {
        let got = std::fs::read_to_string(out.join(f));
        assert_eq!(
            got.ok().as_deref(),
            Some(format!("precious {f}").as_str()),
            "{when}: {f} was lost or changed"
        );
    }
}

fn bake_into(scene: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    flip()
        .args(["bake", "-q"])
        .arg(scene)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// `--force` and every re-bake replace only the cache's own files: frames,
/// meshes, flood products and checkpoints it wrote go (those of a longer
/// earlier bake too), every other file stays byte for byte.
#[test]
fn force_and_re_bakes_never_touch_a_users_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(
        &scene,
        GOOD.replace(
            r#""output": { "frames": 2 }"#,
            r#""output": { "frames": 4, "mesh": true, "checkpoint_every": 1, "checkpoints_kept": 5,
                "gauges": [ { "name": "bridge", "x": 0.3, "y": 0.1 } ] },
  "flood": { "enabled": true }"#,
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    plant_user_files(&out);

    // Not a cache: refused without --force, naming what is there.
    let o = bake_into(&scene, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a folder of user files baked into");
    assert!(
        err.contains("--force") && err.contains("thesis.txt"),
        "{err}"
    );
    assert_user_files(&out, "refused bake");

    // --force: the cache is written beside them.
    let o = bake_into(&scene, &out, &["--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_user_files(&out, "bake --force");
    for f in [
        "points/frame_000004.ply",
        "mesh/frame_000004.ply",
        "checkpoints/ckpt_000003.bin",
        "flood/max_depth.asc",
        "flood/gauges/bridge.csv",
        "scene/scene.json",
    ] {
        assert!(out.join(f).is_file(), "{f} not written");
    }

    // Re-baked shorter, without and with --force: the cache's files of the
    // longer bake go, the user's stay.
    for args in [&[][..], &["--force"][..]] {
        let o = bake_into(&scene, &out, &[&["--frames", "2"][..], args].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_user_files(&out, &format!("re-bake {args:?}"));
        assert!(out.join("points/frame_000002.ply").is_file());
        for gone in [
            "points/frame_000004.ply",
            "mesh/frame_000003.ply",
            "checkpoints/ckpt_000003.bin",
        ] {
            assert!(!out.join(gone).exists(), "{gone} of the earlier bake kept");
        }
    }
    assert!(!out.join(".flip-bake.lock").exists(), "lock left behind");

    // `flip free` deletes the cache and keeps the rest.
    let o = flip().arg("free").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_user_files(&out, "flip free");
    let mut left: Vec<String> = tree(&out)
        .into_iter()
        .map(|(rel, _)| rel.display().to_string())
        .collect();
    left.sort();
    let mut users: Vec<String> = USER_FILES.iter().map(|f| f.to_string()).collect();
    users.sort();
    assert_eq!(left, users, "flip free left cache files or took a user's");
    assert!(!out.join("scene").exists() && !out.join("points/frame_000001.ply").exists());
    // Not a cache any more: refused, nothing deleted.
    let o = flip().arg("free").arg(&out).output().unwrap();
    assert!(!o.status.success());
    assert_user_files(&out, "flip free of a non-cache");
}

/// A foreign file where the cache would write one is never overwritten:
/// the bake is refused, even with --force, naming it.
#[test]
fn a_bake_that_would_overwrite_a_foreign_file_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.path().join("out");
    for f in ["points/frame_000001.ply", "cache.json"] {
        let p = out.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, "mine").unwrap();
        let o = bake_into(&scene, &out, &["--force"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{f} overwritten");
        assert!(err.contains(f) && err.contains("write over"), "{err}");
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "mine");
        std::fs::remove_file(&p).unwrap();
    }
}

/// A bake killed while it wrote its scene bundle (a worker lost mid-bake)
/// leaves only files its cache owns: the same bake into the same folder
/// goes ahead without --force, whether the kill came while the bundle's
/// `scene/scene.json` was half written or between two of its copies.
#[test]
fn a_bake_killed_while_bundling_its_scene_bakes_again_into_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/breach_valley");
    for f in ["scene_breach.json", "valley.asc", "valley.prj"] {
        std::fs::copy(sample.join(f), dir.path().join(f)).unwrap();
    }
    let scene = dir.path().join("scene_breach.json");
    let out = dir.path().join("out");
    let o = bake_into(&scene, &out, &["--frames", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bundle = out.join("scene");
    // Killed writing the bundle's scene (it comes before the copies): its
    // temporary form only.
    std::fs::remove_dir_all(&bundle).unwrap();
    std::fs::create_dir_all(&bundle).unwrap();
    std::fs::write(bundle.join(".scene.json.tmp"), "{\"vers").unwrap();
    let o = bake_into(&scene, &out, &["--frames", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(bundle.join("scene.json").is_file());
    // Killed between two copies: a half-written copy of a listed file.
    std::fs::write(bundle.join(".valley.prj.tmp"), "PROJCS[").unwrap();
    let o = bake_into(&scene, &out, &["--frames", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(bundle.join("valley.prj")).unwrap(),
        std::fs::read(sample.join("valley.prj")).unwrap()
    );
    // ... and `flip free` takes it with the rest of the cache's own files.
    let o = flip().arg("free").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.exists(), "flip free left the cache's files");
}

/// A bake holds `.flip-bake.lock`: a second bake into the folder is refused
/// while the holder lives; a lock whose process is gone is taken over.
#[test]
fn the_bake_lock_refuses_a_second_bake_and_a_stale_one_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    let lock = out.join(".flip-bake.lock");
    let host = flip::cache::lock::hostname();
    // Held by a live process (this test's).
    std::fs::write(&lock, format!("pid {}\nhost {host}\n", std::process::id())).unwrap();
    let o = bake_into(&scene, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "baked beside a live lock");
    assert!(
        err.contains("another bake") && err.contains(&std::process::id().to_string()),
        "{err}"
    );
    assert!(lock.is_file(), "a live bake's lock was removed");
    assert!(!out.join("cache.json").exists(), "wrote beside a live lock");
    // Its process gone (a pid above any pid_max): taken over, then removed.
    std::fs::write(&lock, format!("pid 999999999\nhost {host}\n")).unwrap();
    let o = bake_into(&scene, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("points/frame_000002.ply").is_file());
    assert!(!lock.exists(), "the lock outlived its bake");
    // Re-meshing and flood maps rewrite the cache too: the same lock.
    std::fs::write(&lock, format!("pid {}\nhost {host}\n", std::process::id())).unwrap();
    for cmd in ["mesh", "floodmap"] {
        let o = flip().arg(cmd).arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("another bake"),
            "{cmd}: {err}"
        );
    }
    assert!(lock.is_file());
}

/// Run without XDG_RUNTIME_DIR (a farm job, sudo, cron), the binary prints
/// no Wayland complaint about it.
#[test]
fn no_xdg_runtime_dir_complaint_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    std::fs::write(&scene, GOOD).unwrap();
    let o = flip()
        .args(["bake", "-q"])
        .arg(&scene)
        .arg("-o")
        .arg(dir.path().join("out"))
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{all}");
    assert!(!all.contains("XDG_RUNTIME_DIR"), "{all}");
}
