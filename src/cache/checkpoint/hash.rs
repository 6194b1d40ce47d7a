//! The checksum of a checkpoint and the hash that ties it to its scene.

use crate::scene::Scene;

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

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
}
