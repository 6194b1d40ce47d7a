//! The whitewater's bookkeeping on the host, shared by both engines: each
//! substep's parameters (`WhitewaterParams`), the slots in use, the
//! substep serial that keys every emission, and the frame's end, which
//! drops the removed particles, sorts the rest by emission key and gives
//! the new ones their ids (in key order, so ids rise along the list and
//! the frame is the same whatever order the slots were filled in). Its
//! state (serial, next id, the particles) rides in checkpoints as the
//! `whitewater` section, so a resumed bake continues bit for bit.

pub use super::passes::whitewater::{Diffuse, WhitewaterParams};
use crate::error::SimError;
use crate::frame::DiffuseFrame;
use crate::scene::Scene;

use super::contract::diffuse::{DEAD, NO_ID};

/// The checkpoint section's name.
pub const SECTION: &str = "whitewater";

#[derive(Debug, Clone)]
pub struct WhitewaterHost {
    settings: crate::scene::Whitewater,
    /// h^3, m^3: a surface cell's volume (emission_rate is per m^3).
    cell_volume: f64,
    /// Slots in use after the last substep (removed ones among them until
    /// the frame's end).
    pub count: u32,
    /// Substeps since t = 0.
    pub serial: u32,
    /// The id the next new particle gets.
    pub next_id: u32,
}

impl WhitewaterHost {
    /// The scene's whitewater, when it is on.
    pub fn new(scene: &Scene) -> Option<WhitewaterHost> {
        scene.whitewater.enabled.then(|| WhitewaterHost {
            settings: scene.whitewater.clone(),
            cell_volume: scene.domain.cell_size.powi(3),
            count: 0,
            serial: 0,
            next_id: 0,
        })
    }

    pub fn capacity(&self) -> u32 {
        self.settings.max_particles
    }

    /// The parameters of a substep of `dt`.
    pub fn params(&self, dt: f64) -> WhitewaterParams {
        let s = &self.settings;
        let pair = |r: [f64; 2]| [r[0] as f32, r[1] as f32];
        WhitewaterParams {
            expected: (s.emission_rate * self.cell_volume * dt) as f32,
            serial: self.serial,
            count: self.count,
            capacity: s.max_particles,
            trapped_air: pair(s.trapped_air),
            wave_crest: pair(s.wave_crest),
            energy: pair(s.kinetic_energy),
            lifetime: pair(s.lifetime),
            drag: s.drag as f32,
            bubble_drag: s.bubble_drag as f32,
            buoyancy: s.buoyancy as f32,
            pad: 0.0,
        }
    }

    /// After a substep: the slots now in use.
    pub fn finish(&mut self, count: u32) {
        self.count = count;
        self.serial = self.serial.wrapping_add(1);
    }

    /// The frame's end: the live particles in emission order, new ones
    /// given ids.
    pub fn compact(&mut self, mut d: Vec<Diffuse>) -> Vec<Diffuse> {
        d.retain(|p| p.kind() != DEAD);
        d.sort_unstable_by_key(Diffuse::key);
        for p in d.iter_mut().filter(|p| p.tag[2] == NO_ID) {
            p.tag[2] = self.next_id;
            self.next_id = self.next_id.wrapping_add(1);
        }
        self.count = d.len() as u32;
        d
    }

    /// The checkpoint section: serial, next id, count (u32 each), then the
    /// particles' 48 bytes each.
    pub fn encode(&self, d: &[Diffuse]) -> Vec<u8> {
        let mut out = Vec::with_capacity(12 + d.len() * 48);
        for v in [self.serial, self.next_id, d.len() as u32] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(bytemuck::cast_slice(d));
        out
    }

    /// Reads [`encode`]'s bytes back (the particles to load), checking
    /// their length and the capacity.
    pub fn decode(&mut self, bytes: &[u8]) -> Result<Vec<Diffuse>, SimError> {
        let bad = |m: String| SimError::Snapshot(format!("whitewater section: {m}"));
        if bytes.len() < 12 {
            return Err(bad(format!("{} bytes, at least 12 expected", bytes.len())));
        }
        let word =
            |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let (serial, next_id, n) = (word(0), word(4), word(8) as usize);
        if bytes.len() != 12 + n * 48 {
            return Err(bad(format!(
                "{} bytes for {n} particles ({} expected)",
                bytes.len(),
                12 + n * 48
            )));
        }
        if n > self.capacity() as usize {
            return Err(bad(format!(
                "{n} particles, more than max_particles ({})",
                self.capacity()
            )));
        }
        let d: Vec<Diffuse> = bytemuck::pod_collect_to_vec(&bytes[12..]);
        self.serial = serial;
        self.next_id = next_id;
        self.count = n as u32;
        Ok(d)
    }
}

/// A frame's diffuse particles as the cache writes them.
pub fn frame_of(d: &[Diffuse]) -> DiffuseFrame {
    DiffuseFrame {
        positions: d.iter().map(|p| [p.pos[0], p.pos[1], p.pos[2]]).collect(),
        velocities: d.iter().map(|p| [p.vel[0], p.vel[1], p.vel[2]]).collect(),
        ids: d.iter().map(|p| p.tag[2]).collect(),
        kinds: d.iter().map(|p| p.tag[3] as u8).collect(),
        life: d.iter().map(|p| p.vel[3]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::contract::diffuse::{FOAM, SPRAY};

    fn host() -> WhitewaterHost {
        let scene: Scene = serde_json::from_str(
            r#"{"domain": {"min": [0,0,0], "max": [1,1,1], "cell_size": 0.1},
                "fluid": [{"box": {"min": [0,0,0], "max": [0.5,0.5,0.5]}}],
                "whitewater": {"enabled": true, "max_particles": 10}}"#,
        )
        .unwrap();
        WhitewaterHost::new(&scene).unwrap()
    }

    fn at(serial: u32, key: u32, id: u32, kind: u32) -> Diffuse {
        Diffuse {
            tag: [serial, key, id, kind],
            ..Default::default()
        }
    }

    #[test]
    fn the_frame_end_drops_the_dead_sorts_by_key_and_gives_ids_in_order() {
        let mut h = host();
        h.next_id = 5;
        let d = vec![
            at(3, 9, NO_ID, FOAM),
            at(1, 2, 0, SPRAY),
            at(3, 1, NO_ID, SPRAY),
            at(2, 0, 1, DEAD),
        ];
        let out = h.compact(d);
        let tags: Vec<[u32; 4]> = out.iter().map(|p| p.tag).collect();
        assert_eq!(
            tags,
            vec![[1, 2, 0, SPRAY], [3, 1, 5, SPRAY], [3, 9, 6, FOAM]]
        );
        assert_eq!((h.count, h.next_id), (3, 7));
    }

    #[test]
    fn the_section_round_trips_and_refuses_a_wrong_length() {
        let mut h = host();
        h.serial = 42;
        h.next_id = 7;
        let d = vec![at(1, 2, 3, FOAM), at(4, 5, 6, SPRAY)];
        let bytes = h.encode(&d);
        let mut g = host();
        assert_eq!(g.decode(&bytes).unwrap(), d);
        assert_eq!((g.serial, g.next_id, g.count), (42, 7, 2));
        assert!(g.decode(&bytes[..bytes.len() - 1]).is_err());
    }
}
