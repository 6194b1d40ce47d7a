//! Per-pass GPU time from timestamp queries, for `flip bake --stats` and the
//! benchmarks. Off unless asked for: resolving queries costs a readback per
//! submission, which a production bake should not pay.

use super::readback::map_staging;
use std::collections::BTreeMap;

const CAPACITY: u32 = 64;

pub struct Profiler {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    staging: wgpu::Buffer,
    labels: Vec<&'static str>,
    period_ns: f64,
    /// Label -> (total nanoseconds, passes).
    pub totals: BTreeMap<&'static str, (f64, u64)>,
}

impl Profiler {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Profiler {
        let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: CAPACITY * 2,
        });
        let size = CAPACITY as u64 * 2 * 8;
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Profiler {
            queries,
            resolve,
            staging,
            labels: Vec::new(),
            period_ns: queue.get_timestamp_period() as f64,
            totals: BTreeMap::new(),
        }
    }

    /// Timestamp writes for the next pass named `label` (None when full).
    pub fn writes(&mut self, label: &'static str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let i = self.labels.len() as u32;
        if i >= CAPACITY {
            return None;
        }
        self.labels.push(label);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * i),
            end_of_pass_write_index: Some(2 * i + 1),
        })
    }

    /// Records the resolve of this submission's queries.
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        let n = self.labels.len() as u32 * 2;
        if n == 0 {
            return;
        }
        enc.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.staging, 0, n as u64 * 8);
    }

    /// After the submission completed: adds its pass times to the totals.
    pub fn collect(&mut self, device: &wgpu::Device) {
        let n = self.labels.len();
        if n == 0 {
            return;
        }
        if let Ok(bytes) = map_staging(device, &self.staging, n as u64 * 16) {
            let stamps: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
            for (i, label) in self.labels.iter().enumerate() {
                let dt = stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * self.period_ns;
                let e = self.totals.entry(label).or_insert((0.0, 0));
                e.0 += dt;
                e.1 += 1;
            }
        }
        self.labels.clear();
    }

    /// Adds a CPU-measured phase (e.g. a solve with readbacks in between).
    pub fn add_wall(&mut self, label: &'static str, seconds: f64) {
        let e = self.totals.entry(label).or_insert((0.0, 0));
        e.0 += seconds * 1e9;
        e.1 += 1;
    }
}
