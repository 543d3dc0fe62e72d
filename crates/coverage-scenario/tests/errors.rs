//! Every bad scenario is a clear error naming the file and the field.

use coverage_scenario::Scenario;

const PAPER: &str = include_str!("../../../configs/paper.toml");

fn err(text: &str) -> String {
    Scenario::from_toml(text, "bad.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn the_shipped_scenarios_parse() {
    for (name, text) in [
        ("paper", PAPER),
        ("moving", include_str!("../../../configs/moving.toml")),
    ] {
        let s = Scenario::from_toml(text, name).unwrap();
        assert_eq!(s.name, name);
    }
    let s = Scenario::from_toml(PAPER, "paper").unwrap();
    assert_eq!(s.robot_count(), 6);
    assert_eq!(s.steps(), 1818);
    // Eq. (20) with the typo fixed.
    assert_eq!(s.density, coverage_density::Density::paper());
}

#[test]
fn unknown_fields_are_errors() {
    let e = err(&PAPER.replace("kappa = 1.0", "kapa = 1.0"));
    assert!(e.starts_with("bad.toml: "), "{e}");
    assert!(e.contains("kapa"), "{e}");
    let e = err(&PAPER.replace("[arena]", "[arena]\nz = [0.0, 1.0]"));
    assert!(e.contains('z') && e.contains("line"), "{e}");
}

#[test]
fn out_of_range_values_name_the_field() {
    let cases = [
        ("dt = 0.033", "dt = -1.0", "time.dt"),
        ("kappa = 1.0", "kappa = 0.0", "law.kappa"),
        ("width = 0.4", "width = 0.0", "density.bump[0].width"),
        ("base = 1.0", "base = -2.0", "density.base"),
        (
            "max_wheel_speed = 12.5",
            "max_wheel_speed = nan",
            "dynamics.max_wheel_speed",
        ),
        ("x = [-1.6, 1.6]", "x = [1.6, -1.6]", "arena"),
        ("[-1.2, -0.8,", "[-9.2, -0.8,", "robots.initial[0]"),
    ];
    for (from, to, field) in cases {
        let text = PAPER.replacen(from, to, 1);
        assert_ne!(text, PAPER, "the case {from} -> {to} did not apply");
        let e = err(&text);
        assert!(e.contains(field), "expected {field} in: {e}");
    }
}

#[test]
fn syntax_errors_and_wrong_types_are_errors() {
    assert!(err("name = ").contains("bad.toml"));
    let e = err(&PAPER.replace("kind = \"min_energy\"", "kind = \"gradient\""));
    assert!(e.contains("gradient"), "{e}");
    let e = err(&PAPER.replace("model = \"unicycle\"", "model = 3"));
    assert!(e.contains("line"), "{e}");
}

#[test]
fn a_scenario_round_trips_through_toml() {
    let s = Scenario::from_toml(PAPER, "paper").unwrap();
    let back = Scenario::from_toml(&s.to_toml(), "again").unwrap();
    assert_eq!(s, back);
}

#[test]
fn overrides_apply_before_validation() {
    let set = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let s = Scenario::from_toml_with(
        PAPER,
        "paper",
        &set(&[
            "dynamics.model=single_integrator",
            "time.duration=5",
            "law.kind=\"lloyd\"",
        ]),
    )
    .unwrap();
    assert_eq!(s.dynamics.model, coverage_dynamics::Model::SingleIntegrator);
    assert_eq!(s.time.duration, 5.0);
    assert_eq!(s.law.kind, coverage_laws::LawKind::Lloyd);
    let e = Scenario::from_toml_with(PAPER, "paper", &set(&["law.kappa=-1"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("law.kappa") && e.contains("--set"), "{e}");
    let e = Scenario::from_toml_with(PAPER, "paper", &set(&["law.kapa=1"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("kapa"), "{e}");
    assert!(Scenario::from_toml_with(PAPER, "paper", &set(&["nonsense"])).is_err());
    // A value the schema refuses names its override, not a line of the
    // text made from the overrides.
    let e = Scenario::from_toml_with(
        PAPER,
        "paper",
        &set(&["time.duration=5", "law.kind=no_such_law"]),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("paper: --set law.kind=no_such_law: unknown variant `no_such_law`"),
        "{e}"
    );
    assert!(!e.contains("line "), "{e}");
}

const OBSTACLES: &str = include_str!("../../../configs/obstacles.toml");

/// `configs/obstacles.toml` with its obstacles replaced by `tables`.
fn with_obstacles(tables: &str) -> String {
    let start = OBSTACLES.find("# The shelf").unwrap();
    let end = OBSTACLES.find("[time]").unwrap();
    format!("{}{tables}\n{}", &OBSTACLES[..start], &OBSTACLES[end..])
}

#[test]
fn the_obstacle_scenario_parses_and_round_trips() {
    let s = Scenario::from_toml(OBSTACLES, "obstacles").unwrap();
    assert_eq!(s.robot_count(), 10);
    assert_eq!(s.obstacles().len(), 3);
    let back = Scenario::from_toml(&s.to_toml(), "again").unwrap();
    assert_eq!(s, back);
    // Without obstacles nothing new is written.
    assert!(!Scenario::from_toml(PAPER, "paper")
        .unwrap()
        .to_toml()
        .contains("obstacle"));
}

#[test]
fn bad_obstacles_name_the_obstacle_and_the_problem() {
    let square = "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.3, 0.0], [0.3, 0.3], [0.0, 0.3]]\n";
    let cases = [
        (
            "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.5, 0.0], [0.1, 0.1], [0.0, 0.5]]"
                .to_string(),
            "arena.obstacle[0].polygon: not convex",
        ),
        (
            format!("{square}[[arena.obstacle]]\npolygon = [[1.0, 0.0], [1.8, 0.0], [1.2, 0.5]]"),
            "arena.obstacle[1].polygon: outside the arena",
        ),
        (
            format!("{square}[[arena.obstacle]]\npolygon = [[0.2, 0.2], [0.6, 0.2], [0.4, 0.6]]"),
            "arena.obstacle[1].polygon: overlaps arena.obstacle[0]",
        ),
        (
            "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.5, 0.0]]".to_string(),
            "arena.obstacle[0].polygon: expected at least 3 vertices",
        ),
        (
            "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [0.2, 0.4]]"
                .to_string(),
            "arena.obstacle[0].polygon: vertices 0, 1 and 2 are collinear",
        ),
        (
            "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.5, nan], [0.2, 0.4]]".to_string(),
            "arena.obstacle[0].polygon: vertex 1 is not finite",
        ),
        (
            "[[arena.obstacle]]\npolygon = [[-1.5, -0.9], [-1.0, -0.9], [-1.2, -0.5]]".to_string(),
            "robots.initial[0]: (-1.35, -0.8) is inside arena.obstacle[0]",
        ),
        (
            "[[arena.obstacle]]\npolygon = [[0.0, 0.0], [0.3, 0.0], [0.3, 0.3]]\ncolour = \"red\""
                .to_string(),
            "colour",
        ),
    ];
    for (tables, want) in cases {
        let e = err(&with_obstacles(&tables));
        assert!(e.starts_with("bad.toml: "), "{e}");
        assert!(e.contains(want), "expected `{want}` in: {e}");
    }
    // Either orientation; touching (a shared edge, a vertex on the wall) is
    // not overlapping.
    let ok = with_obstacles(&format!(
        "{square}[[arena.obstacle]]\npolygon = [[0.3, 0.3], [0.3, 0.0], [0.6, 0.0]]\n[[arena.obstacle]]\npolygon = [[1.6, 0.0], [1.2, 0.2], [1.2, -0.2]]"
    ));
    let s = Scenario::from_toml(&ok, "ok").unwrap();
    assert_eq!(s.obstacles().len(), 3);
}
