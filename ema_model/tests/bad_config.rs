//! Bad configuration is refused with an error naming the key, and nothing
//! panics.

use ema_model::params::{ModelParams, ParamError, DEFAULT_PARAMS_YAML};

fn load(text: &str) -> Result<ModelParams, ParamError> {
    ModelParams::from_yaml_with_overrides(text, "ema_twin", &[], &["node"])
}

fn with(key: &str, value: &str) -> Result<ModelParams, ParamError> {
    ModelParams::from_yaml_with_overrides(
        DEFAULT_PARAMS_YAML,
        "ema_twin",
        &[(key.to_string(), ema_model::params::parse_scalar(value))],
        &["node"],
    )
}

fn assert_names(r: Result<ModelParams, ParamError>, needle: &str) {
    match r {
        Ok(_) => panic!("accepted, expected an error naming {needle}"),
        Err(e) => assert!(
            e.to_string().contains(needle),
            "`{e}` does not name {needle}"
        ),
    }
}

#[test]
fn embedded_default_is_valid_and_equals_code_defaults() {
    let p = load(DEFAULT_PARAMS_YAML).unwrap();
    assert_eq!(p, ModelParams::default());
}

#[test]
fn unknown_key_is_named() {
    assert_names(with("motor.rr", "1.0"), "rr");
    assert_names(with("bogus_group.x", "1.0"), "bogus_group");
    assert_names(with("sensors.current.gain", "1.0"), "gain");
}

#[test]
fn wrong_type_is_named() {
    assert_names(with("motor.pole_pairs", "ten"), "motor.pole_pairs");
    assert_names(with("ses.enabled", "3.5"), "ses.enabled");
    assert_names(
        with("inverter.voltage_limit", "sideways"),
        "inverter.voltage_limit",
    );
}

#[test]
fn out_of_range_and_non_finite_are_named() {
    for (k, v) in [
        ("motor.r", "-1.0"),
        ("motor.l", ".nan"),
        ("drivetrain.j_o", "0"),
        ("sim.substeps", "0"),
        ("sim.ts", ".inf"),
        ("drivetrain.gear_efficiency", "1.5"),
        ("monitors.osm_count", "0"),
        ("monitors.osm_filter_hz", "6000"),
        ("sensors.speed_filter_fc", "-3"),
        ("scenario.vq_f", "40"),
        ("load.static_torque", ".nan"),
        ("initial.theta_o", "0.5"),
    ] {
        assert_names(with(k, v), k);
    }
}

#[test]
fn mismatched_lists_are_named() {
    assert_names(with("motor.cogging_indices", "[10, 20]"), "cogging");
    assert_names(with("load.harmonic_phases", "[0.0]"), "harmonic");
}

#[test]
fn bad_layout_is_refused() {
    assert!(matches!(load("not: [valid"), Err(ParamError::Yaml(_))));
    assert!(matches!(load("- a\n- b\n"), Err(ParamError::Layout(_))));
    assert!(matches!(
        load("other_node:\n  ros__parameters: {}\n"),
        Err(ParamError::Layout(_))
    ));
    assert!(matches!(
        load("ema_twin:\n  params: {}\n"),
        Err(ParamError::Layout(_))
    ));
    // A valid file with only some keys takes the defaults for the rest.
    let p = load("ema_twin:\n  ros__parameters:\n    motor:\n      r: 1.6\n").unwrap();
    assert_eq!(p.motor.r, 1.6);
    assert_eq!(p.motor.l, 0.015);
}
