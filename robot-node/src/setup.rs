//! What a robot checks before it touches the network, and the one check
//! it makes on the network before it announces itself.

use std::time::{Duration, Instant};

use coverage_scenario::Scenario;
use coverage_wire::{Keys, Message, NeighbourGrid};
use coverage_zenoh::zenoh::Session;
use coverage_zenoh::Traffic;

use crate::{RobotArgs, RobotId};

/// How long a starting robot waits for a router before checking its id.
const ROUTER_WAIT: Duration = Duration::from_secs(3);
/// How long the liveliness look-up of its id may take.
const LOOKUP_TIMEOUT: Duration = Duration::from_millis(500);

/// Everything checked before the network is touched.
#[derive(Debug)]
pub(crate) struct Setup {
    /// The id from `--id`, or `None` to claim one from the world.
    pub(crate) id: Option<u32>,
    pub(crate) scenario: Scenario,
    pub(crate) keys: Keys,
    pub(crate) grid: NeighbourGrid,
    pub(crate) config: coverage_zenoh::zenoh::Config,
    /// `--pose`, if given.
    pose: Option<[f64; 3]>,
    pub(crate) realtime_wait: f64,
}

impl Setup {
    pub(crate) fn new(args: &RobotArgs) -> Result<Self, String> {
        let text = std::fs::read_to_string(&args.scenario)
            .map_err(|e| format!("{}: cannot read the scenario: {e}", args.scenario.display()))?;
        let scenario =
            Scenario::from_toml_with(&text, &args.scenario.display().to_string(), &args.set)
                .map_err(|e| e.to_string())?;
        scenario
            .check_distributable(&args.scenario.display().to_string())
            .map_err(|e| e.to_string())?;
        let pose = match &args.pose {
            Some(s) => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|p| p.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("--pose {s}: expected three numbers x,y,θ"))?;
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(format!("--pose {s}: expected three finite numbers x,y,θ"));
                }
                Some([v[0], v[1], v[2]])
            }
            None => None,
        };
        check_realtime_wait(args.realtime_wait)?;
        let config = args.zenoh.to_config("client")?;
        let grid =
            NeighbourGrid::for_arena(scenario.arena.x, scenario.arena.y, scenario.robot_count());
        Ok(Self {
            id: match args.id {
                RobotId::Fixed(id) => Some(id),
                RobotId::Auto => None,
            },
            keys: Keys::new(&args.prefix),
            grid,
            scenario,
            config,
            pose,
            realtime_wait: args.realtime_wait,
        })
    }
}

impl Setup {
    /// Where robot `id` starts: `--pose`, else its scenario pose, else the
    /// world places it.
    pub(crate) fn initial_pose(&self, id: u32) -> Option<[f64; 3]> {
        self.pose
            .or_else(|| self.scenario.robots.initial.get(id as usize).copied())
    }
}

/// How long a robot started with `--id auto` keeps asking for an id.
const CLAIM_TIMEOUT: Duration = Duration::from_secs(120);
/// How long one claim waits for the world's answer.
const CLAIM_QUERY_TIMEOUT: Duration = Duration::from_secs(1);
/// Pause between claims while no world answers.
const CLAIM_RETRY: Duration = Duration::from_millis(250);

/// Asks the world for an id (`--id auto`), until one is granted. The world
/// grants each id once, so replicas of one container can never share one.
pub(crate) async fn claim_id(
    session: &Session,
    keys: &Keys,
    traffic: &Traffic,
) -> Result<u32, String> {
    let deadline = Instant::now() + CLAIM_TIMEOUT;
    loop {
        if let Ok(replies) = session.get(keys.claim()).timeout(CLAIM_QUERY_TIMEOUT).await {
            while let Ok(reply) = replies.recv_async().await {
                if let Ok(sample) = reply.result() {
                    match traffic.decode_sample(sample) {
                        Some(Message::Claim(c)) => return Ok(c.id),
                        Some(_) => traffic.reject(),
                        None => {}
                    }
                }
            }
        }
        if Instant::now() >= deadline {
            return Err(format!(
                "--id auto: no world answered on {} for {} s; is sim-world running with the same --prefix and reachable?",
                keys.claim(),
                CLAIM_TIMEOUT.as_secs()
            ));
        }
        tokio::time::sleep(CLAIM_RETRY).await;
    }
}

/// The message a robot gives when its id is taken.
pub(crate) const DUPLICATE_ID: &str = "is already taken by another running robot-node";

/// Refuses to start if another process holds this id's liveliness token.
/// Waits (briefly) for a router first: a check made before the session has
/// reached one would see nobody.
pub(crate) async fn refuse_duplicate(
    session: &Session,
    keys: &Keys,
    id: u32,
) -> Result<(), String> {
    let deadline = Instant::now() + ROUTER_WAIT;
    while session.info().routers_zid().await.next().is_none() && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let replies = session
        .liveliness()
        .get(keys.alive(id))
        .timeout(LOOKUP_TIMEOUT)
        .await
        .map_err(|e| e.to_string())?;
    while let Ok(reply) = replies.recv_async().await {
        if reply.result().is_ok() {
            return Err(format!(
                "id {id} {DUPLICATE_ID}; refusing to start (choose another --id)"
            ));
        }
    }
    Ok(())
}

/// `--realtime-wait` must be a fraction of dt strictly between 0 and 1.
/// `swarm run` checks it with this too, before it starts any process.
pub fn check_realtime_wait(w: f64) -> Result<(), String> {
    if w.is_finite() && w > 0.0 && w < 1.0 {
        Ok(())
    } else {
        Err(format!(
            "--realtime-wait {w}: must be a fraction of dt between 0 and 1 (exclusive)"
        ))
    }
}
