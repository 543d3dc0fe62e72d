//! The fault simulator: seeded schedules hold every invariant, a seed
//! replays exactly, and a planted bug is caught within a stated number of
//! seeds. (`swarm faultsim --seeds N` runs many more; CI runs thousands.)

use coverage_core::robot::PlantedBug;
use coverage_scenario::Scenario;
use coverage_sim::faultsim::{run_seed, run_seed_with, Invariant, RECOVERY_WINDOW};

fn faults() -> Scenario {
    let text = include_str!("../../../configs/faults.toml");
    Scenario::from_toml(text, "configs/faults.toml").expect("faults.toml loads")
}

#[test]
fn seeded_fault_schedules_hold_every_invariant() {
    let s = faults();
    // The world ticks through the recovery window at least.
    let least = (RECOVERY_WINDOW.as_secs_f64() / s.time.dt) as u64;
    for seed in 0..24 {
        let r = run_seed(&s, seed);
        assert!(r.violations.is_empty(), "seed {seed}: {:?}", r.violations);
        assert!(r.ticks > least, "seed {seed} ran only {} ticks", r.ticks);
    }
}

/// The four of the first 10 000 seeds that once broke an invariant, each
/// for its own reason: a robot fetching a density update refused its
/// neighbours' positions and sent none of its own (6571, 9576); a robot
/// did not wait for a neighbour back from an outage, whose positions came
/// after it computed (6946); a robot restarted while a forged pose was
/// about took it and stayed wedged, and its old command kept a lost robot
/// listed (6869). And three that a robot's restart from a folded density
/// history broke, when a dropped reply left it with an update still under
/// way as its oldest (6258, 7519, 7542). And two where an uncertified
/// robot moving away let go of a neighbour's cell before its watch grew,
/// and computed a tick with that neighbour's old position (7283, 9706).
/// And two where a restarted world's tick 0 waited half a second for
/// robots that never answered, and the tiling was checked at tick 1, when
/// a robot had not yet heard a neighbour silent on tick 0 (533, 949: the
/// check now wants two quiet ticks, not only 0.5 s). And those the lying
/// robots found: a forged position put a robot, on the key of a far cell,
/// where robots that never heard it took it (1: clocks now give each
/// member's cell); a hung robot's last command kept a killed one listed
/// (242, 461, 544, 1142, 1262, 1425, 1742: a silent member's command no
/// longer counts); and a robot back from a hang was judged by its first
/// cell, computed before it heard its neighbours (125, 141, 1161, 1322,
/// 1740: a member that answers again after none is a disturbance, as one
/// admitted is). And, in the first run of 10 000 with them, a forged
/// position of tick 0 taken while a restarted world had not begun, after
/// which the genuine copy and its successors were refused for several
/// ticks (2828, 5042, 8169: the next tick is now judged by either copy);
/// and a position far from its cell taken before any clock, or after a
/// forged clock without cells (2925, 5997, 8195: cells stay until a clock
/// gives others, and a clock's cells prune what lies far from them).
#[test]
fn the_seeds_that_once_broke_an_invariant_hold_it() {
    let s = faults();
    for seed in [
        1, 125, 141, 242, 461, 533, 544, 949, 1142, 1161, 1262, 1322, 1425, 1740, 1742, 2828, 2925,
        5042, 5997, 6258, 6571, 6869, 6946, 7283, 7519, 7542, 8169, 8195, 9576, 9706,
    ] {
        let r = run_seed(&s, seed);
        assert!(r.violations.is_empty(), "seed {seed}: {:?}", r.violations);
    }
}

#[test]
fn a_seed_replays_exactly() {
    let s = faults();
    for seed in [3, 17] {
        let a = run_seed(&s, seed);
        let b = run_seed(&s, seed);
        assert_eq!(a.ticks, b.ticks);
        assert_eq!(a.final_j.map(f64::to_bits), b.final_j.map(f64::to_bits));
        assert_eq!(a.j_per_second, b.j_per_second);
        assert_eq!(a.violations, b.violations);
        assert!(!a.schedule.faults.is_empty());
    }
}

/// The first seed (of `0..within`) at which `bug` breaks one of `expected`.
fn caught(bug: PlantedBug, expected: &[Invariant], within: u64) -> (u64, Invariant) {
    let s = faults();
    for seed in 0..within {
        let r = run_seed_with(&s, seed, &|robot| robot.plant(bug));
        if let Some(v) = r.violations.first() {
            assert!(
                r.violations.iter().any(|v| expected.contains(&v.invariant)),
                "seed {seed}: {bug:?} broke {:?}, expected one of {expected:?}",
                r.violations
            );
            return (seed, v.invariant);
        }
    }
    panic!("{bug:?} was not caught within {within} seeds");
}

#[test]
fn a_dead_robot_that_is_never_dropped_is_caught_within_ten_seeds() {
    let (seed, by) = caught(
        PlantedBug::NeverForget,
        &[Invariant::Detection, Invariant::Tiling, Invariant::Recovery],
        10,
    );
    println!("NeverForget caught at seed {seed} by \"{by}\"");
}

#[test]
fn an_update_applied_one_tick_early_is_caught_within_ten_seeds() {
    let (seed, by) = caught(PlantedBug::EarlyDensity, &[Invariant::DensityVersion], 10);
    println!("EarlyDensity caught at seed {seed} by \"{by}\"");
}

#[test]
fn seeds_with_sustained_loss_hold_and_are_judged_against_their_lossless_run() {
    let s = faults();
    let lossy: Vec<u64> = (0..400)
        .filter(|&seed| {
            coverage_sim::faultsim::Schedule::generate(seed, &s)
                .loss
                .is_some()
        })
        .take(6)
        .collect();
    assert_eq!(lossy.len(), 6, "a quarter of the seeds lose all along");
    let mut one_robot = false;
    for seed in lossy {
        let r = run_seed(&s, seed);
        let loss = r.schedule.loss.expect("a lossy seed");
        one_robot |= loss.robot.is_some();
        assert!(loss.rate > 0.0 && loss.rate <= coverage_sim::faultsim::MAX_LOSS);
        assert!(r.violations.is_empty(), "seed {seed}: {:?}", r.violations);
        // Judged against its lossless run: both figures of both runs.
        assert!(
            r.mean_j.is_some() && r.lossless_mean_j.is_some(),
            "seed {seed}"
        );
        assert!(r.last_second_j.is_some() && r.lossless_last_second_j.is_some());
    }
    assert!(one_robot, "no seed of these lost on one robot's link");
}
