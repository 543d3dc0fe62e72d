//! The Zenoh driver of the world's core: events in, outputs carried out,
//! observers fed.

use std::time::Duration;

use coverage_core::{Input, Time, WorldCore, WorldOutput};
use coverage_record::Recorder;
use coverage_wire::{ClockMsg, Message, Phase, Topic};
use coverage_zenoh::zenoh::Session;
use coverage_zenoh::{failed, Link, ProcessError, Traffic, EVENT_QUEUE};
use tokio::sync::mpsc::channel;

use crate::observers::Observers;
use crate::setup::Setup;

/// How many times the run's last clock (`Finished`) is sent, and how far
/// apart: a put is best effort, and robots that miss it would wait for a
/// world that is gone.
const FINISHED_REPEATS: usize = 3;
const FINISHED_GAP: Duration = Duration::from_millis(20);

pub(crate) async fn run(setup: Setup) -> Result<(), ProcessError> {
    let session = coverage_zenoh::zenoh::open(setup.config.clone())
        .await
        .map_err(|e| failed(format!("cannot open a Zenoh session: {e}")))?;
    let run = drive(setup, session.clone()).await;
    // The last handle: close it here, in bounded time, not in its drop
    // (whatever way the run ended: its link, view and publishers are gone).
    if let Err(e) = coverage_zenoh::close_session(session, coverage_zenoh::CLOSE_WAIT).await {
        eprintln!("sim-world: {e}");
    }
    run
}

/// The world's run on `session`: the loop, then the run's files and the
/// last clock.
async fn drive(setup: Setup, session: Session) -> Result<(), ProcessError> {
    let keys = coverage_wire::Keys::new(&setup.args.prefix);
    let traffic = Traffic::default();
    let (tx, mut rx) = channel(EVENT_QUEUE);
    let mut link = Link::new(session.clone(), keys.clone(), traffic.clone(), tx);
    let view_pub = session
        .declare_publisher(keys.key(&Topic::View))
        .await
        .map_err(failed)?;
    let view = match &setup.args.view {
        Some(addr) => {
            let info = coverage_view::ViewInfo {
                name: setup.scenario.name.clone(),
                arena_x: setup.scenario.arena.x,
                arena_y: setup.scenario.arena.y,
                obstacles: setup.scenario.obstacle_polygons(),
                mode: "live".into(),
            };
            let link = crate::view::start(
                addr,
                &session,
                &keys,
                info,
                setup.scenario.density.clone(),
                setup.access.clone(),
            )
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
                .map_err(failed)?,
        )
    };
    let mut observers = Observers::new(&setup, recorder, view_pub, traffic.clone());
    let mut core = WorldCore::new(setup.world_config()).observe_after_poses(true);
    let origin = tokio::time::Instant::now();
    let now = || Time::from_duration(origin.elapsed());
    let mut wake: Option<tokio::time::Instant> = None;
    let mut out = Vec::new();
    let mut finished = None;
    core.handle(now(), Input::Start, &mut out);
    let mut last_clock = None;
    while finished.is_none() {
        let t = now();
        for o in out.drain(..) {
            observers.take(t, &o, &core).await;
            match o {
                WorldOutput::Net(n) => {
                    if let coverage_core::Net::Put(Topic::Clock, m) = &n {
                        last_clock = Some(m.clone());
                    }
                    link.apply(n).await?;
                }
                WorldOutput::WakeAt(w) => {
                    wake = (w != Time::NEVER).then(|| origin + w.since_origin());
                }
                WorldOutput::Notice(n) => eprintln!("sim-world: {n}"),
                WorldOutput::Finished(r) => finished = Some(r.map(|_| ())),
                _ => {}
            }
        }
        if finished.is_some() {
            break;
        }
        // A wake-up that is due now is taken now: through tokio's timer it
        // would cost up to a millisecond (its resolution) per tick.
        if wake.is_some_and(|w| w <= tokio::time::Instant::now()) {
            wake = None;
            core.handle(now(), Input::Wake, &mut out);
            continue;
        }
        tokio::select! {
            ev = rx.recv() => match ev {
                Some(ev) => core.handle(now(), ev.as_input(), &mut out),
                None => break,
            },
            _ = sleep_until(wake), if wake.is_some() => {
                wake = None;
                core.handle(now(), Input::Wake, &mut out);
            }
        }
    }
    let rejected = traffic.rejected() + core.rejected().values().sum::<u64>();
    let written = observers.finish(&setup, rejected);
    // Tell every robot to stop, whatever happened.
    let said = last_clock
        .as_ref()
        .is_some_and(|m| matches!(m, Message::Clock(c) if c.phase == Phase::Finished));
    let steps = setup.scenario.steps() as u64;
    let finished_clock = Message::Clock(ClockMsg::new(
        steps,
        steps as f64 * setup.scenario.time.dt,
        core.density().latest_version(),
        Phase::Finished,
        core.is_lockstep(),
    ));
    for _ in usize::from(said)..FINISHED_REPEATS {
        let _ = link
            .apply(coverage_core::Net::Put(
                Topic::Clock,
                finished_clock.clone(),
            ))
            .await;
        tokio::time::sleep(FINISHED_GAP).await;
    }
    drop(link);
    if view.is_some() && setup.args.view_linger > 0.0 {
        tokio::time::sleep(
            Duration::try_from_secs_f64(setup.args.view_linger).unwrap_or(Duration::ZERO),
        )
        .await;
    }
    let run = match finished {
        Some(Ok(())) => Ok(()),
        Some(Err(e)) => Err(failed(e)),
        None => Err(failed("the world's loop ended before the run did")),
    };
    run.and(written)
}

async fn sleep_until(at: Option<tokio::time::Instant>) {
    if let Some(at) = at {
        tokio::time::sleep_until(at).await;
    }
}
