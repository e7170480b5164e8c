//! The scenario files shipped with evdyn, compiled into the library so the CLI and the
//! Python wheel find them without a source tree.

/// (name, YAML text) of every bundled scenario; the name is the path under `scenarios/`
/// without `.yaml`.
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "paper/cornering",
        include_str!("../../../scenarios/paper/cornering.yaml"),
    ),
    ("paper/brake_rl", include_str!("../../../scenarios/paper/brake_rl.yaml")),
    ("paper/brake_rr", include_str!("../../../scenarios/paper/brake_rr.yaml")),
    (
        "paper/ripple_rl",
        include_str!("../../../scenarios/paper/ripple_rl.yaml"),
    ),
    (
        "paper/ripple_rr",
        include_str!("../../../scenarios/paper/ripple_rr.yaml"),
    ),
    ("paper/open_rl", include_str!("../../../scenarios/paper/open_rl.yaml")),
    ("lane_change", include_str!("../../../scenarios/lane_change.yaml")),
    (
        "lane_change_brake_rl",
        include_str!("../../../scenarios/lane_change_brake_rl.yaml"),
    ),
    ("braking", include_str!("../../../scenarios/braking.yaml")),
    (
        "braking_split_mu",
        include_str!("../../../scenarios/braking_split_mu.yaml"),
    ),
    ("acceleration", include_str!("../../../scenarios/acceleration.yaml")),
    (
        "driver/straight_100",
        include_str!("../../../scenarios/driver/straight_100.yaml"),
    ),
    ("driver/circle", include_str!("../../../scenarios/driver/circle.yaml")),
    (
        "driver/iso3888_2",
        include_str!("../../../scenarios/driver/iso3888_2.yaml"),
    ),
    (
        "driver/iso3888_1",
        include_str!("../../../scenarios/driver/iso3888_1.yaml"),
    ),
    (
        "mitigation/straight_100_mirror",
        include_str!("../../../scenarios/mitigation/straight_100_mirror.yaml"),
    ),
    (
        "mitigation/straight_100_yaw",
        include_str!("../../../scenarios/mitigation/straight_100_yaw.yaml"),
    ),
    (
        "maneuvers/fmvss126",
        include_str!("../../../scenarios/maneuvers/fmvss126.yaml"),
    ),
    (
        "maneuvers/step_steer",
        include_str!("../../../scenarios/maneuvers/step_steer.yaml"),
    ),
    (
        "maneuvers/iso4138",
        include_str!("../../../scenarios/maneuvers/iso4138.yaml"),
    ),
];

/// The YAML of a bundled scenario by name (`paper/cornering`), if it exists.
pub fn bundled(name: &str) -> Option<&'static str> {
    entry(name).map(|(_, y)| y)
}

/// The bundled (name, YAML) that `name` (`paper/cornering`, also written
/// `scenarios/paper/cornering.yaml`) stands for, if any.
pub fn entry(name: &str) -> Option<(&'static str, &'static str)> {
    let name = name.trim_end_matches(".yaml").trim_start_matches("scenarios/");
    BUNDLED.iter().find(|(n, _)| *n == name).copied()
}
