//! A law injected from outside (the Python package's): what it sees is the
//! robot's own cell and integrals, its answer replaces the scenario's law,
//! and an error or a value that is not finite stops the robot.

use std::sync::{Arc, Mutex};

use coverage_dynamics::{Command, Pose};
use coverage_geometry::Vec2;
use coverage_laws::{LawKind, LawParams, LawStatus};
use coverage_robot::{ExternalCommand, ExternalLaw, LocalView, RobotBrain};
use coverage_scenario::Scenario;

/// What the law was shown: the robot, its neighbours, its centroid, the time.
type Shown = (u32, Vec<u32>, Vec2, f64);

/// Answers `answer` and keeps what it was shown.
#[derive(Debug)]
struct Fixed {
    answer: Option<Result<ExternalCommand, String>>,
    seen: Mutex<Vec<Shown>>,
}

impl ExternalLaw for Fixed {
    fn command(&self, v: &LocalView<'_>) -> Option<Result<ExternalCommand, String>> {
        let ids = v.neighbours.iter().map(|n| n.0).collect();
        self.seen
            .lock()
            .unwrap()
            .push((v.id, ids, v.integrals.centroid, v.t));
        self.answer.clone()
    }
}

fn brain(
    kind: LawKind,
    model: &str,
    answer: Option<Result<ExternalCommand, String>>,
) -> (RobotBrain, Arc<Fixed>) {
    let text = include_str!("../../../configs/paper.toml")
        .replace("model = \"unicycle\"", &format!("model = \"{model}\""));
    let s = Scenario::from_toml(&text, "paper").unwrap();
    let mut b = RobotBrain::new(0, &s, LawParams::paper(kind));
    let law = Arc::new(Fixed {
        answer,
        seen: Mutex::new(Vec::new()),
    });
    b.use_external(Some(law.clone()));
    let known = [
        (1, Vec2::new(0.5, 0.0)),
        (2, Vec2::new(-0.5, 0.3)),
        (3, Vec2::new(1.5, 0.9)),
    ];
    b.observe(Vec2::new(0.0, 0.0), &known, 10.0, &s.density, 2.0)
        .unwrap();
    (b, law)
}

#[test]
fn the_outside_law_sees_the_robots_own_view_and_decides() {
    let u = Vec2::new(0.03, -0.01);
    let (mut b, law) = brain(
        LawKind::Lloyd,
        "single_integrator",
        Some(Ok(ExternalCommand::Point(u))),
    );
    let d = b.decide(Pose::from_array([0.0; 3]), &[]);
    assert_eq!(d.command, Command::Velocity(u));
    assert_eq!(d.status, LawStatus::Ok);
    let seen = law.seen.lock().unwrap();
    let (id, neighbours, centroid, t) = &seen[0];
    assert_eq!(*id, 0);
    assert_eq!(*neighbours, b.cell().neighbors());
    assert_eq!(*centroid, b.integrals().centroid);
    assert_eq!(*t, 2.0);
    // Lloyd's law alone reads no derivative; with an outside law the
    // integrals are taken in full.
    assert!(b.integrals().dg_dx_self.norm() > 0.0);
}

#[test]
fn a_point_velocity_becomes_a_unicycles_command_and_a_direct_one_passes() {
    let u = Vec2::new(0.05, 0.0);
    let (mut b, _) = brain(
        LawKind::Lloyd,
        "unicycle",
        Some(Ok(ExternalCommand::Point(u))),
    );
    let d = b.decide(Pose::from_array([0.0; 3]), &[]);
    assert!(matches!(d.command, Command::Unicycle { v, .. } if (v - 0.05).abs() < 1e-12));
    let direct = Command::Unicycle { v: 0.1, omega: 2.0 };
    let (mut b, _) = brain(
        LawKind::Lloyd,
        "unicycle",
        Some(Ok(ExternalCommand::Direct(direct))),
    );
    let d = b.decide(Pose::from_array([0.0; 3]), &[]);
    assert_eq!(d.command, direct);
    // The controlled point's velocity: v ahead, l·ω across.
    assert!(
        (d.u - Vec2::new(0.1, 0.05 * 2.0)).norm() < 1e-12,
        "{:?}",
        d.u
    );
}

#[test]
fn no_answer_leaves_the_tick_to_the_scenarios_law() {
    let (mut with, _) = brain(LawKind::MinEnergy, "single_integrator", None);
    let s = Scenario::from_toml(include_str!("../../../configs/paper.toml"), "paper").unwrap();
    let s = Scenario::from_toml_with(
        &s.to_toml(),
        "paper",
        &["dynamics.model=single_integrator".into()],
    )
    .unwrap();
    let mut without = RobotBrain::new(0, &s, LawParams::paper(LawKind::MinEnergy));
    let known = [
        (1, Vec2::new(0.5, 0.0)),
        (2, Vec2::new(-0.5, 0.3)),
        (3, Vec2::new(1.5, 0.9)),
    ];
    without
        .observe(Vec2::new(0.0, 0.0), &known, 10.0, &s.density, 2.0)
        .unwrap();
    let p = Pose::from_array([0.0; 3]);
    assert_eq!(with.decide(p, &[]), without.decide(p, &[]));
}

#[test]
fn an_error_or_a_value_that_is_not_finite_stops_the_robot() {
    for answer in [
        Err("the law raised".to_owned()),
        Ok(ExternalCommand::Point(Vec2::new(f64::NAN, 0.0))),
        Ok(ExternalCommand::Direct(Command::Velocity(Vec2::new(
            f64::INFINITY,
            0.0,
        )))),
    ] {
        let (mut b, _) = brain(LawKind::Lloyd, "single_integrator", Some(answer));
        let d = b.decide(Pose::from_array([0.0; 3]), &[]);
        assert_eq!(d.status, LawStatus::Failed);
        assert_eq!(d.command, Command::Velocity(Vec2::zeros()));
    }
}
