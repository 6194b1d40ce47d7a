//! A frame's products (figures, PLY, manifest, mesh) made on a thread of
//! their own while the simulation goes on with the next frame.
//!
//! Why: at res 64 the work between two frames (the volume figure, the PLY's
//! encoding and fsync, the manifest's) was ~20 ms of a ~150 ms frame, a
//! tenth of a bake, done while the solver's cores waited. On its own
//! thread it fills the time the simulation's parallel passes leave idle
//! (their serial sections, the solvers' reductions) and the disk's fsync
//! waits no longer stall the solver. The guarantees stay: each file is
//! still written atomically and listed only once it is in place, frames are
//! written in order, and every frame the simulation finished is written
//! before the bake returns, whether it ends, fails or is interrupted.

use super::{add_volumes, frame_entry_with, Advanced, FrameReport, HostTimes};
use crate::cache::CacheWriter;
use crate::collision::SolidField;
use crate::error::Result;
use crate::frame::PointFrame;
use crate::mesh::{self, MeshContext};
use crate::scene::Scene;
use crate::sim::Tally;
use std::sync::mpsc::{Receiver, Sender, SyncSender};
use std::sync::Arc;
use std::time::Instant;

/// A frame the simulation has finished, handed to the products thread.
pub(super) struct Finished {
    pub frame: u32,
    pub time: f64,
    pub points: Arc<PointFrame>,
    pub tally: Tally,
    pub step: Advanced,
    /// The simulation's wall time for the frame (for the report).
    pub wall_seconds: f64,
    /// The moving obstacles at the frame (None: none moves).
    pub moving: Option<super::MovingFrame>,
    /// The whitewater's particles at the frame (None: it is off).
    pub whitewater: Option<crate::frame::DiffuseFrame>,
    /// The particles' render attributes (None: `output.point_attributes`
    /// is off).
    pub attributes: Option<crate::frame::PointAttributes>,
}

/// What the products thread owns: the cache being written and what the
/// figures and the mesh read.
pub(super) struct Products<'a> {
    pub writer: CacheWriter,
    pub scene: Scene,
    pub solids: &'a SolidField,
    pub mesh_ctx: MeshContext<'a>,
}

impl Products<'_> {
    /// Writes each frame received, in order, reporting its manifest entry;
    /// stops at the first error (reported) or when the simulation hangs up.
    /// Returns the writer and its stages' wall times.
    pub fn run(
        mut self,
        jobs: Receiver<Finished>,
        done: Sender<Result<FrameReport>>,
    ) -> (CacheWriter, HostTimes) {
        let mut times = HostTimes::default();
        // The closed cells do not change between frames (removed obstacles
        // are a GPU-side swap; the figures keep the t = 0 cells, as before).
        let closed = self.solids.closed();
        // (The figures' and the mesh's parallel loops share the
        // simulation's pool: a one-thread pool of their own measured no
        // faster, 4.49 s against 4.26 s best of 8 at res 64.)
        for job in jobs {
            let result = self.write(&job, &closed, &mut times);
            let failed = result.is_err();
            if done.send(result).is_err() || failed {
                break;
            }
        }
        (self.writer, times)
    }

    fn write(
        &mut self,
        job: &Finished,
        closed: &[u8],
        times: &mut HostTimes,
    ) -> Result<FrameReport> {
        let t = Instant::now();
        let physics = &self.scene.physics;
        let mut entry = match &job.moving {
            // The volume against the solids where they are at the frame.
            Some(m) => {
                let closed = m.field.closed();
                frame_entry_with(job.frame, job.time, &job.points, &m.field, &closed, physics)
            }
            None => frame_entry_with(
                job.frame,
                job.time,
                &job.points,
                self.solids,
                closed,
                physics,
            ),
        };
        add_volumes(&mut entry, &job.tally, &self.scene);
        if let Some(m) = &job.moving {
            let poses: serde_json::Map<String, serde_json::Value> = m
                .poses
                .iter()
                .map(|(i, p)| (i.to_string(), serde_json::json!(p)))
                .collect();
            entry.extra.insert("obstacle_poses".into(), poses.into());
            entry
                .extra
                .insert("solid_work".into(), serde_json::json!(m.work));
        }
        if let Some(d) = &job.whitewater {
            let t = Instant::now();
            let rel = self.writer.write_whitewater(job.frame, job.time, d)?;
            entry.extra.insert("whitewater".into(), rel.into());
            entry
                .extra
                .insert("whitewater_count".into(), serde_json::json!(d.counts()));
            times.add("frame: whitewater PLY (products thread)", t);
        }
        entry.substeps = job.step.substeps;
        if let Some(st) = job.step.last {
            entry.pressure_iterations = st.pressure.iterations;
            entry.pressure_residual = st.pressure.residual;
        }
        times.add("frame: figures (products thread)", t);
        let t = Instant::now();
        self.writer
            .write_frame_with(entry.clone(), &job.points, job.attributes.as_ref())?;
        times.add("frame: PLY + manifest (products thread)", t);
        if self.scene.output.mesh {
            let t = Instant::now();
            let settings = &self.scene.mesh;
            mesh::mesh_into_cache(
                &mut self.writer,
                job.frame,
                &job.points,
                settings,
                &self.mesh_ctx,
            )?;
            times.add("frame: mesh (products thread)", t);
        }
        Ok(FrameReport {
            entry,
            wall_seconds: job.wall_seconds,
            pressure_iterations_total: job.step.iterations_total,
        })
    }
}

/// The simulation's end of the products thread: hands frames over and
/// collects their entries in order.
pub(super) struct Pipe {
    pub jobs: Option<SyncSender<Finished>>,
    pub done: Receiver<Result<FrameReport>>,
    /// Last frame handed over, and last frame known written.
    pub sent: u32,
    pub written: u32,
}

impl Pipe {
    /// Hands `job` over (waits while the thread is still on the frame before
    /// the last: at most two frames' particles are held). A thread that
    /// stopped has an error waiting: it is returned.
    pub fn send(&mut self, job: Finished, on_entry: &mut impl FnMut(&FrameReport)) -> Result<()> {
        let frame = job.frame;
        let sent = self.jobs.as_ref().map(|tx| tx.send(job).is_ok());
        if sent != Some(true) {
            // The thread hung up: its error is in the queue.
            self.wait_for(frame, on_entry)?;
        }
        self.sent = frame;
        Ok(())
    }

    /// Entries that are ready, without waiting.
    pub fn poll(&mut self, on_entry: &mut impl FnMut(&FrameReport)) -> Result<()> {
        while let Ok(r) = self.done.try_recv() {
            let e = r?;
            self.written = e.entry.frame;
            on_entry(&e);
        }
        Ok(())
    }

    /// Waits until `frame` is written (its file and manifest entry on disk).
    pub fn wait_for(&mut self, frame: u32, on_entry: &mut impl FnMut(&FrameReport)) -> Result<()> {
        while self.written < frame {
            match self.done.recv() {
                Ok(r) => {
                    let e = r?;
                    self.written = e.entry.frame;
                    on_entry(&e);
                }
                // Hung up without an error: only if nothing more was sent.
                Err(_) => break,
            }
        }
        Ok(())
    }

    /// Waits for every frame handed over.
    pub fn flush(&mut self, on_entry: &mut impl FnMut(&FrameReport)) -> Result<()> {
        self.wait_for(self.sent, on_entry)
    }
}
