//! A run is a pure function of its inputs: bit-identical run to run, and
//! independent of the thread count.

use coverage_laws::{LawKind, LawParams};
use coverage_scenario::Scenario;
use coverage_sim::{simulate, SimOptions};

fn paper() -> Scenario {
    Scenario::from_toml(include_str!("../../../configs/paper.toml"), "paper").unwrap()
}

#[test]
fn the_paper_scenario_is_bit_for_bit_reproducible() {
    let s = paper();
    let opts = SimOptions {
        record_trajectory: true,
        ..SimOptions::default()
    };
    for kind in LawKind::ALL {
        let a = simulate(&s, LawParams { kind, ..s.law }, &opts, &mut |_, _| {});
        let b = simulate(&s, LawParams { kind, ..s.law }, &opts, &mut |_, _| {});
        assert_eq!(a, b, "{kind} differs run to run");
        assert_eq!(a.trajectory.len(), s.steps() + 1);
    }
}

#[test]
fn parallel_and_serial_ticks_agree_bit_for_bit() {
    // 60 robots: above the parallel threshold.
    let mut s = paper();
    s.robots.initial = (0..60)
        .map(|k| {
            [
                -1.5 + 3.0 * ((k * 37) % 60) as f64 / 60.0,
                -0.95 + 1.9 * ((k * 11) % 60) as f64 / 60.0,
                0.3 * k as f64,
            ]
        })
        .collect();
    s.time.duration = 1.0;
    assert!(s.robot_count() >= coverage_sim::PARALLEL_THRESHOLD);
    let opts = SimOptions {
        record_trajectory: true,
        ..SimOptions::default()
    };
    let law = LawParams {
        kind: LawKind::LeeNeumann,
        ..s.law
    };
    let parallel = simulate(&s, law, &opts, &mut |_, _| {});
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let serial = pool.install(|| simulate(&s, law, &opts, &mut |_, _| {}));
    assert_eq!(parallel, serial);
}
