//! A table of bad inputs (scenes, caches, command lines, output folders):
//! each must end with a non-zero exit, a message naming the cause and no
//! panic. Then the failures that happen mid-bake (a blow-up, a write that
//! fails, a scene too large for the GPU): the frames finished before stay
//! valid and listed. The bakes need a GPU adapter (lavapipe is enough).

#[path = "common/gpu.rs"]
mod shared_gpu;

use flip::cache::{Cache, CacheWriter, FrameEntry, PointFrame};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const GOOD: &str = r#"{"domain":{"min":[0,0,0],"max":[1,0.5,0.5],"cell_size":0.0625},
  "fluid":[{"box":{"min":[0,0,0],"max":[0.375,0.5,0.3125]}}],
  "pressure":{"tolerance":1e-4,"max_iterations":200},
  "output":{"fps":30,"frames":5,"checkpoint_every":3}}"#;

fn flip(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flip"))
        .args(args)
        .current_dir(cwd)
        .env_remove("FLIP_TEST_KILL_AT")
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A scene is GOOD with one substring replaced.
fn scene_with(from: &str, to: &str) -> String {
    assert!(
        GOOD.contains(from),
        "test table: '{from}' is not in the good scene"
    );
    GOOD.replacen(from, to, 1)
}

/// A scene with `extra` members added at the top level.
fn scene_plus(extra: &str) -> String {
    GOOD.replacen('{', &format!("{{{extra},"), 1)
}

/// A cache of two tiny frames in `dir/cache`, for the reader cases.
fn small_cache(dir: &Path) -> PathBuf {
    let out = dir.join("cache");
    let scene = flip::scene::Scene::parse(GOOD, Path::new("s.json")).unwrap();
    let mut w = CacheWriter::create(&out, &scene, false).unwrap();
    for n in 1..=2 {
        let f = PointFrame {
            positions: vec![[0.1, 0.1, 0.1]],
            velocities: vec![[0.0; 3]],
            ids: vec![0],
        };
        w.write_frame(entry(n, &f), &f).unwrap();
    }
    out
}

fn entry(frame: u32, f: &PointFrame) -> FrameEntry {
    let p = f.positions[0].map(|x| x as f64);
    FrameEntry {
        frame,
        time: (frame - 1) as f64 / 30.0,
        points: String::new(),
        count: f.len() as u64,
        bbox: flip::cache::manifest::Bounds { min: p, max: p },
        max_speed: 0.0,
        substeps: 1,
        pressure_iterations: 1,
        pressure_residual: 0.0,
        fluid_volume: 0.0,
        spray_volume: 0.0,
        kinetic_energy: 0.0,
        potential_energy: 0.0,
        mesh: None,
        triangles: None,
        extra: Default::default(),
    }
}

struct Case {
    name: &'static str,
    /// Files to write into the case's folder before running: (name, bytes).
    files: Vec<(&'static str, Vec<u8>)>,
    /// Build a small valid cache in `cache/` first.
    cache: bool,
    /// Run after the files are written, before the command.
    tamper: fn(&Path),
    args: Vec<&'static str>,
    /// What the message must name (case-insensitive).
    needle: &'static str,
}

fn case(name: &'static str, scene: String, args: &[&'static str], needle: &'static str) -> Case {
    Case {
        name,
        files: vec![("s.json", scene.into_bytes())],
        cache: false,
        tamper: |_| {},
        args: args.to_vec(),
        needle,
    }
}

fn bake_scene(name: &'static str, scene: String, needle: &'static str) -> Case {
    case(name, scene, &["bake", "s.json", "-o", "out", "-q"], needle)
}

fn reader(
    name: &'static str,
    args: &[&'static str],
    tamper: fn(&Path),
    needle: &'static str,
) -> Case {
    Case {
        name,
        files: vec![],
        cache: true,
        tamper,
        args: args.to_vec(),
        needle,
    }
}

/// A binary STL of `tris` (normal left zero).
fn stl_bytes(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn one_triangle() -> [[f32; 3]; 3] {
    [[0.5, 0.1, 0.0], [0.7, 0.1, 0.0], [0.6, 0.3, 0.2]]
}

fn truncated_stl() -> Vec<u8> {
    let b = stl_bytes(&[one_triangle(), one_triangle()]);
    b[..b.len() - 20].to_vec()
}

fn nan_stl() -> Vec<u8> {
    let mut t = one_triangle();
    t[1][2] = f32::NAN;
    stl_bytes(&[t])
}

/// A bake of GOOD with an STL obstacle `a.stl` holding `bytes` (None: absent).
fn stl_case(name: &'static str, bytes: Option<Vec<u8>>, needle: &'static str) -> Case {
    let scene = scene_plus(r#""obstacles":[{"stl":"a.stl","fill":"solid"}]"#);
    let mut files = vec![("s.json", scene.into_bytes())];
    if let Some(b) = bytes {
        files.push(("a.stl", b));
    }
    Case {
        name,
        files,
        cache: false,
        tamper: |_| {},
        args: vec!["bake", "s.json", "-o", "out", "-q"],
        needle,
    }
}

/// A good DEM for GOOD's domain: 5 x 3 cells of 0.25 m from the origin.
const DEM: &str = "ncols 5\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 0.25\nNODATA_value -9999\n\
0.1 0.1 0.1 0.1 0.1\n0.1 0.1 0.1 0.1 0.1\n0.1 0.1 0.1 0.1 0.1\n";

/// `flip voxelize` of GOOD with a DEM obstacle `file` (extra obstacle
/// fields `extra`) holding `bytes` (None: absent). The message must name
/// the file and `needle` (the field or line).
fn dem_case(
    name: &'static str,
    file: &'static str,
    extra: &str,
    bytes: Option<Vec<u8>>,
    needle: &'static str,
) -> Case {
    let scene = scene_plus(&format!(r#""obstacles":[{{"dem":"{file}"{extra}}}]"#));
    let mut files = vec![("s.json", scene.into_bytes())];
    if let Some(b) = bytes {
        files.push((file, b));
    }
    Case {
        name,
        files,
        cache: false,
        tamper: |_| {},
        args: vec!["voxelize", "s.json", "-o", "w.ply"],
        needle,
    }
}

fn dem_with(from: &str, to: &str) -> Option<Vec<u8>> {
    assert!(DEM.contains(from), "test table: '{from}' is not in the DEM");
    Some(DEM.replacen(from, to, 1).into_bytes())
}

fn table() -> Vec<Case> {
    let g = || GOOD.to_string();
    vec![
        // Scene files: a few smoke cases through the binary (the whole table
        // of scene checks runs in process, in scene.rs's unit tests).
        case(
            "scene file missing",
            g(),
            &["bake", "nope.json", "-o", "out"],
            "cannot read scene file",
        ),
        bake_scene("not JSON", "{domain: oops".into(), "key must be a string"),
        bake_scene(
            "negative cell size",
            scene_with("0.0625", "-1"),
            "domain.cell_size",
        ),
        bake_scene(
            "future version",
            scene_plus(r#""version":2"#),
            "unsupported version",
        ),
        // STL obstacles (the file named in every message).
        stl_case("STL file missing", None, "a.stl"),
        stl_case("STL file empty", Some(Vec::new()), "a.stl"),
        stl_case("STL file truncated", Some(truncated_stl()), "a.stl"),
        stl_case("STL with a NaN coordinate", Some(nan_stl()), "a.stl"),
        stl_case("STL with zero triangles", Some(stl_bytes(&[])), "a.stl"),
        // DEM obstacles: "DEM file v.asc: FIELD: ..." names file and field.
        dem_case(
            "DEM file missing",
            "v.asc",
            "",
            None,
            "cannot read DEM file v.asc",
        ),
        dem_case(
            "DEM header without ncols",
            "v.asc",
            "",
            dem_with("ncols 5\n", ""),
            "v.asc: ncols: missing",
        ),
        dem_case(
            "DEM header with a negative cell size",
            "v.asc",
            "",
            dem_with("cellsize 0.25", "cellsize -0.25"),
            "v.asc: cellsize",
        ),
        dem_case(
            "DEM header key misspelt",
            "v.asc",
            "",
            dem_with("yllcorner", "yllcornr"),
            "v.asc: line 4",
        ),
        dem_case(
            "DEM with a NaN cell",
            "v.asc",
            "",
            dem_with("0.1 0.1 0.1 0.1 0.1\n0.1", "0.1 0.1 NaN 0.1 0.1\n0.1"),
            "v.asc: line 7",
        ),
        dem_case(
            "DEM body shorter than its header",
            "v.asc",
            "",
            dem_with("0.1 0.1 0.1 0.1 0.1\n0.1", "0.1 0.1\n0.1"),
            "v.asc: ncols, nrows",
        ),
        dem_case(
            "DEM clip window outside the DEM",
            "v.asc",
            r#","clip":{"min":[10,10],"max":[11,11]}"#,
            Some(DEM.as_bytes().to_vec()),
            "v.asc: clip",
        ),
        dem_case(
            "DEM all NODATA",
            "v.asc",
            "",
            Some(
                DEM.replace(" 0.1", " -9999")
                    .replace("\n0.1", "\n-9999")
                    .into_bytes(),
            ),
            "v.asc: NODATA_value",
        ),
        dem_case(
            "GeoTIFF that is not a TIFF",
            "v.tif",
            "",
            Some(b"not a tiff at all".to_vec()),
            "v.tif: TIFF header",
        ),
        dem_case(
            "DEM of an unknown format",
            "v.xyz",
            "",
            Some(DEM.as_bytes().to_vec()),
            "v.xyz: file name",
        ),
        // Command lines.
        case("bake without an output", g(), &["bake", "s.json"], "--out"),
        case(
            "zero frames on the command line",
            g(),
            &["bake", "s.json", "-o", "out", "--frames", "0"],
            "--frames",
        ),
        case(
            "frames not a number",
            g(),
            &["bake", "s.json", "-o", "out", "--frames", "ten"],
            "invalid value",
        ),
        case(
            "unknown option",
            g(),
            &["bake", "s.json", "-o", "out", "--bogus"],
            "--bogus",
        ),
        case(
            "unknown subcommand",
            g(),
            &["bakee"],
            "unrecognized subcommand",
        ),
        // Output folders.
        Case {
            name: "output path is a file",
            files: vec![
                ("s.json", g().into_bytes()),
                ("out", b"not a folder".to_vec()),
            ],
            cache: false,
            tamper: |_| {},
            args: vec!["bake", "s.json", "-o", "out", "-q"],
            needle: "not a folder",
        },
        // (A folder holding other files: tests/cli.rs, which also checks they survive.)
        // Caches read back.
        reader(
            "inspect a folder with no cache",
            &["inspect", "nothing"],
            |_| {},
            "cache.json",
        ),
        reader(
            "inspect a garbled manifest",
            &["inspect", "cache"],
            |d| std::fs::write(d.join("cache/cache.json"), "{\"format\":").unwrap(),
            "not a valid manifest",
        ),
        reader(
            "inspect a manifest of another format version",
            &["inspect", "cache"],
            |d| {
                let p = d.join("cache/cache.json");
                let t = std::fs::read_to_string(&p).unwrap().replacen(
                    "\"version\": 1",
                    "\"version\": 9",
                    1,
                );
                std::fs::write(p, t).unwrap()
            },
            "version 9",
        ),
        reader(
            "inspect a truncated frame",
            &["inspect", "cache"],
            |d| {
                let p = d.join("cache/points/frame_000002.ply");
                let b = std::fs::read(&p).unwrap();
                std::fs::write(&p, &b[..b.len() - 5]).unwrap()
            },
            "truncated",
        ),
        reader(
            "inspect a frame whose header lies about its count",
            &["inspect", "cache"],
            |d| {
                let p = d.join("cache/points/frame_000001.ply");
                let b = std::fs::read(&p).unwrap();
                let t = String::from_utf8_lossy(&b).replacen(
                    "element vertex 1\n",
                    "element vertex 4000000000\n",
                    1,
                );
                std::fs::write(&p, t.as_bytes()).unwrap()
            },
            "4000000000",
        ),
        reader(
            "inspect a frame that is not PLY",
            &["inspect", "cache"],
            |d| std::fs::write(d.join("cache/points/frame_000001.ply"), b"hello").unwrap(),
            "not a PLY file",
        ),
        reader(
            "inspect a frame that was deleted",
            &["inspect", "cache"],
            |d| std::fs::remove_file(d.join("cache/points/frame_000002.ply")).unwrap(),
            "frame_000002.ply",
        ),
        reader(
            "floodmap of a folder with no cache",
            &["floodmap", "nothing"],
            |_| {},
            "cache.json",
        ),
    ]
}

#[test]
fn every_bad_input_fails_cleanly_naming_its_cause() {
    let cases = table();
    assert!(cases.len() >= 20, "only {} cases", cases.len());
    let mut failures = Vec::new();
    for c in &cases {
        let t = tempfile::tempdir().unwrap();
        for (name, bytes) in &c.files {
            let p = t.path().join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        if c.cache {
            small_cache(t.path());
        }
        (c.tamper)(t.path());
        let o = flip(&c.args, t.path());
        let msg = text(&o);
        if o.status.success() {
            failures.push(format!("{}: exited 0\n{msg}", c.name));
        } else if o.status.code().is_none() {
            failures.push(format!("{}: killed by a signal\n{msg}", c.name));
        } else if msg.contains("panicked") {
            failures.push(format!("{}: panicked\n{msg}", c.name));
        } else if !msg.to_lowercase().contains(&c.needle.to_lowercase()) {
            failures.push(format!(
                "{}: message does not name '{}'\n{msg}",
                c.name, c.needle
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

fn listed(out: &Path) -> Vec<u32> {
    Cache::open(out)
        .unwrap()
        .manifest
        .frames
        .iter()
        .map(|f| f.frame)
        .collect()
}

/// Every listed frame reads back with the count the manifest gives.
fn assert_listed_frames_valid(out: &Path) {
    let c = Cache::open(out).unwrap();
    for f in &c.manifest.frames {
        let p = c
            .points(f.frame)
            .unwrap_or_else(|e| panic!("frame {} unreadable: {e}", f.frame));
        assert_eq!(p.len() as u64, f.count);
        assert!(p.positions.iter().flatten().all(|x| x.is_finite()));
    }
}

#[test]
fn blow_up_names_frame_time_and_cause_and_keeps_finished_frames() {
    let t = tempfile::tempdir().unwrap();
    let s = scene_with(
        r#""max":[0.375,0.5,0.3125]}}"#,
        r#""max":[0.375,0.5,0.3125]},"velocity":[200,0,0]}"#,
    );
    std::fs::write(
        t.path().join("s.json"),
        scene_plus_into(&s, r#""physics":{"max_substeps":2}"#),
    )
    .unwrap();
    let o = flip(&["bake", "s.json", "-o", "out", "-q"], t.path());
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("blew up at frame 2")
            && msg.contains("t = 0.0000 s")
            && msg.contains("substep cap reached: max speed 2.000e2 m/s")
            && msg.contains("over 2 (physics.max_substeps)"),
        "{msg}"
    );
    assert!(!msg.contains("panicked"), "{msg}");
    let out = t.path().join("out");
    assert_eq!(listed(&out), vec![1]);
    assert_listed_frames_valid(&out);
}

/// A run that is fast for its cells and frames but not blowing up fits the
/// cap derived from its plausible speed (scene::substeps): the dam break at
/// one frame a second takes more than the 64 substeps a frame a fixed cap
/// allowed.
#[test]
fn a_fast_run_fits_the_derived_substep_cap() {
    let t = tempfile::tempdir().unwrap();
    let s = r#"{"domain":{"min":[0,0,0],"max":[2,0.25,1],"cell_size":0.0625},
      "fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.25,0.5]}}],
      "pressure":{"backend":"cpu"},
      "output":{"fps":1,"frames":3,"checkpoint_every":0}}"#;
    std::fs::write(t.path().join("s.json"), s).unwrap();
    let o = flip(&["bake", "s.json", "-o", "out", "-q"], t.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let c = Cache::open(&t.path().join("out")).unwrap();
    let most = c.manifest.frames.iter().map(|f| f.substeps).max().unwrap();
    assert!(most > 64, "at most {most} substeps a frame");
}

fn scene_plus_into(scene: &str, extra: &str) -> String {
    scene.replacen('{', &format!("{{{extra},"), 1)
}

#[test]
fn a_write_that_fails_mid_bake_keeps_earlier_frames() {
    // A regular file where the checkpoint folder should go: the write after
    // frame 3 fails (as on a read-only or broken folder, even for root).
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.json"), GOOD).unwrap();
    let out = t.path().join("out");
    assert!(flip(
        &["bake", "s.json", "-o", "out", "-q", "--frames", "2"],
        t.path()
    )
    .status
    .success());
    std::fs::write(out.join("checkpoints"), b"in the way").unwrap();
    let o = flip(&["bake", "s.json", "-o", "out", "-q"], t.path());
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert!(
        msg.contains("checkpoints") && !msg.contains("panicked"),
        "{msg}"
    );
    assert_eq!(listed(&out), vec![1, 2, 3]);
    assert_listed_frames_valid(&out);
}

#[test]
fn a_frame_write_that_fails_on_the_products_thread_stops_the_bake_and_keeps_earlier_frames() {
    // Frames are written on their own thread while the next ones simulate
    // (src/bake/products.rs). A folder where frame 7's temporary file goes
    // (put there once frame 2 is reported: the simulation is at most two
    // frames ahead of the writer) makes that write fail: the bake must
    // stop with the error naming the file, and frames 1-6 stay listed and
    // valid.
    use flip::bake::{self, BakeOptions, Prepared};
    use std::sync::atomic::AtomicBool;
    let t = tempfile::tempdir().unwrap();
    let sc = flip::scene::Scene::parse(
        &GOOD.replace(r#""frames":5"#, r#""frames":10"#),
        Path::new("s.json"),
    )
    .unwrap();
    let prep = Prepared::new(sc, Path::new("s.json")).unwrap();
    let out = t.path().join("out");
    let opts = BakeOptions {
        out: out.clone(),
        ..Default::default()
    };
    let blocker = out.join("points/.frame_000007.ply.tmp");
    let mut reported = Vec::new();
    let r = bake::bake(
        shared_gpu::gpu(),
        &prep,
        &opts,
        &AtomicBool::new(false),
        |f| {
            reported.push(f.entry.frame);
            if f.entry.frame == 2 {
                std::fs::create_dir_all(&blocker).unwrap();
            }
        },
    );
    let msg = r.expect_err("the bake must fail").to_string();
    assert!(msg.contains("frame_000007.ply"), "{msg}");
    assert_eq!(reported, vec![1, 2, 3, 4, 5, 6]);
    assert_eq!(listed(&out), vec![1, 2, 3, 4, 5, 6]);
    assert_listed_frames_valid(&out);
}

#[test]
fn read_only_output_folder_keeps_earlier_frames() {
    use std::os::unix::fs::PermissionsExt;
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.json"), GOOD).unwrap();
    let out = t.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_flip"))
        .args(["bake", "s.json", "-o", "out", "-q"])
        .current_dir(t.path())
        .env("FLIP_TEST_KILL_AT", "after:4")
        .output()
        .unwrap();
    assert!(!o.status.success());
    let points = out.join("points");
    let ro = std::fs::Permissions::from_mode(0o555);
    std::fs::set_permissions(&points, ro.clone()).unwrap();
    std::fs::set_permissions(&out, ro).unwrap();
    let probe = points.join("probe");
    if std::fs::write(&probe, b"x").is_ok() {
        // Root ignores permissions: the check above (a file in the way) covers it.
        let _ = std::fs::remove_file(&probe);
        eprintln!("read_only_output_folder_keeps_earlier_frames: running as root, permissions are not enforced; skipped");
    } else {
        let o = flip(&["bake", "s.json", "-o", "out", "-q", "--resume"], t.path());
        let msg = text(&o);
        assert_eq!(o.status.code(), Some(1), "{msg}");
        assert!(
            msg.contains("ermission denied") && !msg.contains("panicked"),
            "{msg}"
        );
        assert_eq!(listed(&out), vec![1, 2, 3, 4]);
        assert_listed_frames_valid(&out);
    }
    let rw = std::fs::Permissions::from_mode(0o755);
    std::fs::set_permissions(&out, rw.clone()).unwrap();
    std::fs::set_permissions(&points, rw).unwrap();
}

#[test]
fn disk_full_fails_the_frame_and_keeps_the_ones_before() {
    // /dev/full answers every write with ENOSPC, as a full disk does.
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full; skipped");
        return;
    }
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("cache");
    let scene = flip::scene::Scene::parse(GOOD, Path::new("s.json")).unwrap();
    let mut w = CacheWriter::create(&out, &scene, false).unwrap();
    let f = PointFrame {
        positions: vec![[0.1, 0.1, 0.1]],
        velocities: vec![[0.0; 3]],
        ids: vec![0],
    };
    w.write_frame(entry(1, &f), &f).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("points/.frame_000002.ply.tmp")).unwrap();
    let e = w.write_frame(entry(2, &f), &f).unwrap_err().to_string();
    assert!(
        e.contains("No space left") && e.contains("frame_000002.ply"),
        "{e}"
    );
    assert_eq!(listed(&out), vec![1]);
    assert_listed_frames_valid(&out);
    assert!(!out.join("points/frame_000002.ply").exists());
}

#[test]
fn scene_too_large_for_the_gpu_is_refused_before_allocating() {
    let t = tempfile::tempdir().unwrap();
    // 512 x 256 x 256 cells full of water at 64 per cell: 2.1e9 particles.
    let s = r#"{"domain":{"min":[0,0,0],"max":[4,2,2],"cell_size":0.0078125},
        "fluid":[{"box":{"min":[0,0,0],"max":[4,2,2]}}],"physics":{"particles_per_cell":64}}"#;
    std::fs::write(t.path().join("s.json"), s).unwrap();
    // The WGSL engine against the adapter's buffer limits, the native one
    // against this machine's memory (72 GiB of fields).
    for (backend, refusal) in [
        ("gpu", "does not fit the GPU"),
        ("cpu", "does not fit this machine's memory"),
    ] {
        let o = flip(
            &["bake", "s.json", "-o", "out", "--backend", backend],
            t.path(),
        );
        let msg = text(&o);
        assert_eq!(o.status.code(), Some(1), "{backend}: {msg}");
        assert!(
            msg.contains(refusal) && msg.contains("MiB") && msg.contains("domain.cell_size = "),
            "{backend}: {msg}"
        );
        assert!(
            !t.path().join("out").exists(),
            "{backend}: the cache folder was created before the refusal"
        );
    }
}

#[test]
fn stats_prints_the_memory_estimate() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(t.path().join("s.json"), GOOD).unwrap();
    let o = flip(
        &["bake", "s.json", "-o", "out", "--stats", "--frames", "1"],
        t.path(),
    );
    let msg = text(&o);
    assert!(o.status.success(), "{msg}");
    // 6 x 8 x 5 cells of 8 particles; 16 x 8 x 8 cells.
    assert!(
        msg.contains("memory estimate") && msg.contains("1920 particles and 1024 cells"),
        "{msg}"
    );
}

#[test]
fn fuzz_seeds_are_read_as_the_fuzz_targets_expect() {
    // The seeds start scripts/fuzz.sh's corpora: each must be a valid input,
    // or the fuzzer starts from nothing useful.
    let seeds = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let files = |t: &str| -> Vec<PathBuf> {
        std::fs::read_dir(seeds.join(t))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .collect()
    };
    for p in files("scene") {
        let text = std::fs::read_to_string(&p).unwrap();
        let s = flip::scene::Scene::parse(&text, &p).unwrap();
        s.validate(&p).unwrap();
    }
    for p in files("ply_points") {
        assert!(!flip::cache::ply::read_points(&p).unwrap().is_empty());
    }
    for p in files("ply_mesh") {
        assert!(!flip::cache::ply::read_mesh(&p)
            .unwrap()
            .triangles
            .is_empty());
    }
    for p in files("checkpoint") {
        let b = std::fs::read(&p).unwrap();
        let c = flip::cache::checkpoint::decode(&b, &p).unwrap();
        assert_eq!(flip::cache::checkpoint::encode(&c), b);
    }
    for p in files("stl") {
        let m = stl_io::read_stl(&mut std::fs::File::open(&p).unwrap()).unwrap();
        assert!(!m.faces.is_empty(), "{}", p.display());
    }
}
