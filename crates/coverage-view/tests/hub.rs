//! What the page may send and what it is sent: edits are checked before
//! they reach the world, a replay takes none, frames carry the heat map.

mod common;

use common::info;
use coverage_density::Density;
use coverage_view::{Hub, EDIT_QUEUE, HISTORY_POINTS};
use coverage_wire::{ViewMsg, ViewRobot};
use serde_json::Value;

fn frame(tick: u64) -> ViewMsg {
    ViewMsg::new(
        tick,
        tick as f64 * 0.033,
        100,
        0,
        0.5,
        0.01,
        vec![ViewRobot::new(
            0,
            [0.0, 0.0, 0.0],
            [0.05, 0.0],
            [0.1, 0.1],
            0,
            0,
        )],
        vec![vec![[-1.6, -1.0], [1.6, -1.0], [1.6, 1.0], [-1.6, 1.0]]],
    )
}

fn reply(hub: &Hub, text: &str) -> Value {
    serde_json::from_str(&hub.from_page(text, true)).unwrap()
}

#[test]
fn edits_are_checked_before_they_are_forwarded() {
    let (tx, mut rx) = coverage_view::edit_channel();
    let hub = Hub::new(info("live"), Density::paper(), Some(tx));
    let good = r#"{"type":"edit","based_on":0,"transition":99,"bumps":[{"center":[0.5,0.5],"width":0.1,"weight":{"mean":200}}]}"#;
    assert_eq!(reply(&hub, good)["type"], "ack");
    let sent = rx.try_recv().unwrap();
    assert_eq!(sent.bumps.len(), 1);
    assert_eq!(sent.transition, 30.0, "the transition is clamped");
    for (bad, says) in [
        ("not json", "unreadable"),
        (r#"{"type":"dance"}"#, "unreadable"),
        (
            r#"{"type":"edit","based_on":0,"bumps":[{"center":[5.0,0.0],"width":0.1,"weight":{"mean":1}}]}"#,
            "outside the arena",
        ),
        (
            r#"{"type":"edit","based_on":0,"bumps":[{"center":[0.0,0.0],"width":-0.1,"weight":{"mean":1}}]}"#,
            "bump[0].width",
        ),
        (
            r#"{"type":"edit","based_on":0,"bumps":[{"center":[0.0,0.0],"width":0.1,"weight":{"mean":-5}}]}"#,
            "weight.mean",
        ),
    ] {
        let r = reply(&hub, bad);
        assert_eq!(r["type"], "error", "{bad}");
        assert!(r["message"].as_str().unwrap().contains(says), "{bad}: {r}");
    }
    let many = format!(
        r#"{{"type":"edit","based_on":0,"bumps":[{}]}}"#,
        vec![r#"{"center":[0,0],"width":0.1,"weight":{"mean":1}}"#; 65].join(",")
    );
    assert!(reply(&hub, &many)["message"]
        .as_str()
        .unwrap()
        .contains("at most 64"));
    assert!(rx.try_recv().is_err(), "no bad edit was forwarded");
}

/// The channel to the world is bounded: with the world's side stalled, the
/// edits that fit wait in order, the next is refused with a reply that says
/// why, and once the world takes one there is room again. A closed channel
/// (the run over) is refused too.
#[test]
fn a_stalled_world_side_holds_at_most_the_queue() {
    let (tx, mut rx) = coverage_view::edit_channel();
    let hub = Hub::new(info("live"), Density::paper(), Some(tx));
    let edit = |k: usize| {
        format!(
            r#"{{"type":"edit","based_on":0,"bumps":[{{"center":[0.5,0.5],"width":0.1,"weight":{{"mean":{}}}}}]}}"#,
            k + 1
        )
    };
    for k in 0..EDIT_QUEUE {
        assert_eq!(reply(&hub, &edit(k))["type"], "ack", "edit {k}");
    }
    let full = reply(&hub, &edit(EDIT_QUEUE));
    assert_eq!(full["type"], "error");
    assert!(
        full["message"]
            .as_str()
            .unwrap()
            .contains("has not taken the last 64 edits"),
        "{full}"
    );
    assert_eq!(rx.try_recv().unwrap().bumps[0].weight[0], 1.0, "in order");
    assert_eq!(reply(&hub, &edit(EDIT_QUEUE))["type"], "ack", "room again");
    let mut left = 0;
    while rx.try_recv().is_ok() {
        left += 1;
    }
    assert_eq!(left, EDIT_QUEUE);
    drop(rx);
    let over = reply(&hub, &edit(0));
    assert!(
        over["message"]
            .as_str()
            .unwrap()
            .contains("the run is over"),
        "{over}"
    );
}

#[test]
fn a_replay_takes_no_edits() {
    let hub = Hub::new(info("replay"), Density::paper(), None);
    let r = reply(&hub, r#"{"type":"edit","based_on":0,"bumps":[]}"#);
    assert_eq!(r["type"], "error");
    assert!(r["message"].as_str().unwrap().contains("replay"));
}

#[test]
fn frames_carry_the_density_sampled_at_their_time() {
    let hub = Hub::new(info("live"), Density::paper(), None);
    assert!(hub.frame_json().is_none());
    hub.frame(frame(3));
    let (tick, text) = hub.frame_json().unwrap();
    assert_eq!(tick, 3);
    let v: Value = serde_json::from_str(&text).unwrap();
    let heat = &v["heat"];
    let (nx, ny) = (heat["nx"].as_u64().unwrap(), heat["ny"].as_u64().unwrap());
    assert_eq!(heat["values"].as_array().unwrap().len() as u64, nx * ny);
    // The brightest sample is at the paper's narrow bump near (0.6, 0.2).
    let values: Vec<u64> = heat["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    let best = values
        .iter()
        .enumerate()
        .max_by_key(|(_, v)| **v)
        .unwrap()
        .0 as u64;
    let x = -1.6 + (best % nx) as f64 * 3.2 / nx as f64;
    let y = 1.0 - (best / nx) as f64 * 2.0 / ny as f64;
    assert!(
        (x - 0.6).abs() < 0.1 && (y - 0.2).abs() < 0.1,
        "peak at ({x}, {y})"
    );
    let state: Value = serde_json::from_str(&hub.state_json()).unwrap();
    assert_eq!(state["robots"], 1);
}

#[test]
fn the_charts_history_stays_bounded() {
    let hub = Hub::new(info("live"), Density::paper(), None);
    for k in 0..(3 * HISTORY_POINTS as u64) {
        hub.frame(frame(k));
    }
    let v: Value = serde_json::from_str(&hub.hello_json(false)).unwrap();
    let n = v["history"].as_array().unwrap().len();
    assert!(
        n < HISTORY_POINTS && n > HISTORY_POINTS / 4,
        "{n} points kept"
    );
}

#[test]
fn a_replay_shows_the_version_in_force_at_the_frame_a_live_view_the_newest() {
    let mut d = Density::paper();
    let mut bumps = d.bumps.clone();
    bumps.pop();
    d.push_update(coverage_density::DensityUpdate {
        version: 1,
        start: 1.0,
        duration: 0.5,
        bumps,
    })
    .unwrap();
    let replay = Hub::new(info("replay"), d.clone(), None);
    let version = |hub: &Hub| {
        let (v, text) = hub.density_json();
        let j: Value = serde_json::from_str(&text).unwrap();
        (v, j["bumps"].as_array().unwrap().len())
    };
    replay.frame(frame(3)); // t = 0.099 s
    assert_eq!(version(&replay), (0, 2));
    replay.frame(frame(60)); // t = 1.98 s
    assert_eq!(version(&replay), (1, 1));
    let (tx, _rx) = coverage_view::edit_channel();
    let live = Hub::new(info("live"), d, Some(tx));
    live.frame(frame(3));
    assert_eq!(version(&live), (1, 1), "live: edits build on the newest");
}

#[test]
fn a_page_without_the_token_is_read_only() {
    let (tx, mut rx) = coverage_view::edit_channel();
    let hub = Hub::new(info("live"), Density::paper(), Some(tx));
    let edit = r#"{"type":"edit","based_on":0,"bumps":[{"center":[0.5,0.5],"width":0.1,"weight":{"mean":200}}]}"#;
    let v: Value = serde_json::from_str(&hub.from_page(edit, false)).unwrap();
    assert_eq!(v["type"], "error");
    assert!(v["message"].as_str().unwrap().contains("read-only"), "{v}");
    assert!(
        rx.try_recv().is_err(),
        "a read-only page's edit was forwarded"
    );
    let hello = |editor| -> Value { serde_json::from_str(&hub.hello_json(editor)).unwrap() };
    assert_eq!(hello(false)["editable"], false);
    assert_eq!(hello(true)["editable"], true);
    // A replay takes no edits, token or not.
    let replay = Hub::new(info("replay"), Density::paper(), None);
    let v: Value = serde_json::from_str(&replay.hello_json(true)).unwrap();
    assert_eq!(v["editable"], false);
}

/// A frame's message is built once and given to every page, until a new
/// frame or a new density makes it stale.
#[test]
fn a_frame_is_built_once_and_rebuilt_when_the_density_changes() {
    let hub = Hub::new(info("live"), Density::paper(), None);
    hub.frame(frame(3));
    let (_, first) = hub.frame_json().unwrap();
    assert_eq!(hub.frame_json().unwrap().1, first);
    let mut flat = Density::paper();
    flat.bumps.clear();
    hub.density(flat);
    let (tick, flat_text) = hub.frame_json().unwrap();
    assert_eq!(tick, 3);
    assert_ne!(flat_text, first, "a density change left the old heat map");
    hub.frame(frame(4));
    assert_eq!(hub.frame_json().unwrap().0, 4);
}
