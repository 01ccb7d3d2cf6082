//! Configuration: TOML round trip, partial files, unknown keys and
//! validation errors that name the dotted field.
#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use slag_sim::{Interval, ScenarioConfig, SimError};

fn field_of(result: Result<(), SimError>) -> Option<String> {
    result.err().and_then(|e| e.field().map(str::to_owned))
}

#[test]
fn default_round_trips_through_toml() -> Result<(), SimError> {
    let default = ScenarioConfig::default();
    let text = default.to_toml_string()?;
    assert!(
        text.contains("[laser]") && text.contains("fov_rad"),
        "{text}"
    );
    assert_eq!(ScenarioConfig::from_toml_str(&text)?, default);
    // An empty file is the default too.
    assert_eq!(ScenarioConfig::from_toml_str("")?, default);
    Ok(())
}

#[test]
fn partial_file_overrides_only_what_it_names() -> Result<(), SimError> {
    let text = r#"
        [geometry]
        box_width_m = { min = 0.15, max = 0.2 }
        nominal_target_corner_m = [0.02, 0.4]

        [easy.occluder]
        angle_rad = { min = -0.1, max = 0.1 }
    "#;
    let config = ScenarioConfig::from_toml_str(text)?;
    let default = ScenarioConfig::default();
    assert_eq!(config.geometry.box_width_m, Interval::new(0.15, 0.2));
    assert_eq!(config.geometry.nominal_target_corner_m.y, 0.4);
    assert_eq!(config.easy.occluder.angle_rad, Interval::new(-0.1, 0.1));
    assert_eq!(
        config.easy.occluder.offset_x_m,
        default.easy.occluder.offset_x_m
    );
    assert_eq!(config.laser, default.laser);
    Ok(())
}

#[test]
fn unknown_keys_are_errors_that_name_them() {
    for (text, key) in [
        ("[laser]\nfovv = 1.0\n", "fovv"),
        ("[lasr]\nfov_rad = 1.0\n", "lasr"),
        (
            "[easy.occluder]\nangle = { min = 0.0, max = 0.1 }\n",
            "angle",
        ),
        (
            "[geometry]\nbox_width_m = { min = 0.1, max = 0.2, mean = 0.15 }\n",
            "mean",
        ),
        ("planner_horizon = 10\n", "planner_horizon"),
    ] {
        match ScenarioConfig::from_toml_str(text) {
            Err(SimError::Parse { reason }) => assert!(reason.contains(key), "{key}: {reason}"),
            other => panic!("{key}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn a_list_in_place_of_a_table_is_an_error_naming_it() {
    // serde reads an array in a struct's place by position: `[60]` would
    // set the laser's first field. It is refused, named by its path.
    let laser = ScenarioConfig::from_toml_str("laser = [60]\n").unwrap_err();
    assert_eq!(laser.field(), Some("laser"), "{laser}");
    let nested = ScenarioConfig::from_toml_str("[filter]\ngrid = [1, 2]\n").unwrap_err();
    assert_eq!(nested.field(), Some("filter.grid"), "{nested}");
    let trial = slag_sim::trial::TrialConfig::from_toml_str("planner = [4, 8]\n").unwrap_err();
    assert_eq!(trial.field(), Some("planner"), "{trial}");
    assert!(trial.to_string().contains("array"), "{trial}");
    let value =
        slag_sim::trial::TrialConfig::from_toml_str("[planner]\ncontroller = 3\n").unwrap_err();
    assert_eq!(value.field(), Some("planner.controller"), "{value}");
    // Arrays where the configuration has arrays stay fine.
    ScenarioConfig::from_toml_str("[filter.grid]\ns_m = { min = -0.12, max = 0.12, bins = 20 }\n")
        .unwrap();
}

#[test]
fn wrong_type_is_a_parse_error() {
    let result = ScenarioConfig::from_toml_str("[laser]\nnum_rays = \"sixty\"\n");
    assert!(matches!(result, Err(SimError::Parse { reason }) if reason.contains("num_rays")));
}

#[test]
fn validation_errors_name_the_field() {
    type Edit = fn(&mut ScenarioConfig);
    let cases: Vec<(&str, Edit)> = vec![
        ("laser.fov_rad", |c| c.laser.fov_rad = std::f64::consts::PI),
        ("laser.fov_rad", |c| c.laser.fov_rad = 0.0),
        ("laser.fov_rad", |c| c.laser.fov_rad = f64::NAN),
        ("laser.num_rays", |c| c.laser.num_rays = 0),
        // Sizes no allocation can hold are refused, not aborted on.
        ("laser.num_rays", |c| c.laser.num_rays = 1_000_000_000_000),
        ("physics.friction_quadrature_points", |c| {
            c.physics.friction_quadrature_points = 1 << 40
        }),
        ("filter.ransac.initial_scans", |c| {
            c.filter.ransac.initial_scans = usize::MAX
        }),
        ("laser.max_range_m", |c| c.laser.max_range_m = -1.0),
        ("laser.noise_sigma_m", |c| c.laser.noise_sigma_m = f64::NAN),
        ("control.dt_s", |c| c.control.dt_s = 0.0),
        ("control.max_speed_mps", |c| {
            c.control.max_speed_mps = f64::INFINITY
        }),
        ("geometry.paddle_width_m", |c| {
            c.geometry.paddle_width_m = -0.01
        }),
        ("geometry.box_width_m", |c| {
            c.geometry.box_width_m = Interval::new(0.3, 0.2)
        }),
        ("geometry.box_depth_m.min", |c| {
            c.geometry.box_depth_m = Interval::new(0.0, 0.2)
        }),
        ("geometry.nominal_target_corner_m.y", |c| {
            c.geometry.nominal_target_corner_m.y = f64::NAN
        }),
        ("physics.substeps", |c| c.physics.substeps = 0),
        // Counts that only cost time are bounded too: a typo is an error,
        // not a trial that never ends.
        ("physics.substeps", |c| c.physics.substeps = 1 << 40),
        ("filter.ransac.iterations", |c| {
            c.filter.ransac.iterations = 3_000_000_000
        }),
        ("easy.max_attempts", |c| c.easy.max_attempts = usize::MAX),
        // Values of the right type whose arithmetic overflows later (each
        // failed in the first update or plan with an unnamed NaN).
        ("filter.beam.outlier_weight", |c| {
            c.filter.beam.outlier_weight = 1e-300
        }),
        ("filter.beam.outlier_no_return_probability", |c| {
            c.filter.beam.outlier_no_return_probability = 1e-300
        }),
        ("filter.beam.hit_sigma_m", |c| {
            c.filter.beam.hit_sigma_m = Some(1e-300)
        }),
        ("filter.beam.hit_sigma_m", |c| {
            c.filter.beam.hit_sigma_m = Some(1e300)
        }),
        ("laser.max_range_m", |c| c.laser.max_range_m = 1e300),
        ("laser.noise_sigma_m", |c| c.laser.noise_sigma_m = 5.0),
        ("filter.grid.dy_m.max", |c| c.filter.grid.dy_m.max = 1e300),
        ("filter.grid.s_m.min", |c| c.filter.grid.s_m.min = -1e300),
        ("control.dt_s", |c| c.control.dt_s = 1e300),
        ("control.max_speed_mps", |c| c.control.max_speed_mps = 1e300),
        // A grid that would not fit the machine's memory (these aborted or
        // were killed for memory before they were refused).
        ("filter.grid", |c| c.filter.grid.s_m.bins = 100_000_000),
        ("filter.grid", |c| {
            c.filter.grid.s_m.bins = 1000;
            c.filter.grid.dx_m.bins = 1000;
            c.filter.grid.dy_m.bins = 1000;
            c.filter.grid.dtheta_rad.bins = 1000;
        }),
        ("filter.grid", |c| {
            c.filter.grid.s_m.bins = usize::MAX / 2;
            c.filter.grid.dx_m.bins = 4;
        }),
        ("physics.box_mass_kg.min", |c| {
            c.physics.box_mass_kg = Interval::new(-1.0, 1.0)
        }),
        ("physics.table_friction.max", |c| {
            c.physics.table_friction.max = f64::NAN
        }),
        ("physics.centre_of_friction_max_frac", |c| {
            c.physics.centre_of_friction_max_frac = 0.2
        }),
        ("easy.max_attempts", |c| c.easy.max_attempts = 0),
        ("easy.target.angle_rad", |c| {
            c.easy.target.angle_rad = Interval::new(-2.0, 0.0)
        }),
        ("hard.target.offset_y_m", |c| {
            c.hard.target.offset_y_m = Interval::new(0.1, -0.1)
        }),
        // Boxes within reach of the paddle's start.
        ("easy.target", |c| {
            c.geometry.nominal_target_corner_m.y = 0.1
        }),
        ("hard.target", |c| {
            c.hard.target.offset_y_m = Interval::new(-0.3, 0.0)
        }),
        ("easy.target", |c| c.geometry.start_clearance_m = 0.5),
    ];
    for (field, edit) in cases {
        let mut config = ScenarioConfig::default();
        edit(&mut config);
        assert_eq!(
            field_of(config.validate()).as_deref(),
            Some(field),
            "editing {field}"
        );
    }
}

#[test]
fn from_toml_str_validates() {
    let result = ScenarioConfig::from_toml_str("[control]\ndt_s = -0.1\n");
    match result {
        Err(err) => assert_eq!(err.field(), Some("control.dt_s"), "{err}"),
        Ok(_) => panic!("a negative dt was accepted"),
    }
    let nan = ScenarioConfig::from_toml_str("[laser]\nnoise_sigma_m = nan\n");
    assert_eq!(
        nan.err().as_ref().and_then(SimError::field),
        Some("laser.noise_sigma_m")
    );
}

/// The re-plan horizon policy is written as a table in the printed
/// configuration; a bad `min_actions` is an error naming the dotted field.
#[test]
fn replan_horizon_reads_from_its_table() -> Result<(), SimError> {
    use slag_core::planner::ReplanHorizon;
    use slag_sim::trial::TrialConfig;
    let text = "[planner.controller.replan_horizon]\npolicy = \"shrinking\"\nmin_actions = 5\n";
    let config = TrialConfig::from_toml_str(text)?;
    assert_eq!(
        config.planner.controller.replan_horizon,
        ReplanHorizon::Shrinking { min_actions: 5 }
    );
    assert_eq!(
        TrialConfig::default().planner.controller.replan_horizon,
        ReplanHorizon::Fixed
    );
    let zero = TrialConfig::from_toml_str(&text.replace('5', "0"));
    assert_eq!(
        zero.err().as_ref().and_then(SimError::field),
        Some("planner.controller.replan_horizon.min_actions")
    );
    Ok(())
}

/// A tagged table's keys belong to its variant: a misspelt key or one of
/// another variant is an error naming it (serde let `policy = "fixed"`
/// ignore them), and a patch that switches the variant does not inherit
/// the old variant's values.
#[test]
fn tagged_tables_refuse_keys_of_other_variants_and_do_not_inherit_them() {
    use slag_core::planner::{DivergenceTest, ReplanHorizon};
    use slag_sim::trial::TrialConfig;
    let horizon = |body: &str| {
        TrialConfig::from_toml_str(&format!("[planner.controller.replan_horizon]\n{body}\n"))
    };
    for (body, key) in [
        // (Keys are read in sorted order: `min_actions` is named first.)
        ("polcy = \"shrinking\"\nmin_actions = 5", "unknown field"),
        ("min_actions = 5", "min_actions"),
        ("policy = \"fixed\"\nmin_actions = 5", "min_actions"),
        ("bogus = 1", "bogus"),
    ] {
        let err = horizon(body)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains(key), "{body:?}: {err:?}");
    }
    assert_eq!(
        horizon("policy = \"fixed\"")
            .unwrap()
            .planner
            .controller
            .replan_horizon,
        ReplanHorizon::Fixed
    );
    let divergence = |body: &str| {
        TrialConfig::from_toml_str(&format!("[planner.controller.divergence]\n{body}\n"))
            .map(|c| c.planner.controller.divergence)
    };
    let default = TrialConfig::default().planner.controller.divergence;
    assert!(
        matches!(default, DivergenceTest::HypothesisRatio { .. }),
        "{default:?}"
    );
    // Switching the test needs its own threshold (the ratio's 0.8 is no
    // KL divergence in nats).
    let err = divergence("test = \"kl_divergence\"")
        .err()
        .map(|e| e.to_string());
    assert!(
        err.as_deref().is_some_and(|e| e.contains("threshold")),
        "{err:?}"
    );
    assert_eq!(
        divergence("test = \"kl_divergence\"\nthreshold = 2.0").unwrap(),
        DivergenceTest::KlDivergence { threshold: 2.0 }
    );
    // The same test with a new threshold merges as any table does.
    assert_eq!(
        divergence("threshold = 0.5").unwrap(),
        DivergenceTest::HypothesisRatio { threshold: 0.5 }
    );
}

/// The SQP's Hessian model is read in either case (it is written `"Auto"`,
/// every other setting's values in snake case); another word is an error
/// naming the values.
#[test]
fn the_hessian_setting_reads_in_either_case() {
    use slag_core::nlp::HessianApproximation;
    use slag_sim::trial::TrialConfig;
    let read = |value: &str| {
        TrialConfig::from_toml_str(&format!(
            "[planner.controller.planner.sqp]\nhessian = \"{value}\"\n"
        ))
        .map(|c| c.planner.controller.planner.sqp.hessian)
    };
    assert_eq!(read("bfgs").unwrap(), HessianApproximation::Bfgs);
    assert_eq!(read("Bfgs").unwrap(), HessianApproximation::Bfgs);
    assert_eq!(read("auto").unwrap(), HessianApproximation::Auto);
    // (Read as `Problem`, which the shooting transcription cannot give.)
    let problem = read("problem")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(problem.contains("gives no objective Hessian"), "{problem}");
    let err = read("newton")
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("newton") && err.contains("Bfgs"), "{err}");
}

/// `table.key` accepts exactly `[0, 1)`: 1, a negative, NaN and ∞ are
/// errors naming the dotted field; 0, a tiny and a middle value are not.
fn assert_half_open_fraction(table: &str, key: &str) {
    use slag_sim::trial::TrialConfig;
    let read = |value: &str| TrialConfig::from_toml_str(&format!("[{table}]\n{key} = {value}\n"));
    for bad in ["1.0", "-1e-300", "-0.1", "nan", "inf"] {
        let err = read(bad).err();
        assert_eq!(
            err.as_ref().and_then(SimError::field),
            Some(format!("{table}.{key}").as_str()),
            "{key} = {bad}: {err:?}"
        );
    }
    for good in ["0.0", "1e-250", "0.5"] {
        assert!(read(good).is_ok(), "{key} = {good}: {:?}", read(good).err());
    }
}

/// The motion guard's probability must lie in `[0, 1)`.
#[test]
fn target_guard_probability_is_validated() {
    assert_half_open_fraction("planner", "target_guard_probability");
}

#[test]
fn skip_below_is_validated() {
    assert_half_open_fraction("scenario.filter", "skip_below");
}

#[test]
fn flush_probability_is_validated() {
    use slag_sim::trial::TrialConfig;
    let field = |text: &str| {
        TrialConfig::from_toml_str(text)
            .err()
            .as_ref()
            .and_then(SimError::field)
            .map(str::to_owned)
    };
    assert_half_open_fraction("scenario.filter.beam", "flush_probability");
    // It needs the shared offset the flush pose is a value of.
    let per_ray =
        "[scenario.filter.beam]\nflush_probability = 0.3\noccluder_offset = \"per_ray\"\n";
    assert_eq!(
        field(per_ray).as_deref(),
        Some("scenario.filter.beam.flush_probability")
    );
    assert!(
        TrialConfig::from_toml_str("[scenario.filter.beam]\nflush_probability = 0.3\n").is_ok()
    );
}

#[test]
fn pressed_prior_is_validated() {
    assert_half_open_fraction("scenario.filter", "pressed_prior");
}

#[test]
fn occluder_faces_at_centre_needs_the_shared_offset() {
    use slag_sim::trial::TrialConfig;
    for extra in ["occluder_offset = \"per_ray\"", "bin_width_spread = false"] {
        let text = format!("[scenario.filter.beam]\noccluder_faces_at_centre = true\n{extra}\n");
        let err = TrialConfig::from_toml_str(&text).err();
        assert_eq!(
            err.as_ref().and_then(SimError::field),
            Some("scenario.filter.beam.occluder_faces_at_centre"),
            "{extra}"
        );
    }
    assert!(
        TrialConfig::from_toml_str("[scenario.filter.beam]\noccluder_faces_at_centre = true\n")
            .is_ok()
    );
}

/// The filter's fast path keeps a record per occluder position (distinct
/// `s + dx` value) and ray: with incommensurate `s` and `dx` bins every
/// pair of bins is its own position, and a grid within the cell limit can
/// still need more records than memory holds. That is refused naming the
/// grid; the same cells with commensurate bins are accepted.
#[test]
fn a_grid_whose_occluder_positions_need_too_much_memory_is_refused() {
    use nalgebra::Point2;
    use slag_sim::robot::{BoxTracking, FrontLine};
    let line = FrontLine {
        origin: Point2::new(0.0, 0.35),
        angle_rad: 0.0,
    };
    let mut config = ScenarioConfig::default();
    // 2 000 × 299 = 598 000 cells (dy and dθ one bin each, covering their
    // ranges), within the cell limit; the bins' widths 0.24 / 2000 and
    // 0.24 / 299 m share no multiple inside the grid, so nearly every
    // `(s, dx)` pair is its own position: ~598 000 × 60 rays.
    config.filter.grid.s_m.bins = 2000;
    config.filter.grid.dx_m.bins = 299;
    config.filter.grid.dy_m.bins = 1;
    config.filter.grid.dtheta_rad.bins = 1;
    assert!(config.validate().is_ok());
    match BoxTracking::new(&config, line) {
        Err(e) => assert_eq!(e.field(), Some("filter.grid"), "{e}"),
        Ok(_) => panic!("~598 000 occluder positions × 60 rays were accepted"),
    }
    // With the dx bin ten s bins (0.24 / 200 against 0.24 / 2000 m) the
    // positions are 2 000 + 10 × 199.
    config.filter.grid.dx_m.bins = 200;
    assert!(BoxTracking::new(&config, line).is_ok());
}

/// A noise-free laser is allowed, but the filter's hit σ then defaults to
/// 0: the error names the filter's key (which the user must set) and says
/// where its value came from, instead of reporting a key never written.
#[test]
fn a_noise_free_laser_asks_for_the_filters_hit_sigma() {
    for sigma in [0.0, 1e-300] {
        let mut config = ScenarioConfig::default();
        config.laser.noise_sigma_m = sigma;
        let err = config.validate().unwrap_err();
        assert_eq!(err.field(), Some("filter.beam.hit_sigma_m"), "{err}");
        let text = err.to_string();
        assert!(text.contains("laser.noise_sigma_m"), "{text}");
        // (Small numbers in exponent form, not 300 digits.)
        assert!(text.len() < 300, "{text}");
        config.filter.beam.hit_sigma_m = Some(0.01);
        assert!(config.validate().is_ok());
    }
}
