//! The control tick allocates nothing after warm-up: a counting global allocator watches every
//! tick through approach, grasp and articulation (service calls, which may allocate, excluded).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

struct Counting;

/// Allocations of every thread.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Allocations of this thread: the tests run side by side, each counts its own.
    static THREAD_ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // Without allocating: a const-initialised thread local (none while the thread ends).
    let _ = THREAD_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// This thread's allocations so far.
fn thread_allocations() -> usize {
    THREAD_ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn when_the_controller_ticks_through_a_whole_episode_expect_zero_allocations_per_tick() {
    let (mut ctrl, mut state) = common::started(ControllerConfig::default());
    let (pts, mask) = common::panel_with_handle();
    let mut fake = common::UniformSlide([-1.0, 0.0, 0.0]);
    let (mut ticks, mut counted, mut allocs) = (0usize, 0usize, 0usize);
    let mut phases = std::collections::BTreeSet::new();
    while ticks < 40_000 {
        let before = thread_allocations();
        let (cmd, status) = ctrl.tick(&state);
        let after = thread_allocations();
        if ticks > 10 {
            allocs += after - before;
            counted += 1;
        }
        phases.insert(format!("{:?}", ctrl.phase()));
        match status {
            TickStatus::Fault(r) => {
                panic!("fault {r:?}: {:?}", ctrl.fault().map(|f| f.detail.clone()))
            }
            TickStatus::Done => break,
            TickStatus::NeedsService => {
                let input = PerceptionInput {
                    points: &pts,
                    mask: &mask,
                    camera_position: common::CAMERA_M,
                };
                ctrl.service(&state, &mut fake, Some(input)).unwrap();
            }
            TickStatus::Running => {}
        }
        // In the second segment the part holds the arm still until the controller sees the
        // stall; the ticks of its recovery (stop, yield, observe again) are counted too.
        if ctrl.steps_done() >= 7 && ctrl.stall_recoveries_done() == 0 {
            state.time_s += 1e-3;
            state.velocity_rad_s = [0.0; 7];
        } else {
            // Perfect tracking of the reference; the gripper closes on a 22 mm handle.
            common::track_perfectly(&mut state, &cmd);
        }
        if ctrl.phase() == Phase::Articulate && ctrl.steps_done() >= 21 {
            ctrl.request_release();
        }
        ticks += 1;
    }
    assert_eq!(
        ctrl.stall_recoveries_done(),
        1,
        "the stall was not recovered"
    );
    for p in [
        "Approach",
        "Grasp",
        "Articulate",
        "Replan",
        "Release",
        "Retreat",
    ] {
        assert!(phases.contains(p), "phase {p} was never ticked: {phases:?}");
    }
    assert!(counted > 10_000, "only {counted} ticks counted");
    assert!(
        ALLOCATIONS.load(Ordering::Relaxed) > 100 && thread_allocations() > 100,
        "the counting allocator is not in use"
    );
    assert_eq!(allocs, 0, "{allocs} allocations in {counted} ticks");
}

#[test]
fn when_a_grasp_misses_and_the_new_approach_stops_at_the_goal_expect_zero_allocations_per_tick() {
    // The first grasp's jaws close on nothing (recorded as a missed grasp in the tick); the
    // part reaches the goal half a second into the second approach, which stops there.
    let (mut ctrl, mut state) = common::started(ControllerConfig::default());
    let (pts, mask) = common::panel_with_handle();
    let mut fake = common::UniformSlide([-1.0, 0.0, 0.0]);
    let (mut counted, mut allocs) = (0usize, 0usize);
    let (mut approaches, mut approach_since, mut last_phase) = (0, 0.0, Phase::Observe);
    let mut status = TickStatus::Running;
    for ticks in 0..60_000 {
        let before = thread_allocations();
        let (cmd, s) = ctrl.tick(&state);
        let after = thread_allocations();
        status = s;
        if ticks > 10 {
            allocs += after - before;
            counted += 1;
        }
        let phase = ctrl.phase();
        if phase == Phase::Approach && last_phase != Phase::Approach {
            approaches += 1;
            approach_since = state.time_s;
        }
        last_phase = phase;
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                common::serve(&mut ctrl, &state, &mut fake, &pts, &mask);
            }
            TickStatus::Running => {}
        }
        if approaches == 2 && phase == Phase::Approach && state.time_s - approach_since > 0.5 {
            ctrl.request_release();
        }
        common::track_perfectly(&mut state, &cmd);
        if approaches == 1 && matches!(phase, Phase::Grasp | Phase::Release | Phase::Retreat) {
            state.gripper_opening_m = cmd.gripper_opening_m;
        }
    }
    assert_eq!(status, TickStatus::Done);
    assert_eq!(ctrl.regrasps_done(), 1, "the miss was not recovered");
    assert_eq!(approaches, 2);
    assert!(counted > 5_000, "only {counted} ticks counted");
    assert_eq!(allocs, 0, "{allocs} allocations in {counted} ticks");
}
