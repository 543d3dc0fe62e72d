//! The Zenoh driver of the world's core: events in, outputs carried out,
//! observers fed.

use std::time::Duration;

use coverage_core::{Input, Time, WorldCore, WorldOutput};
use coverage_record::Recorder;
use coverage_wire::Topic;
use coverage_zenoh::zenoh::Session;
use coverage_zenoh::{failed, Link, ProcessError, Traffic, EVENT_QUEUE};
use tokio::sync::mpsc::channel;

use crate::observers::Observers;
use crate::setup::Setup;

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

/// The world's run on `session`: the loop (until the core is done, its last
/// clock repeated), then the run's files.
async fn drive(setup: Setup, session: Session) -> Result<(), ProcessError> {
    let keys = coverage_wire::Keys::new(&setup.args.prefix);
    let traffic = Traffic::default();
    let (tx, mut rx) = channel(EVENT_QUEUE);
    let mut link = Link::new(session.clone(), keys.clone(), traffic.clone(), tx.clone())
        .with_best_effort_link(coverage_zenoh::has_best_effort_link(&setup.config));
    let lockstep = matches!(setup.args.timing.clock, coverage_cli::Clock::Lockstep);
    link.set_lockstep(lockstep);
    // The view's frame is one of a tick: best effort in real time.
    let view_reliability = if lockstep {
        coverage_zenoh::zenoh::qos::Reliability::Reliable
    } else {
        coverage_zenoh::zenoh::qos::Reliability::BestEffort
    };
    let view_pub = session
        .declare_publisher(keys.key(&Topic::View))
        .reliability(view_reliability)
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
                tx,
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
    let recorder = if setup.args.record.no_record {
        None
    } else {
        let path = setup
            .args
            .record
            .record
            .clone()
            .unwrap_or_else(|| setup.args.out.join("run.mcap"));
        Some(
            Recorder::create(&path, &setup.scenario.to_toml(), &setup.scenario.density)
                .map_err(failed)?,
        )
    };
    let mut observers = Observers::new(&setup, recorder, view_pub, traffic.clone());
    let mut core = WorldCore::new(setup.world_config());
    let origin = tokio::time::Instant::now();
    let now = || Time::from_duration(origin.elapsed());
    let mut wake: Option<tokio::time::Instant> = None;
    let mut out = Vec::new();
    let mut finished = false;
    core.handle(now(), Input::Start, &mut out);
    while !core.is_done() || !out.is_empty() {
        // In the order the core made them: a tick's poses go out before
        // the record observes the tick.
        for o in out.drain(..) {
            observers.take(&o).await;
            match o {
                // Once the run is over (its files still to write), a put
                // that fails loses a repeat of the last clock, not the run.
                WorldOutput::Net(n) if finished => {
                    if let Err(e) = link.apply(n).await {
                        eprintln!("sim-world: {e}");
                    }
                }
                WorldOutput::Net(n) => link.apply(n).await?,
                WorldOutput::WakeAt(w) => {
                    wake = (w != Time::NEVER).then(|| origin + w.since_origin());
                }
                WorldOutput::Notice(n) => eprintln!("sim-world: {n}"),
                WorldOutput::Finished(_) => finished = true,
                _ => {}
            }
        }
        if core.is_done() {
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
                Some(ev) => core.handle(now(), ev, &mut out),
                None => break,
            },
            _ = sleep_until(wake), if wake.is_some() => {
                wake = None;
                core.handle(now(), Input::Wake, &mut out);
            }
        }
    }
    drop(link);
    let rejected = traffic.rejected() + core.rejected().values().sum::<u64>();
    let written = observers.finish(&setup, rejected);
    if view.is_some() && setup.args.view_access.view_linger > 0.0 {
        tokio::time::sleep(
            Duration::try_from_secs_f64(setup.args.view_access.view_linger)
                .unwrap_or(Duration::ZERO),
        )
        .await;
    }
    let run = if finished {
        Ok(())
    } else {
        Err(failed("the world's loop ended before the run did"))
    };
    run.and(written)
}

async fn sleep_until(at: Option<tokio::time::Instant>) {
    if let Some(at) = at {
        tokio::time::sleep_until(at).await;
    }
}
