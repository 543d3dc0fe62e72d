//! The Zenoh driver of one robot's core: events in, outputs carried out.

use coverage_core::{Input, RobotConfig, RobotNode, RobotOutput, Time};
use coverage_wire::Topic;
use coverage_zenoh::zenoh::Config;
use coverage_zenoh::{failed, Link, ProcessError, Traffic, EVENT_QUEUE};
use tokio::sync::mpsc::channel;

use crate::setup::Setup;

/// Runs the robot until the world says the run is over (or it cannot go on).
///
/// # Errors
/// A taken id ([`ProcessError::BadInput`]); no world to grant an id, or a
/// Zenoh failure ([`ProcessError::Failed`]).
pub(crate) async fn run(setup: Setup) -> Result<(), ProcessError> {
    let open = |config: Config| async move {
        coverage_zenoh::zenoh::open(config)
            .await
            .map_err(|e| failed(format!("cannot open a Zenoh session: {e}")))
    };
    // Both at once: a client's open waits for its router.
    let (session, presence) = match setup.presence.clone() {
        Some(p) => {
            let (s, p) = tokio::try_join!(open(setup.config.clone()), open(p))?;
            (s, Some(p))
        }
        None => (open(setup.config.clone()).await?, None),
    };
    let (tx, rx) = channel(EVENT_QUEUE);
    let link = Link::new(session.clone(), setup.keys.clone(), Traffic::default(), tx)
        .with_best_effort_link(coverage_zenoh::has_best_effort_link(&setup.config))
        .with_presence(presence.clone());
    let who = setup.id.map_or("auto".to_owned(), |id| id.to_string());
    let run = drive(setup, link.declare_senders(), rx).await;
    // The last handles: close them here, in bounded time, not in a drop.
    let wait = coverage_zenoh::CLOSE_WAIT;
    let closes = presence.map(|p| coverage_zenoh::close_session(p, wait));
    let (main, presence) = tokio::join!(coverage_zenoh::close_session(session, wait), async {
        match closes {
            Some(c) => c.await,
            None => Ok(()),
        }
    });
    for e in [main, presence].into_iter().filter_map(Result::err) {
        eprintln!("robot-node {who}: {e}");
    }
    run
}

/// The robot's loop, until its core finishes or the events end.
async fn drive(
    setup: Setup,
    mut link: Link,
    mut rx: tokio::sync::mpsc::Receiver<Input>,
) -> Result<(), ProcessError> {
    let mut core = RobotNode::new(RobotConfig {
        pose: setup.pose,
        realtime_wait: setup.realtime_wait,
        position_every: setup.position_every,
        external_law: setup.law,
        ..RobotConfig::new(setup.id, setup.scenario)
    });
    let origin = tokio::time::Instant::now();
    let now = || Time::from_duration(origin.elapsed());
    let mut wake: Option<tokio::time::Instant> = None;
    let mut out = Vec::new();
    core.handle(now(), Input::Start, &mut out);
    loop {
        for o in out.drain(..) {
            match o {
                RobotOutput::Net(n) => link.apply(n).await?,
                RobotOutput::WakeAt(t) => {
                    wake = (t != Time::NEVER).then(|| origin + t.since_origin());
                }
                RobotOutput::Notice(n) => {
                    let who = core.id().map_or("auto".to_owned(), |id| id.to_string());
                    eprintln!("robot-node {who}: {n}");
                }
                RobotOutput::Finished(r) => {
                    return r.map_err(|e| {
                        if e.is_bad_input() {
                            ProcessError::BadInput(e.to_string())
                        } else {
                            ProcessError::Failed(e.to_string())
                        }
                    })
                }
                _ => {}
            }
        }
        // Due now: taken now, not a timer's millisecond later.
        if wake.is_some_and(|w| w <= tokio::time::Instant::now()) {
            wake = None;
            core.handle(now(), Input::Wake, &mut out);
            continue;
        }
        let ev = tokio::select! {
            ev = rx.recv() => ev,
            _ = sleep_until(wake), if wake.is_some() => {
                wake = None;
                core.handle(now(), Input::Wake, &mut out);
                continue;
            }
        };
        let Some(ev) = ev else { return Ok(()) };
        let pose = matches!(
            ev,
            Input::Message {
                topic: Topic::Pose(_),
                ..
            }
        );
        core.handle(now(), ev, &mut out);
        // Once per tick, by the tick the core took (never a forged one).
        if let (true, Some(tick)) = (pose, core.tick()) {
            link.set_lockstep(core.pacing() == "lockstep");
            link.tend_senders(tick, core.members()).await;
        }
    }
}

async fn sleep_until(at: Option<tokio::time::Instant>) {
    if let Some(at) = at {
        tokio::time::sleep_until(at).await;
    }
}
