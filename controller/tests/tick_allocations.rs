//! The control tick allocates nothing after warm-up: a counting global allocator watches every
//! tick through approach, grasp and articulation (service calls, which may allocate, excluded).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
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
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let (cmd, status) = ctrl.tick(&state);
        let after = ALLOCATIONS.load(Ordering::Relaxed);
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
        ALLOCATIONS.load(Ordering::Relaxed) > 100,
        "the counting allocator is not in use"
    );
    assert_eq!(allocs, 0, "{allocs} allocations in {counted} ticks");
}
