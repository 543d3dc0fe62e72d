//! `swarm faultsim`: thousands of seeded fault schedules hold every
//! invariant (the documented command runs 10 000); a seed replays with its
//! schedule printed; bad input is refused with status 2.

use std::process::Command;

/// How many schedules CI runs (about three minutes on two cores; README's
/// command runs 10 000).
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
    ] {
        assert!(out.contains(kind), "no schedule had {kind}: {out}");
    }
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
