//! No heap allocation inside the step loop after the first step: a counting
//! global allocator watches a whole run of the cantilever and the pendulum
//! (modified Newton refreshing its LU, HHT and Newmark, sensors recording).

use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::sync::atomic::{AtomicUsize, Ordering};

use flexmb::integrator::{self, JacobianPolicy, Newton, NewtonOptions};
use flexmb::output::Recorder;
use flexmb::scene::{HhtDef, Scene};
use flexmb::system::System;
use flexmb::{Model, Scales, samples};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made after step 1 of a run of `scene` (the integrator with
/// the same recorder `Simulation::run` uses).
fn allocations_after_first_step(scene: &Scene) -> (usize, usize) {
    let model = Model::from_scene(scene).unwrap();
    let scales = Scales::from_def(&model, model.solver.scales).unwrap();
    let method = model.solver.method();
    let steps = (model.solver.end_time / model.solver.step).round() as usize;
    let mut recorder = Recorder::new(
        &model,
        &flexmb::scaling::Scaling::new(&model, scales),
        steps + 1,
    );
    let options = NewtonOptions {
        tolerance: model.solver.tolerance,
        max_iterations: model.solver.max_iterations,
        jacobian: JacobianPolicy::Reuse,
    };
    let mut system = System::new(model, scales);
    let mut newton = Newton::new(&system, options).unwrap();
    let q0 = system.initial_coordinates();
    let h = scene.solver.step / scales.time;
    let mut after_first = 0;
    let stats = integrator::integrate(&mut system, &mut newton, method, &q0, h, steps, |s| {
        recorder.record(s.t, s.q, s.v);
        if s.step == 1 {
            after_first = ALLOCATIONS.load(Ordering::Relaxed);
        }
    })
    .unwrap();
    let end = ALLOCATIONS.load(Ordering::Relaxed);
    // The counter sees the set-up's allocations: it is live.
    assert!(after_first > 0);
    (end - after_first, stats.factorizations)
}

#[test]
fn the_step_loop_does_not_allocate() {
    let mut hht = samples::pendulum(20);
    hht.solver.hht = Some(HhtDef { alpha: -0.1 });
    let mut scaled = samples::cantilever(20);
    scaled.solver.scales = flexmb::scene::ScalesDef::Paper;
    for (name, scene) in [
        ("cantilever", samples::cantilever(20)),
        ("pendulum", samples::pendulum(20)),
        ("hht pendulum", hht),
        ("scaled cantilever", scaled),
    ] {
        let (count, factorizations) = allocations_after_first_step(&scene);
        // The runs refactorise the matrix many times after step 1.
        assert!(factorizations > 2, "{name}: {factorizations}");
        assert_eq!(count, 0, "{name}: {count} allocations after the first step");
    }
}
