//! Start-up: the session, every subscription and queryable, the view and
//! the recorder; then the run, and telling every robot it is over.

use std::collections::{BTreeMap, BTreeSet};
use std::time::Duration;

use coverage_record::Recorder;
use coverage_wire::{Keys, Message, Phase};
use coverage_zenoh::zenoh::sample::SampleKind;
use coverage_zenoh::Traffic;
use tokio::sync::mpsc::unbounded_channel;

use super::{Event, Setup, World};
use crate::Mode;

pub(crate) async fn run(setup: Setup) -> Result<(), String> {
    let session = coverage_zenoh::zenoh::open(setup.config.clone())
        .await
        .map_err(|e| format!("cannot open a Zenoh session: {e}"))?;
    let keys = Keys::new(&setup.args.prefix);
    let traffic = Traffic::default();
    let (tx, rx) = unbounded_channel();
    let mut subs = Vec::new();
    for key in [keys.all_commands(), keys.all_hellos()] {
        let (t, tx, k) = (traffic.clone(), tx.clone(), keys.clone());
        let sub = session
            .declare_subscriber(key)
            .callback(move |s| {
                let ev = match t.decode_robot_sample(&s, &k) {
                    Some(Message::Command(c)) => Event::Command(c),
                    Some(Message::Hello(h)) => Event::Hello(h),
                    Some(_) => {
                        t.reject();
                        return;
                    }
                    None => return,
                };
                let _ = tx.send(ev);
            })
            .await
            .map_err(|e| e.to_string())?;
        subs.push(sub);
    }
    let (k2, tx2) = (keys.clone(), tx.clone());
    let _alive = session
        .liveliness()
        .declare_subscriber(keys.all_alive())
        .history(true)
        .callback(move |s| {
            if let Some(id) = k2.robot_id(s.key_expr().as_str()) {
                let _ = tx2.send(Event::Alive(id, s.kind() == SampleKind::Put));
            }
        })
        .await
        .map_err(|e| e.to_string())?;
    let tx4 = tx.clone();
    subs.push(
        coverage_zenoh::subscribe(&session, keys.edit(), &traffic, move |m| match m {
            Message::Edit(e) => {
                let _ = tx4.send(Event::Edit(e));
                true
            }
            _ => false,
        })
        .await?,
    );
    let tx5 = tx.clone();
    let _density_queries = session
        .declare_queryable(keys.density())
        .callback(move |q| {
            let _ = tx5.send(Event::DensityQuery(q));
        })
        .await
        .map_err(|e| e.to_string())?;
    let view_pub = session
        .declare_publisher(keys.view())
        .await
        .map_err(|e| e.to_string())?;
    let view = match &setup.args.view {
        Some(addr) => {
            let info = coverage_view::ViewInfo {
                name: setup.scenario.name.clone(),
                arena_x: setup.scenario.arena.x,
                arena_y: setup.scenario.arena.y,
                mode: "live".into(),
            };
            let link =
                crate::view::start(addr, &session, &keys, info, setup.scenario.density.clone())
                    .await?;
            {
                use std::io::Write;
                let mut out = std::io::stdout();
                let _ = writeln!(out, "view: {}", link.view.url());
                let _ = out.flush();
            }
            Some(link)
        }
        None => None,
    };
    let recorder = if setup.args.no_record {
        None
    } else {
        let path = setup
            .args
            .record
            .clone()
            .unwrap_or_else(|| setup.args.out.join("run.mcap"));
        Some(
            Recorder::create(&path, &setup.scenario.to_toml(), &setup.scenario.density)
                .map_err(|e| e.to_string())?,
        )
    };
    let tx3 = tx.clone();
    let _claims = session
        .declare_queryable(keys.claim())
        .callback(move |q| {
            let _ = tx3.send(Event::Claim(q));
        })
        .await
        .map_err(|e| e.to_string())?;
    let mut world = World {
        lockstep: setup.args.clock == Mode::Lockstep,
        scenario: setup.scenario,
        args: setup.args,
        keys,
        session,
        traffic,
        rx,
        members: BTreeMap::new(),
        hellos: BTreeMap::new(),
        alive: BTreeSet::new(),
        claimed: BTreeSet::new(),
        commands: BTreeMap::new(),
        published: BTreeMap::new(),
        arrivals: BTreeMap::new(),
        failures: Vec::new(),
        now: 0.0,
        last_j: 0.0,
        pending_edit: None,
        recorder,
        view_pub,
        effort_total: 0.0,
        view,
    };
    world.wait_for_start().await;
    let mut result = world.run_ticks().await;
    if let Some(rec) = world.recorder.take() {
        match rec.finish() {
            Ok(path) => eprintln!("sim-world: recorded the run to {}", path.display()),
            Err(e) => result = result.and(Err(format!("recording: {e}"))),
        }
    }
    // Tell every robot to stop, whatever happened.
    let steps = world.scenario.steps() as u64;
    for _ in 0..3 {
        let _ = world.clock(steps, Phase::Finished).await;
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    drop(subs);
    if world.view.is_some() && world.args.view_linger > 0.0 {
        tokio::time::sleep(Duration::from_secs_f64(world.args.view_linger)).await;
    }
    result
}
