//! Controller configuration: bad values are refused with the field named.

use flowbot_controller::runtime::ControllerConfig;

fn refused(cfg: ControllerConfig) -> String {
    cfg.validate().unwrap_err().to_string()
}

#[test]
fn when_the_defaults_are_validated_expect_them_accepted() {
    ControllerConfig::default().validate().unwrap();
}

#[test]
fn when_the_arm_check_fraction_is_outside_zero_to_one_expect_an_error_naming_it() {
    for bad in [-0.1, 1.5, f64::NAN] {
        let msg = refused(ControllerConfig {
            arm_check_fraction: bad,
            ..Default::default()
        });
        assert!(msg.contains("arm_check_fraction"), "{msg}");
    }
    for good in [0.0, 0.8, 1.0] {
        ControllerConfig {
            arm_check_fraction: good,
            ..Default::default()
        }
        .validate()
        .unwrap();
    }
}

#[test]
fn when_the_horizon_is_zero_or_the_rate_is_too_high_expect_an_error_naming_the_field() {
    let msg = refused(ControllerConfig {
        horizon_steps: 0,
        ..Default::default()
    });
    assert!(msg.contains("horizon_steps"), "{msg}");
    let msg = refused(ControllerConfig {
        rate_hz: 50_000.0,
        ..Default::default()
    });
    assert!(msg.contains("rate_hz"), "{msg}");
}

#[test]
fn when_the_strong_flow_fraction_is_not_a_fraction_expect_an_error_naming_it() {
    for bad in [0.0, -0.5, 1.2, f64::NAN] {
        let mut cfg = ControllerConfig::default();
        cfg.contact.strong_flow_fraction = bad;
        let msg = refused(cfg);
        assert!(msg.contains("contact.strong_flow_fraction"), "{msg}");
    }
    let mut cfg = ControllerConfig::default();
    cfg.contact.strong_flow_fraction = 1.0;
    cfg.validate().unwrap();
}

#[test]
fn when_a_push_cosine_or_an_edge_overlap_is_out_of_range_expect_an_error_naming_it() {
    for bad in [-0.1, 1.5, f64::NAN] {
        let mut cfg = ControllerConfig::default();
        cfg.contact.push_min_cos = bad;
        let msg = refused(cfg);
        assert!(msg.contains("contact.push_min_cos"), "{msg}");
    }
    for bad in [-0.001, 0.2, f64::INFINITY] {
        let mut cfg = ControllerConfig::default();
        cfg.contact.edge_overlap_m = bad;
        let msg = refused(cfg);
        assert!(msg.contains("contact.edge_overlap_m"), "{msg}");
    }
    let mut cfg = ControllerConfig::default();
    cfg.contact.push_min_cos = 1.0;
    cfg.contact.edge_overlap_m = 0.0;
    cfg.validate().unwrap();
}

#[test]
fn when_a_step_motion_weight_or_a_missed_grasp_bound_is_out_of_range_expect_an_error_naming_it() {
    for bad in [-0.1, 1.01, f64::NAN] {
        let cfg = ControllerConfig {
            flow_step_motion_weight: bad,
            ..Default::default()
        };
        let msg = refused(cfg);
        assert!(msg.contains("flow_step_motion_weight"), "{msg}");
    }
    for bad in [-0.01, 0.11, f64::INFINITY] {
        let cfg = ControllerConfig {
            missed_grasp_radius_m: bad,
            ..Default::default()
        };
        let msg = refused(cfg);
        assert!(msg.contains("missed_grasp_radius_m"), "{msg}");
    }
    for bad in [-1.0, 91.0, f64::NAN] {
        let cfg = ControllerConfig {
            missed_grasp_angle_deg: bad,
            ..Default::default()
        };
        let msg = refused(cfg);
        assert!(msg.contains("missed_grasp_angle_deg"), "{msg}");
    }
    ControllerConfig {
        flow_step_motion_weight: 1.0,
        missed_grasp_radius_m: 0.0,
        missed_grasp_angle_deg: 90.0,
        ..Default::default()
    }
    .validate()
    .unwrap();
}

#[test]
fn when_more_regrasps_than_the_cap_are_asked_for_expect_an_error_naming_the_field() {
    let cfg = ControllerConfig {
        max_regrasps: flowbot_controller::runtime::config::MAX_REGRASPS + 1,
        ..Default::default()
    };
    let msg = refused(cfg);
    assert!(msg.contains("max_regrasps"), "{msg}");
    for ok in [0, flowbot_controller::runtime::config::MAX_REGRASPS] {
        let cfg = ControllerConfig {
            max_regrasps: ok,
            ..Default::default()
        };
        cfg.validate().unwrap();
    }
}

#[test]
fn when_more_stall_recoveries_than_the_cap_are_asked_for_expect_an_error_naming_the_field() {
    use flowbot_controller::runtime::config::MAX_STALL_RECOVERIES;
    let cfg = ControllerConfig {
        max_stall_recoveries: MAX_STALL_RECOVERIES + 1,
        ..Default::default()
    };
    let msg = refused(cfg);
    assert!(msg.contains("max_stall_recoveries"), "{msg}");
    for ok in [0, MAX_STALL_RECOVERIES] {
        let cfg = ControllerConfig {
            max_stall_recoveries: ok,
            ..Default::default()
        };
        cfg.validate().unwrap();
    }
}

#[test]
fn when_an_inference_fraction_or_tolerance_is_out_of_range_expect_an_error_naming_it() {
    use flowbot_controller::articulation::{Aggregation, InferenceConfig};
    let with = |f: &dyn Fn(&mut InferenceConfig)| {
        let mut cfg = ControllerConfig::default();
        f(&mut cfg.inference);
        cfg
    };
    for bad in [-0.1, 1.01, f64::NAN] {
        let msg = refused(with(&|i| i.twist_axis_weight = bad));
        assert!(msg.contains("inference.twist_axis_weight"), "{msg}");
        let msg = refused(with(&|i| i.prismatic_max_rotational_fraction = bad));
        assert!(
            msg.contains("inference.prismatic_max_rotational_fraction"),
            "{msg}"
        );
    }
    let msg = refused(with(&|i| i.inlier_distance_m = -0.01));
    assert!(msg.contains("inference.inlier_distance_m"), "{msg}");
    let msg = refused(with(&|i| {
        i.aggregation = Aggregation::Trimmed {
            trim_fraction: 0.95,
        }
    }));
    assert!(msg.contains("inference.aggregation.trim_fraction"), "{msg}");
    for bad in [-0.5, 4.5, f64::NAN] {
        let msg = refused(with(&|i| {
            i.aggregation = Aggregation::InverseRadius { power: bad }
        }));
        assert!(msg.contains("inference.aggregation.power"), "{msg}");
    }
    for good in [0.0, 0.5, 1.0] {
        with(&|i| {
            i.twist_axis_weight = good;
            i.prismatic_max_rotational_fraction = good;
        })
        .validate()
        .unwrap();
    }
}

#[test]
fn when_a_step_size_or_step_count_would_make_an_unbounded_plan_expect_an_error_naming_it() {
    let cases: [(&str, ControllerConfig); 7] = [
        (
            "revolute_step_rad",
            ControllerConfig {
                revolute_step_rad: 1e-6f64.to_radians(),
                ..Default::default()
            },
        ),
        (
            "prismatic_step_m",
            ControllerConfig {
                prismatic_step_m: 1e-9,
                ..Default::default()
            },
        ),
        (
            "horizon_steps",
            ControllerConfig {
                horizon_steps: 1_000_000,
                ..Default::default()
            },
        ),
        (
            "max_steps",
            ControllerConfig {
                max_steps: 1_000_000_000,
                ..Default::default()
            },
        ),
        (
            "goal_angle_rad",
            ControllerConfig {
                goal_angle_rad: 1e300,
                ..Default::default()
            },
        ),
        (
            "goal_length_m",
            ControllerConfig {
                goal_length_m: 1e9,
                ..Default::default()
            },
        ),
        (
            "timeout_s",
            ControllerConfig {
                timeout_s: f64::INFINITY,
                ..Default::default()
            },
        ),
    ];
    for (field, cfg) in cases {
        let msg = refused(cfg);
        assert!(msg.contains(field), "{field}: {msg}");
    }
    // The ends of the accepted ranges.
    for (rev_deg, pri_m) in [(0.1, 0.001), (45.0, 0.2)] {
        ControllerConfig {
            revolute_step_rad: f64::to_radians(rev_deg),
            prismatic_step_m: pri_m,
            ..Default::default()
        }
        .validate()
        .unwrap();
    }
}
