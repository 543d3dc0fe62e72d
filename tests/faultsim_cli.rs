//! `swarm faultsim`: thousands of seeded fault schedules hold every
//! invariant (the documented command runs 10 000); a seed replays with its
//! schedule printed; bad input is refused with status 2.

use std::process::Command;

/// How many schedules CI runs (about three minutes on two cores;
/// docs/fault-simulation.md's command runs 10 000).
const CI_SEEDS: u64 = 2000;

fn faultsim(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("faultsim")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn two_thousand_fault_schedules_hold_every_invariant() {
    // With the default position every other tick.
    let n = CI_SEEDS.to_string();
    let o = faultsim(&["--seeds", &n]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.contains(&format!("{CI_SEEDS} schedules")), "{out}");
    assert!(out.contains("every invariant held"), "{out}");
    for kind in [
        "kills",
        "restarts",
        "joins",
        "world stalls",
        "world restarts",
        "edits",
        "network spells",
        "forged messages",
        "robots hung",
    ] {
        assert!(out.contains(kind), "no schedule had {kind}: {out}");
    }
}

/// A position every tick (the paper's protocol) and every third tick keep
/// every invariant too (the default, every other tick, is the test above),
/// the cells' tiling among them: each robot builds its own cell around the
/// position its neighbours hold of it.
#[test]
fn fault_schedules_hold_every_invariant_with_a_position_every_tick_or_every_third() {
    for (k, every) in [("1", ""), ("3", ", positions every 3 ticks")] {
        let o = faultsim(&["--seeds", "300", "--position-every", k]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "K = {k}: {out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let head =
            format!("300 schedules on faults (12 robots, lloyd{every}, tuning drawn per seed):");
        assert!(out.contains(&head), "K = {k}: {out}");
        assert!(out.contains("every invariant held"), "K = {k}: {out}");
    }
}

/// Every seed draws the robots' tuning within its ranges; with
/// `--default-tuning` every robot runs the defaults, as processes do, and
/// the invariants hold too.
#[test]
fn fault_schedules_hold_every_invariant_with_the_default_tuning() {
    let o = faultsim(&["--seeds", "100", "--default-tuning"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.contains(
            "100 schedules on faults (12 robots, lloyd, positions every 2 ticks, default tuning):"
        ),
        "{out}"
    );
    assert!(out.contains("every invariant held"), "{out}");
}

#[test]
fn one_seed_replays_with_its_schedule() {
    let a = faultsim(&["--seed", "17"]);
    let b = faultsim(&["--seed", "17"]);
    assert!(a.status.success());
    let (a, b) = (
        String::from_utf8_lossy(&a.stdout),
        String::from_utf8_lossy(&b.stdout),
    );
    assert!(a.contains("seed 17:") && a.contains("final J"), "{a}");
    // Everything but the wall time is the same.
    let strip = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.contains(" ticks in "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&a), strip(&b));
}

#[test]
fn bad_input_is_refused_with_status_2() {
    for args in [
        &["--seeds", "0"][..],
        &["--seeds", "-3"],
        &["--seed", "x"],
        &["--scenario", "/nonexistent.toml"],
        &["--set", "law.kind=lee_centralized"],
        &["--position-every", "0"],
        &["--position-every", "4"],
    ] {
        let o = faultsim(args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
