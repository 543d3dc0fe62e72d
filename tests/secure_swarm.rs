//! mTLS and access control hold: with the configuration `scripts/make-certs`
//! writes, a lockstep swarm whose router enforces the rules runs exactly as
//! the in-process simulation while an impostor (a valid certificate of
//! another robot) puts on robot 3's keys and on the world's, and an intruder
//! (a certificate from a foreign CA) tries everything. An observer with a
//! valid certificate sees the swarm's traffic and never one of their
//! messages; the intruder receives nothing at all. On its own keys the
//! impostor is a phantom member (it holds robot 6's token and says hello,
//! and never answers) and puts robot 6 off the arena, far and just past
//! its edge: the robots refuse those positions, the world drops the phantom, and robots
//! 0 to 5 move exactly as in-process.

mod common;

use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use coverage_wire::{
    encode, ClockMsg, CommandMsg, Keys, Message, NetStats, Phase, PoseMsg, PositionMsg, WireCommand,
};
use coverage_zenoh::zenoh;

/// The tick every forged message carries, so the observer can tell them.
const MARK: u64 = 4_000_000_000;
const ROBOTS: u32 = 6;

fn forged(id: u32) -> Vec<Message> {
    vec![
        Message::Command(CommandMsg::new(
            id,
            MARK,
            WireCommand::Unicycle { v: 1.0, omega: 1.0 },
            [1.0, 0.0],
            [1.0, 0.0],
            0.0,
            0.0,
            0,
            true,
            0.0,
            0,
            Vec::new(),
            NetStats::default(),
            0,
        )),
        Message::Clock(ClockMsg::new(MARK, 0.0, 0, Phase::Finished, true)),
        Message::Pose(PoseMsg::new(MARK, 0.0, [0.0, 0.0, 0.0], 0)),
        Message::Position(PositionMsg::new(id, MARK, [0.5, 0.5])),
    ]
}

fn marked(m: &Message) -> bool {
    match m {
        Message::Command(c) => c.tick == MARK,
        Message::Clock(c) => c.tick == MARK,
        Message::Pose(p) => p.tick == MARK,
        Message::Position(p) => p.tick == MARK,
        _ => false,
    }
}

/// How long a session may take to open, or a put to be taken.
const NET_WAIT: Duration = Duration::from_secs(60);

/// A session from one of the generated configs, on `endpoint`, waiting at
/// most `wait_ms` for the router (`None`: as the config says, forever, but
/// the test gives up after [`NET_WAIT`] with a message naming `name`).
async fn open(
    certs: &std::path::Path,
    name: &str,
    endpoint: &str,
    wait_ms: Option<u64>,
) -> zenoh::Result<zenoh::Session> {
    let mut config = zenoh::Config::from_file(certs.join(format!("{name}.json5")))?;
    config.insert_json5("connect/endpoints", &format!("[\"{endpoint}\"]"))?;
    if let Some(ms) = wait_ms {
        config.insert_json5("connect/timeout_ms", &ms.to_string())?;
    }
    match tokio::time::timeout(NET_WAIT, zenoh::open(config)).await {
        Ok(session) => session,
        Err(_) => panic!("{name}'s session did not open on {endpoint} within {NET_WAIT:?}"),
    }
}

/// What one attacked run observed.
struct Observed {
    /// Samples the observer received.
    seen: u64,
    /// Of those, forged.
    forged: u64,
    /// Samples the intruder received.
    intruder: u64,
}

#[test]
fn mtls_and_acl_deliver_nothing_from_an_impostor_or_an_intruder() {
    let (dir, out, scenario, seen) = attacked_run(true);
    assert!(
        seen.seen > 100,
        "the observer saw only {} samples: the secure swarm's traffic did not flow",
        seen.seen
    );
    assert_eq!(seen.forged, 0, "forged messages were delivered");
    assert_eq!(seen.intruder, 0, "the intruder received samples");
    // Robot 3 was driven by itself alone: the run equals the in-process one.
    let expected = compare_poses(&dir, &scenario, "min_energy");
    let a = std::fs::read_to_string(out.join("poses.csv")).unwrap();
    let b = std::fs::read_to_string(expected).unwrap();
    let phantom = format!(",{ROBOTS},");
    let genuine: Vec<&str> = a.lines().filter(|l| !l.contains(&phantom)).collect();
    assert!(
        genuine == b.lines().collect::<Vec<_>>(),
        "the attacked secure run differs from the in-process run"
    );
    assert!(
        a.lines().any(|l| l.contains(&phantom)),
        "the phantom never joined"
    );
    let m = json(&out.join("metrics.json"));
    assert_eq!(
        robots_final(&m, "min_energy"),
        ROBOTS as usize,
        "the phantom was not dropped"
    );
    let network = json(&out.join("network.json"));
    let refused: u64 = network["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r["rejections"]["implausible_position"]
                .as_u64()
                .unwrap_or(0)
        })
        .sum();
    assert!(
        refused > 0,
        "robot 6's wild positions were not refused: {network}"
    );
}

/// The control: the same attack on a router without access control gets
/// the impostor's messages delivered (so the test above can fail), while
/// mTLS alone still keeps the intruder out.
#[test]
fn without_access_control_the_impostor_gets_through() {
    let (_, _, _, seen) = attacked_run(false);
    assert!(
        seen.forged > 0,
        "the impostor's messages were not delivered"
    );
    assert_eq!(seen.intruder, 0, "the intruder received samples");
}

/// The swarm's `--transport`: the attacked run with access control goes
/// over QUIC with datagrams beside its streams (`--transport udp`), the
/// control over plain QUIC; the observer and the attackers connect plainly
/// to both.
fn transport(acl: bool) -> [&'static str; 2] {
    ["--transport", if acl { "udp" } else { "tcp" }]
}

/// Runs the attacked swarm; with `acl` false the router's access control
/// is removed and the run stops at the first forged delivery.
fn attacked_run(
    acl: bool,
) -> (
    std::path::PathBuf,
    std::path::PathBuf,
    std::path::PathBuf,
    Observed,
) {
    let dir = tmp(if acl { "secure" } else { "secure-control" });
    let certs = dir.join("certs");
    let made = Command::new(root().join("scripts/make-certs"))
        .arg(&certs)
        .arg(ROBOTS.to_string())
        .env("POOL", "1") // robot 6's certificate: the impostor's
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "make-certs failed: {}",
        String::from_utf8_lossy(&made.stderr)
    );
    if !acl {
        let r = std::fs::read_to_string(certs.join("router.json5")).unwrap();
        let i = r.find("  access_control").unwrap();
        std::fs::write(certs.join("router.json5"), format!("{}}}\n", &r[..i])).unwrap();
    }
    let scenario = paper(&dir, 4.0, "min_energy");
    let port = free_port();
    let listen = format!("quic/127.0.0.1:{port}");
    let endpoint = format!("quic/localhost:{port}");
    let prefix = format!("coverage/secure-{}-{port}", std::process::id());
    let keys = Keys::new(&prefix);
    let out = dir.join("out");
    let mut procs = Procs::default();
    let router = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .arg("router")
        .arg("--config")
        .arg(certs.join("router.json5"))
        .args(["--listen", &listen])
        .args(transport(acl))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("router.log")).unwrap())
        .spawn()
        .unwrap();
    procs.0.push(router);
    // The swarm starts once the observer and the attackers are in place.
    let start_swarm = |procs: &mut Procs| {
        let world = Command::new(common::bin("sim-world"))
            .arg("--scenario")
            .arg(&scenario)
            .arg("--out")
            .arg(&out)
            .arg("--config")
            .arg(certs.join("world.json5"))
            .args(["--connect", &endpoint, "--prefix", &prefix, "--poses"])
            .args(transport(acl))
            // At the scenario's pace: the phantom's 3 s member timeout
            // passes within the run.
            .args(["--pace", "1"])
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(dir.join("world.log")).unwrap())
            .spawn()
            .unwrap();
        procs.0.push(world);
        for id in 0..ROBOTS {
            let robot = Command::new(common::bin("robot-node"))
                .args(["--id", &id.to_string()])
                .arg("--scenario")
                .arg(&scenario)
                .arg("--config")
                .arg(certs.join(format!("robot-{id}.json5")))
                .args(["--connect", &endpoint, "--prefix", &prefix])
                .args(transport(acl))
                .stdout(Stdio::null())
                .stderr(std::fs::File::create(dir.join(format!("robot-{id}.log"))).unwrap())
                .spawn()
                .unwrap();
            procs.0.push(robot);
        }
    };
    let rt = runtime();
    let seen = rt.block_on(async {
        let observer = open(&certs, "observer", &endpoint, None).await.unwrap();
        let impostor = open(&certs, &format!("robot-{ROBOTS}"), &endpoint, None)
            .await
            .unwrap();
        // The intruder's handshake is refused, so its session cannot open;
        // should it ever open, it attacks and listens like the impostor.
        let intruder = open(&certs, "intruder", &endpoint, Some(2000)).await.ok();
        let seen = Arc::new(AtomicU64::new(0));
        let forged_seen = Arc::new(AtomicU64::new(0));
        let intruder_seen = Arc::new(AtomicU64::new(0));
        let (s, f) = (seen.clone(), forged_seen.clone());
        let _watch = observer
            .declare_subscriber(format!("{prefix}/**"))
            .callback(move |sample| {
                s.fetch_add(1, Ordering::Relaxed);
                if let Ok(m) = coverage_wire::decode(&sample.payload().to_bytes()) {
                    if marked(&m) {
                        f.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })
            .await
            .unwrap();
        let i = intruder_seen.clone();
        let _spy = match &intruder {
            Some(s) => Some(
                s.declare_subscriber(format!("{prefix}/**"))
                    .callback(move |_| {
                        i.fetch_add(1, Ordering::Relaxed);
                    })
                    .await
                    .unwrap(),
            ),
            None => None,
        };
        start_swarm(&mut procs);
        // Robot 3's keys and the world's, from both attackers, until the
        // world is done.
        let mut targets = vec![keys.command(3), keys.hello(3), keys.clock(), keys.pose(3)];
        for x in 0..4 {
            for y in 0..4 {
                targets.push(keys.neighbourhood(coverage_wire::CellKey { x, y }, 3));
            }
        }
        // The impostor's own keys: robot 6, from the world's tick 3 on.
        let clock = impostor.declare_subscriber(keys.clock()).await.unwrap();
        let mut tick = 0;
        let mut phantom = None;
        let end = Instant::now() + Duration::from_secs(120);
        loop {
            while let Ok(Some(sample)) = clock.try_recv() {
                if let Ok(Message::Clock(c)) = coverage_wire::decode(&sample.payload().to_bytes()) {
                    if c.tick < MARK {
                        tick = tick.max(c.tick);
                    }
                }
            }
            if acl && phantom.is_none() && tick >= 3 {
                let token = impostor.liveliness().declare_token(keys.alive(ROBOTS));
                let token = token.await.unwrap();
                let hello = Message::Hello(coverage_wire::HelloMsg::new(ROBOTS, None));
                impostor
                    .put(keys.hello(ROBOTS), encode(&hello))
                    .await
                    .unwrap();
                phantom = Some(token);
            }
            if phantom.is_some() {
                for x in 0..4 {
                    for y in 0..4 {
                        let key = keys.neighbourhood(coverage_wire::CellKey { x, y }, ROBOTS);
                        for point in [[1e300, -1e300], [1.7, 0.0], [0.0, -1.1]] {
                            let m = Message::Position(PositionMsg::new(ROBOTS, tick, point));
                            impostor.put(key.clone(), encode(&m)).await.ok();
                        }
                    }
                }
            }
            for attacker in std::iter::once(&impostor).chain(intruder.as_ref()) {
                for key in &targets {
                    for m in forged(3) {
                        let put = attacker.put(key.clone(), encode(&m));
                        tokio::time::timeout(NET_WAIT, put)
                            .await
                            .expect("an attacker's put was not taken within NET_WAIT")
                            .ok();
                    }
                }
            }
            if procs.0[1].try_wait().unwrap().is_some()
                || (!acl && forged_seen.load(Ordering::Relaxed) > 0)
            {
                break;
            }
            assert!(
                Instant::now() < end,
                "the secure run did not finish in time"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
        (
            seen.load(Ordering::Relaxed),
            forged_seen.load(Ordering::Relaxed),
            intruder_seen.load(Ordering::Relaxed),
        )
    });
    if acl {
        let status = procs.0[1].wait().unwrap();
        assert!(
            status.success(),
            "sim-world failed: {status}; logs in {}",
            dir.display()
        );
    }
    let (seen, forged, intruder) = seen;
    (
        dir,
        out,
        scenario,
        Observed {
            seen,
            forged,
            intruder,
        },
    )
}
