//! A phantom member: an independent Zenoh client holds robot 6's
//! liveliness token and says hello, and never answers. It joins a run
//! under way, so it is silent until it answers: the lockstep swarm keeps
//! at least 2/3 of the clean run's pace (before it earned its place by
//! answering, such an id took lockstep from 30 to 0.3 ticks/s), a real-time
//! one stays on time, and the world drops it once its member timeout
//! passes. Its own test binary: the rates are measured with no other test
//! beside it.

mod common;

use std::time::Duration;

use common::*;
use coverage_wire::{encode, HelloMsg, Message};

/// The id the phantom takes: one past the scenario's six, which the world
/// admits (it lies below `N + max(N, 64)`).
const PHANTOM: u32 = 6;

/// Runs `configs/paper.toml` (4 s) with `clock`; with `phantom`, robot 6's
/// token and hello come at tick 3 and the token is held to the end.
/// Returns the run's metrics of the law.
fn run(clock: &str, phantom: bool) -> serde_json::Value {
    let dir = tmp(&format!(
        "phantom-{clock}-{}",
        if phantom { "on" } else { "clean" }
    ));
    let path = paper(&dir, 4.0, "min_energy");
    let mut procs = Procs::default();
    let flags: &[&str] = if clock == "lockstep" {
        &["--pace", "1"]
    } else {
        &["--clock", "realtime"]
    };
    let world = start_swarm(&mut procs, &dir, &path, flags, 6);
    world.wait_for_tick(3);
    let runtime = runtime();
    let session = phantom.then(|| {
        runtime.block_on(async {
            let s = client_session(&world.endpoint).await;
            let keys = coverage_wire::Keys::new(&world.prefix);
            let token = s
                .liveliness()
                .declare_token(keys.alive(PHANTOM))
                .await
                .unwrap();
            let hello = HelloMsg::new(PHANTOM, None);
            s.put(keys.hello(PHANTOM), encode(&Message::Hello(hello)))
                .await
                .unwrap();
            (s, token)
        })
    });
    wait_world(&mut procs, Duration::from_secs(120));
    drop(session);
    let metrics = json(&world.out.join("metrics.json"));
    assert_eq!(
        robots_final(&metrics, "min_energy"),
        6,
        "the phantom was not dropped: {metrics}"
    );
    metrics["laws"]["min_energy"].clone()
}

#[test]
fn a_phantom_member_costs_neither_lockstep_nor_real_time_their_pace() {
    let rate = |m: &serde_json::Value| m["ticks_per_second"].as_f64().unwrap();
    let clean = rate(&run("lockstep", false));
    let haunted = rate(&run("lockstep", true));
    eprintln!("lockstep: clean {clean:.2}, with a phantom {haunted:.2} ticks/s");
    // The bound is 2/3. One tick timeout for the phantom, as before
    // newcomers earned their place, left 0.76 of the pace; none leaves all.
    assert!(
        haunted >= clean * 0.9,
        "{haunted:.1} ticks/s with a phantom member against {clean:.1} clean"
    );
    let share = |m: &serde_json::Value| m["on_time_share"].as_f64().unwrap();
    let clean = share(&run("realtime", false));
    let haunted = share(&run("realtime", true));
    eprintln!("real time: on time {clean:.3} clean, {haunted:.3} with a phantom");
    assert!(
        haunted >= clean * 2.0 / 3.0,
        "on-time share {haunted:.3} with a phantom member against {clean:.3} clean"
    );
}
