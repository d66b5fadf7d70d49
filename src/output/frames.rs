//! Whole configurations of a run at frame times, for drawing it (the
//! viewer of `flexmb run --html`, [`crate::report::viewer`] with the
//! `report` feature).
//!
//! A run records its sensors at every step ([`super::Recorder`]); only a
//! run that asks for frames ([`crate::Simulation::run_with_frames`]) also
//! keeps every coordinate, and only at `count` steps evenly spaced over
//! the run: frame `k` of `count` is step `round(k N / (count - 1))` of the
//! run's `N` steps, the first at t = 0 and the last at the end. The
//! storage, `count` times the number of coordinates, is reserved before
//! the first step: recording allocates nothing.

use crate::integrator::State;
use crate::model::Model;
use crate::system::System;

/// The absolute coordinates (m, slopes, rad) of a run at its frame times,
/// with the model they belong to.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    model: Model,
    times: Vec<f64>,
    steps: Vec<usize>,
    /// Frame after frame, `n_q` coordinates each.
    coordinates: Vec<f64>,
}

impl Frames {
    /// The model whose coordinates these are (global indices as in
    /// [`Model::beams`], [`Model::rigids`], [`Model::point_masses`]).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Number of frames recorded.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when no frame was recorded.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Frame times (s), increasing from 0.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The run's step index of each frame (0 = initial state).
    pub fn steps(&self) -> &[usize] {
        &self.steps
    }

    /// The absolute coordinates of frame `k` (m, slopes, rad): `q0 + u`,
    /// in the model's coordinate order. Panics when `k >= len()`.
    pub fn coordinates(&self, k: usize) -> &[f64] {
        let n = self.model.n_q();
        &self.coordinates[k * n..(k + 1) * n]
    }
}

/// The most coordinates a [`FrameRecorder`] stores (8e8 bytes): a larger
/// request takes fewer frames instead of exhausting the memory.
pub const MAX_STORED: usize = 100_000_000;

/// Records [`Frames`] of a run of `steps` steps: the observer a run calls
/// after every step besides its [`super::Recorder`].
#[derive(Debug, Clone)]
pub struct FrameRecorder {
    frames: Frames,
    /// The run's steps `N`.
    run_steps: usize,
    /// Frames to take, `count`.
    count: usize,
}

impl FrameRecorder {
    /// A recorder of at most `max_frames` frames (at least 1, at most one
    /// per state: `steps + 1`, and at most `MAX_STORED` = 1e8 coordinates in
    /// all) of a run of `system` over `steps` steps.
    pub fn new(system: &System, steps: usize, max_frames: usize) -> Self {
        let model = system.model().clone();
        let n = model.n_q();
        let affordable = (MAX_STORED / n.max(1)).max(1);
        let count = max_frames.min(affordable).clamp(1, steps.saturating_add(1));
        Self {
            frames: Frames {
                model,
                times: Vec::with_capacity(count),
                steps: Vec::with_capacity(count),
                coordinates: Vec::with_capacity(count * n),
            },
            run_steps: steps,
            count,
        }
    }

    /// The step of frame `k`: `round(k N / (count - 1))` (0 for a single
    /// frame).
    fn step_of(&self, k: usize) -> usize {
        if self.count < 2 {
            return 0;
        }
        let (k, n, last) = (k as u128, self.run_steps as u128, self.count as u128 - 1);
        ((k * n + last / 2) / last) as usize
    }

    /// Keeps `s` when it is the next frame's step.
    pub fn record(&mut self, system: &System, s: &State) {
        let next = self.frames.times.len();
        if next >= self.count || s.step != self.step_of(next) {
            return;
        }
        self.frames.times.push(system.scaling().time(s.t));
        self.frames.steps.push(s.step);
        let q = s.q.iter().enumerate();
        self.frames
            .coordinates
            .extend(q.map(|(i, &x)| system.absolute_coordinate(i, x)));
    }

    /// The frames recorded.
    pub fn finish(self) -> Frames {
        self.frames
    }
}

#[cfg(test)]
mod tests {
    use crate::simulation::Simulation;

    #[test]
    fn a_huge_request_takes_what_memory_allows() {
        let scene = crate::samples::pendulum(4);
        let system = crate::system::System::new(
            crate::Model::from_scene(&scene).unwrap(),
            crate::Scales::identity(),
        );
        let n = system.model().n_q();
        // usize::MAX frames of a long run: capped by MAX_STORED, no overflow.
        let r = super::FrameRecorder::new(&system, usize::MAX - 1, usize::MAX);
        assert_eq!(r.count, super::MAX_STORED / n);
        // A short run still gets one frame per state.
        assert_eq!(super::FrameRecorder::new(&system, 10, usize::MAX).count, 11);
    }

    #[test]
    fn frames_are_evenly_spaced_steps_from_first_to_last() {
        let mut scene = crate::samples::pendulum(4);
        scene.solver.end_time = 0.1;
        scene.solver.step = 1e-3;
        let sim = Simulation::new(&scene).unwrap();
        let (run, frames) = sim.run_with_frames(7).unwrap();
        assert_eq!(frames.steps(), [0, 17, 33, 50, 67, 83, 100]);
        // Each frame's tip node is the tip sensor's sample at that step
        // (the Recorder's independent path from the same state).
        let tip = run.trajectory.sensor("tip").unwrap();
        let beam = &frames.model().beams[0];
        let d = beam.node_dof(beam.elements);
        for (k, &step) in frames.steps().iter().enumerate() {
            assert_eq!(frames.times()[k], run.trajectory.times[step]);
            let q = frames.coordinates(k);
            assert_eq!([q[d], q[d + 1]], tip[step], "frame {k}");
        }
        // More frames than states: one per state.
        let sim = Simulation::new(&scene).unwrap();
        let (_, all) = sim.run_with_frames(10_000).unwrap();
        assert_eq!(all.len(), 101);
        assert!(all.steps().iter().enumerate().all(|(k, &s)| s == k));
    }
}
