//! Checkpoints: the full simulation state every few frames, so that
//! `flip bake --resume` continues an interrupted bake and writes exactly the
//! frames (same bytes) an uninterrupted one would have written.
//!
//! A checkpoint is `checkpoints/ckpt_NNNNNN.bin` (the frame it was taken
//! after), written atomically: a versioned header, the particles' raw vec4
//! lanes, the pressure warm start (it changes the next solve's result), named
//! extra sections for state other stages keep, and a trailing FNV-1a 64-bit
//! checksum of everything before it. FNV is a dozen lines, needs no
//! dependency, and is ample to catch torn or bit-flipped files (this is not
//! a defence against tampering). The scene's hash is stored too, so a
//! checkpoint of another scene is never resumed. See docs/reliability.md.

use super::manifest::Manifest;
use super::{atomic, kill_hook, Cache, CacheWriter};
use crate::error::CacheError;
use crate::scene::{Output, Scene};
use crate::sim::world::Snapshot;
use std::io::Write;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8; 8] = b"FLIPCKPT";
pub const VERSION: u32 = 1;
pub const DIR: &str = "checkpoints";
/// magic, version, frame, scene hash, time, max_speed, particles, cells, extras.
const HEADER: usize = 8 + 4 + 4 + 8 + 8 + 8 + 4 + 4 + 4;

#[derive(Clone, Default, PartialEq)]
pub struct Checkpoint {
    /// The last frame written before the state was taken.
    pub frame: u32,
    pub scene_hash: u64,
    pub snapshot: Snapshot,
    /// Named state of other stages (e.g. flood accumulators), kept verbatim.
    pub extra: Vec<(String, Vec<u8>)>,
}

impl std::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Checkpoint")
            .field("frame", &self.frame)
            .field("scene_hash", &format_args!("{:016x}", self.scene_hash))
            .field("particles", &self.snapshot.positions.len())
            .field("cells", &self.snapshot.pressure.len())
            .field("time", &self.snapshot.time)
            .finish()
    }
}

/// 64-bit FNV-1a.
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub fn finish(self) -> u64 {
        self.0
    }
}

pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h = Fnv::default();
    h.update(bytes);
    h.finish()
}

/// Hash of what decides the simulation: the resolved scene, less the
/// fields that only say how much of it to write and how often to checkpoint
/// (a bake resumed with more `--frames` continues the same simulation).
pub fn scene_hash(scene: &Scene) -> u64 {
    let mut s = scene.clone();
    s.output.frames = 0;
    s.output.checkpoint_every = 0;
    s.output.checkpoints_kept = 0;
    fnv1a64(&serde_json::to_vec(&s).unwrap_or_default())
}

pub fn file_name(frame: u32) -> String {
    format!("ckpt_{frame:06}.bin")
}

/// Whether a checkpoint is taken after `frame` (never after the last one:
/// there is nothing left to resume).
pub fn due(output: &Output, frame: u32) -> bool {
    output.checkpoint_every > 0 && frame % output.checkpoint_every == 0 && frame < output.frames
}

pub fn encode(c: &Checkpoint) -> Vec<u8> {
    let s = &c.snapshot;
    let mut b = Vec::with_capacity(HEADER + s.positions.len() * 32 + s.pressure.len() * 4 + 8);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    b.extend_from_slice(&c.frame.to_le_bytes());
    b.extend_from_slice(&c.scene_hash.to_le_bytes());
    b.extend_from_slice(&s.time.to_le_bytes());
    b.extend_from_slice(&s.max_speed.to_le_bytes());
    b.extend_from_slice(&(s.positions.len() as u32).to_le_bytes());
    b.extend_from_slice(&(s.pressure.len() as u32).to_le_bytes());
    b.extend_from_slice(&(c.extra.len() as u32).to_le_bytes());
    b.extend_from_slice(bytemuck::cast_slice(&s.positions));
    b.extend_from_slice(bytemuck::cast_slice(&s.velocities));
    b.extend_from_slice(bytemuck::cast_slice(&s.pressure));
    for (name, data) in &c.extra {
        b.extend_from_slice(&(name.len() as u32).to_le_bytes());
        b.extend_from_slice(name.as_bytes());
        b.extend_from_slice(&(data.len() as u64).to_le_bytes());
        b.extend_from_slice(data);
    }
    let sum = fnv1a64(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

/// Reads bytes in order, refusing any length the remaining bytes cannot hold
/// (so a lying header never makes it allocate).
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: u64) -> Option<&'a [u8]> {
        let n = usize::try_from(n).ok()?;
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len())?;
        let s = &self.b[self.at..end];
        self.at = end;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .and_then(|s| s.try_into().ok())
            .map(u64::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
}

pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint, CacheError> {
    let bad = |m: &str| CacheError::format(path, m.to_owned());
    if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
        return Err(bad("not a flip checkpoint (bad magic or too short)"));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let stored = u64::from_le_bytes(tail.try_into().map_err(|_| bad("truncated"))?);
    let mut r = Reader { b: body, at: 8 };
    let version = r.u32().ok_or_else(|| bad("truncated header"))?;
    if version != VERSION {
        return Err(bad(&format!(
            "checkpoint version {version}, this program reads {VERSION}"
        )));
    }
    if fnv1a64(body) != stored {
        return Err(bad(
            "checksum mismatch: the checkpoint is corrupt or was cut short",
        ));
    }
    let trunc = || bad("truncated (the checksum matched a file whose counts are inconsistent)");
    let frame = r.u32().ok_or_else(trunc)?;
    let scene_hash = r.u64().ok_or_else(trunc)?;
    let time = r.f64().ok_or_else(trunc)?;
    let max_speed = r.f64().ok_or_else(trunc)?;
    let n = r.u32().ok_or_else(trunc)? as u64;
    let cells = r.u32().ok_or_else(trunc)? as u64;
    let extras = r.u32().ok_or_else(trunc)?;
    let positions = bytemuck::pod_collect_to_vec(r.take(n * 16).ok_or_else(trunc)?);
    let velocities = bytemuck::pod_collect_to_vec(r.take(n * 16).ok_or_else(trunc)?);
    let pressure = bytemuck::pod_collect_to_vec(r.take(cells * 4).ok_or_else(trunc)?);
    let mut extra = Vec::new();
    for _ in 0..extras {
        let len = r.u32().ok_or_else(trunc)?;
        let name = String::from_utf8(r.take(len as u64).ok_or_else(trunc)?.to_vec())
            .map_err(|_| bad("section name is not UTF-8"))?;
        let len = r.u64().ok_or_else(trunc)?;
        extra.push((name, r.take(len).ok_or_else(trunc)?.to_vec()));
    }
    if r.at != body.len() {
        return Err(bad("trailing bytes after the last section"));
    }
    if !(time.is_finite() && max_speed.is_finite()) {
        return Err(bad("non-finite time or speed"));
    }
    Ok(Checkpoint {
        frame,
        scene_hash,
        snapshot: Snapshot {
            positions,
            velocities,
            pressure,
            time,
            max_speed,
        },
        extra,
    })
}

/// Checkpoints in `cache_dir`, newest first (by the frame in their name).
pub fn list(cache_dir: &Path) -> Vec<(u32, PathBuf)> {
    let mut v: Vec<(u32, PathBuf)> = std::fs::read_dir(cache_dir.join(DIR))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let n = name
                .strip_prefix("ckpt_")?
                .strip_suffix(".bin")?
                .parse()
                .ok()?;
            Some((n, e.path()))
        })
        .collect();
    v.sort_by_key(|x| std::cmp::Reverse(x.0));
    v
}

/// Writes the checkpoint of `frame` atomically, then deletes all but the
/// newest `output.checkpoints_kept`.
pub fn save(
    cache_dir: &Path,
    scene: &Scene,
    frame: u32,
    snapshot: Snapshot,
) -> Result<PathBuf, CacheError> {
    save_with(cache_dir, scene, frame, snapshot, Vec::new())
}

/// [`save`] with named extra sections (state other stages keep, e.g. "flood").
pub fn save_with(
    cache_dir: &Path,
    scene: &Scene,
    frame: u32,
    snapshot: Snapshot,
    extra: Vec<(String, Vec<u8>)>,
) -> Result<PathBuf, CacheError> {
    let dir = cache_dir.join(DIR);
    std::fs::create_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
    let path = dir.join(file_name(frame));
    let bytes = encode(&Checkpoint {
        frame,
        scene_hash: scene_hash(scene),
        snapshot,
        extra,
    });
    atomic::write_atomic_with(&path, |w| {
        let half = bytes.len() / 2;
        w.write_all(&bytes[..half])?;
        if kill_hook::armed("checkpoint", frame) {
            w.flush()?;
            kill_hook::at("checkpoint", frame);
        }
        w.write_all(&bytes[half..])
    })?;
    for (_, old) in list(cache_dir)
        .into_iter()
        .skip(scene.output.checkpoints_kept.max(1) as usize)
    {
        std::fs::remove_file(&old).map_err(|e| CacheError::io(&old, e))?;
    }
    Ok(path)
}

/// Deletes every checkpoint (a new bake starts).
pub fn clear(cache_dir: &Path) -> Result<(), CacheError> {
    let dir = cache_dir.join(DIR);
    if dir.is_dir() {
        std::fs::remove_dir_all(&dir).map_err(|e| CacheError::io(&dir, e))?;
    }
    Ok(())
}

/// What `--resume` found in a cache folder.
#[derive(Debug)]
pub enum Plan {
    /// Continue after this checkpoint's frame.
    From(Box<Checkpoint>),
    /// The cache already holds every frame of this scene.
    Complete,
    /// Nothing usable: bake from frame 1.
    Fresh,
}

/// Finds the newest checkpoint of `scene` that the cache can continue from.
/// Each one refused (corrupt, another scene, frames missing) is explained in
/// `notes`, and the next older one is tried.
pub fn plan(cache_dir: &Path, scene: &Scene, notes: &mut Vec<String>) -> Plan {
    let cache = match Cache::open(cache_dir) {
        Ok(c) => c,
        Err(e) => {
            notes.push(format!("nothing to resume ({e}); starting a new bake"));
            return Plan::Fresh;
        }
    };
    let m = &cache.manifest;
    let hash = scene_hash(scene);
    let same_scene =
        serde_json::from_value::<Scene>(m.scene.clone()).is_ok_and(|s| scene_hash(&s) == hash);
    let listed_through = |k: u32| {
        (1..=k).all(|f| {
            m.frame(f)
                .is_some_and(|e| cache_dir.join(&e.points).is_file())
        })
    };
    if same_scene && listed_through(scene.output.frames) {
        return Plan::Complete;
    }
    for (frame, path) in list(cache_dir) {
        let name = path.display();
        let c = match std::fs::read(&path)
            .map_err(|e| CacheError::io(&path, e))
            .and_then(|b| decode(&b, &path))
        {
            Ok(c) => c,
            Err(e) => {
                notes.push(format!("checkpoint refused: {e}"));
                continue;
            }
        };
        let why = if c.scene_hash != hash {
            Some("it was written for a different scene (the scene file changed since)".to_owned())
        } else if c.frame != frame {
            Some(format!(
                "it holds frame {} but is named for frame {frame}",
                c.frame
            ))
        } else if c.frame >= scene.output.frames {
            Some(format!(
                "it is at frame {}, not before the last frame {}",
                c.frame, scene.output.frames
            ))
        } else if c.snapshot.pressure.len()
            != scene
                .domain
                .grid()
                .iter()
                .map(|&n| n as usize)
                .product::<usize>()
            || c.snapshot.velocities.len() != c.snapshot.positions.len()
        {
            Some("its grid or particle arrays do not match the scene".to_owned())
        } else if !same_scene || !listed_through(c.frame) {
            Some(format!(
                "cache.json does not list every frame up to {} with its file",
                c.frame
            ))
        } else {
            None
        };
        match why {
            Some(w) => notes.push(format!("checkpoint {name} refused: {w}")),
            None => return Plan::From(Box::new(c)),
        }
    }
    notes.push(format!(
        "no usable checkpoint in {}; starting a new bake",
        cache_dir.join(DIR).display()
    ));
    Plan::Fresh
}

/// Number in a frame file name `frame_NNNNNN.ply` (or its temporary form).
fn frame_of(name: &str) -> Option<u32> {
    let n = name.strip_prefix('.').unwrap_or(name);
    n.strip_prefix("frame_")?.split('.').next()?.parse().ok()
}

/// Prepares the cache to continue after checkpoint `c`: frames, temporary
/// files and checkpoints newer than it are deleted, and the manifest lists
/// frames up to `c.frame` (with `frame_end` of the scene as now asked).
pub fn reopen(cache_dir: &Path, scene: &Scene, c: &Checkpoint) -> Result<CacheWriter, CacheError> {
    let cache = Cache::open(cache_dir)?;
    let mut manifest: Manifest = cache.manifest;
    for sub in ["points", "mesh", DIR] {
        let dir = cache_dir.join(sub);
        for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let stale = name.ends_with(".tmp") || frame_of(&name).is_some_and(|f| f > c.frame);
            if stale {
                std::fs::remove_file(e.path()).map_err(|err| CacheError::io(e.path(), err))?;
            }
        }
    }
    for (frame, path) in list(cache_dir) {
        if frame > c.frame {
            std::fs::remove_file(&path).map_err(|e| CacheError::io(&path, e))?;
        }
    }
    manifest.frame_end = scene.output.frames;
    manifest.scene =
        serde_json::to_value(scene).map_err(|e| CacheError::format(cache_dir, e.to_string()))?;
    CacheWriter::reopen(cache_dir, manifest, c.frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            frame: 10,
            scene_hash: 0x1234_5678_9abc_def0,
            snapshot: Snapshot {
                positions: vec![[1.0, 2.0, 3.0, 0.0], [4.0, 5.0, 6.0, 0.5]],
                velocities: vec![[0.1, 0.2, 0.3, 0.0], [-1.0, f32::MIN_POSITIVE, 0.0, 0.0]],
                pressure: vec![0.0, 1.5, -2.25],
                time: 0.3,
                max_speed: 1.25,
            },
            extra: vec![("flood".into(), vec![1, 2, 3])],
        }
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let c = sample();
        let b = encode(&c);
        assert_eq!(decode(&b, Path::new("c.bin")).unwrap(), c);
    }

    #[test]
    fn any_flipped_byte_or_cut_is_refused() {
        let b = encode(&sample());
        for i in 0..b.len() {
            let mut d = b.clone();
            d[i] ^= 0x40;
            assert!(
                decode(&d, Path::new("c.bin")).is_err(),
                "byte {i} flipped was accepted"
            );
        }
        for n in 0..b.len() {
            assert!(
                decode(&b[..n], Path::new("c.bin")).is_err(),
                "cut at {n} was accepted"
            );
        }
    }

    #[test]
    fn lying_counts_do_not_allocate() {
        // A header claiming 2^32-1 particles with a valid checksum over a tiny body.
        let mut b = encode(&Checkpoint::default());
        b.truncate(b.len() - 8);
        b[40..44].copy_from_slice(&u32::MAX.to_le_bytes());
        let sum = fnv1a64(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        let e = decode(&b, Path::new("c.bin")).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }

    #[test]
    fn scene_hash_ignores_frame_count_only() {
        let text = r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25},"fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.5,0.5]}}]}"#;
        let a = Scene::parse(text, Path::new("a")).unwrap();
        let mut b = a.clone();
        b.output.frames = 999;
        b.output.checkpoint_every = 3;
        assert_eq!(scene_hash(&a), scene_hash(&b));
        b.physics.flip_ratio = 0.5;
        assert_ne!(scene_hash(&a), scene_hash(&b));
    }

    #[test]
    fn keeps_the_newest_and_lists_them_newest_first() {
        let t = tempfile::tempdir().unwrap();
        let text = r#"{"domain":{"min":[0,0,0],"max":[1,1,1],"cell_size":0.25},"fluid":[{"box":{"min":[0,0,0],"max":[0.5,0.5,0.5]}}],"output":{"checkpoints_kept":2}}"#;
        let s = Scene::parse(text, Path::new("a")).unwrap();
        for f in [5, 10, 15] {
            save(t.path(), &s, f, Snapshot::default()).unwrap();
        }
        let l: Vec<u32> = list(t.path()).into_iter().map(|x| x.0).collect();
        assert_eq!(l, vec![15, 10]);
        assert!(due(&s.output, 10) && !due(&s.output, 11) && !due(&s.output, 60));
    }

    #[test]
    fn frame_numbers_of_file_names() {
        assert_eq!(frame_of("frame_000012.ply"), Some(12));
        assert_eq!(frame_of(".frame_000012.ply.tmp"), Some(12));
        assert_eq!(frame_of("notes.txt"), None);
    }
}
