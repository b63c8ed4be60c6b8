//! Bad configuration is refused with an error naming the key, and nothing
//! panics. (The parameter-file layout is `ema_ros::params_file`'s; its
//! refusals are tested there and in `ema_twin`'s `config`.)

use ema_model::params::{parse_scalar, ModelParams, ParamError};

fn with(key: &str, value: &str) -> Result<ModelParams, ParamError> {
    ModelParams::from_flat(&[(key.to_string(), parse_scalar(value))])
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
fn the_defaults_are_valid() {
    ModelParams::default().validate().unwrap();
    assert_eq!(ModelParams::from_flat(&[]).unwrap(), ModelParams::default());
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
fn a_partial_set_takes_the_defaults_for_the_rest() {
    let p = with("motor.r", "1.6").unwrap();
    assert_eq!(p.motor.r, 1.6);
    assert_eq!(p.motor.l, ModelParams::default().motor.l);
}
