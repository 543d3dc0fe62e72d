//! The run's record on its own: it observes the ticks the world reports,
//! follows the density updates the world schedules, and keeps the rows,
//! the failures' recovery and the partition check.

use coverage_core::{Applied, Failure, TickState, TickStep, WorldEnd, WorldOutput};
use coverage_density::{Bump, DensityUpdate, Weight};
use coverage_dynamics::Pose;
use coverage_geometry::Vec2;
use coverage_runlog::{LogOptions, Observer, RunLog, WorldObserver};
use coverage_scenario::Scenario;
use coverage_wire::CommandMsg;

fn paper() -> Scenario {
    let text = include_str!("../../../configs/paper.toml");
    Scenario::from_toml(text, "paper.toml").expect("paper.toml loads")
}

/// Tick `k` begun with the paper's robots where the scenario starts them.
fn began(s: &Scenario, k: u64) -> TickState {
    let poses: Vec<Pose> = s
        .robots
        .initial
        .iter()
        .map(|p| Pose::from_array(*p))
        .collect();
    TickState {
        k,
        steps: s.steps() as u64,
        t: k as f64 * s.time.dt,
        ids: (0..poses.len() as u32).collect(),
        last: vec![(0, 0); poses.len()],
        poses,
        density_version: 0,
        effort_total: 0.0,
    }
}

#[test]
fn a_tick_is_observed_as_an_observer_of_every_cell_sees_it() {
    let s = paper();
    let state = began(&s, 0);
    let mut watch = WorldObserver::new(&s);
    let seen = watch
        .take(&WorldOutput::Began(Box::new(state.clone())))
        .expect("a tick begun is observed");
    let points: Vec<Vec2> = state
        .poses
        .iter()
        .map(|p| p.controlled_point(&s.dynamics))
        .collect();
    let mut direct = Observer::new(s.rect(), s.quadrature_settings()).costs_only(true);
    let (j, h) = direct.observe(&points, &s.density, 0.0).unwrap();
    assert_eq!(
        (seen.j.to_bits(), seen.h.to_bits()),
        (j.to_bits(), h.to_bits())
    );
    assert_eq!(seen.points.len(), 6);
    assert!(seen.min_distance > 0.0 && !seen.outside);
    assert!(watch.error().is_none());
}

#[test]
fn the_record_follows_the_density_the_world_schedules() {
    let s = paper();
    let mut watch = WorldObserver::new(&s);
    let before = watch.observe(&began(&s, 100)).j;
    let update = DensityUpdate {
        version: 1,
        start: 0.0,
        duration: 0.1,
        bumps: vec![Bump {
            center: [1.0, 0.5],
            width: 0.05,
            weight: Weight::constant(500.0),
            orbit: None,
        }],
    };
    assert!(watch
        .take(&WorldOutput::Scheduled { t: 0.0, update })
        .is_none());
    assert_eq!(watch.density().latest_version(), 1);
    let after = watch.observe(&began(&s, 100)).j;
    assert!(
        after > before,
        "a heavy bump far from the robots: {before} -> {after}"
    );
}

#[test]
fn a_recovery_counts_from_j_when_the_first_robot_went() {
    let mut s = paper();
    // A density that does not move: J stays as the robots are.
    s.density = coverage_density::Density::uniform(1.0);
    let mut log = RunLog::new(&s, &LogOptions::default(), true);
    for k in 0..4 {
        log.record(&WorldOutput::Began(Box::new(began(&s, k))));
    }
    let rows = log.metrics().rows().to_vec();
    assert_eq!(rows.len(), 4);
    assert!(rows.windows(2).all(|w| w[0].j == w[1].j), "nobody moved");
    let lost = Failure {
        id: 5,
        killed_at: rows[1].t,
        detected_at: Some(rows[2].t),
    };
    log.record(&WorldOutput::Finished(Box::new(WorldEnd {
        members: Vec::new(),
        failures: vec![lost],
        density: s.density.clone(),
        tick_wall: std::time::Duration::from_secs(1),
        rejected: Default::default(),
    })));
    let fields = log.swarm_fields();
    // J never rose above its level when robot 5 went: back at the next tick.
    let recovery = fields["recovery_time_s"].as_f64().unwrap();
    assert!((recovery - s.time.dt).abs() < 1e-12, "{recovery}");
}

#[test]
fn the_members_own_cells_are_checked_against_the_arena() {
    let s = paper();
    let area = s.rect().area();
    let applied = |tick: u64, cells: &[f64]| -> Vec<Applied> {
        cells
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let mut c = CommandMsg::velocity(i as u32, tick, [0.0, 0.0]);
                c.cell_area = *a;
                Applied {
                    id: i as u32,
                    command: Some(c),
                    on_time: true,
                }
            })
            .collect()
    };
    let step = |cells: &[f64], members: usize, pending: bool| TickStep {
        k: 3,
        t: 0.1,
        applied: applied(3, cells),
        effort: 0.0,
        effort_applied: 0.0,
        latency: None,
        late: 0,
        members,
        failures_pending: pending,
    };
    let halves = [area / 2.0, area / 2.0];
    assert_eq!(step(&halves, 2, false).partition_gap(area), Some(0.0));
    assert_eq!(
        step(&halves, 3, false).partition_gap(area),
        None,
        "one missing"
    );
    assert_eq!(
        step(&halves, 2, true).partition_gap(area),
        None,
        "a failure open"
    );
    let gap = step(&[area / 2.0, area / 4.0], 2, false)
        .partition_gap(area)
        .unwrap();
    assert!((gap - 0.25).abs() < 1e-12, "{gap}");
}
