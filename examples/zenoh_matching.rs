//! What Zenoh's key matching costs a receiver with many subscriptions, and
//! what declaring the sender's exact key saves (BENCHMARKS.md, "Zenoh's
//! key matching"). One process holds a router and two clients on loopback TCP:
//! the receiver subscribes to 25 grid cells (`…/nb/<c>/0/*`), as a robot
//! does, and the sender puts 200,000 samples on one robot's key.
//!
//! ```sh
//! cargo run --release --example zenoh_matching -- none     # string matching
//! cargo run --release --example zenoh_matching -- after    # key declared after 1000 samples
//! ```
//!
//! It prints the process's CPU time for the 200,000 samples (all three
//! sessions together).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coverage_zenoh::zenoh::qos::CongestionControl;
use coverage_zenoh::zenoh::{self, Wait};

const SAMPLES: u64 = 200_000;
const CELLS: usize = 25;
const KEY: &str = "matching/run/nb/7/0/3";

fn config(mode: &str, endpoint: &str) -> Result<zenoh::Config, String> {
    let mut c = zenoh::Config::default();
    let side = if mode == "router" {
        "listen"
    } else {
        "connect"
    };
    for (key, value) in [
        ("mode", format!("{mode:?}")),
        ("scouting/multicast/enabled", "false".to_owned()),
        (&format!("{side}/endpoints"), format!("[{endpoint:?}]")),
    ] {
        c.insert_json5(key, &value).map_err(|e| e.to_string())?;
    }
    Ok(c)
}

/// CPU seconds this process has used (user + system).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map(|(_, rest)| rest.split_whitespace().collect())
        .unwrap_or_default();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (ticks(11) + ticks(12)) / 100.0
}

async fn measure(declare: bool) -> Result<(), String> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| e.to_string())?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut sessions = Vec::new();
    for mode in ["router", "client", "client"] {
        let session = zenoh::open(config(mode, &endpoint)?)
            .await
            .map_err(|e| e.to_string())?;
        sessions.push(session);
    }
    let (sender, receiver) = (&sessions[1], &sessions[2]);
    let got = Arc::new(AtomicU64::new(0));
    let mut subscribers = Vec::new();
    for cell in 0..CELLS {
        let got = got.clone();
        let sub = receiver
            .declare_subscriber(format!("matching/run/nb/{cell}/0/*"))
            .callback(move |_| {
                got.fetch_add(1, Ordering::Relaxed);
            })
            .await
            .map_err(|e| e.to_string())?;
        subscribers.push(sub);
    }
    let put = || {
        sender
            .put(KEY, vec![1u8; 20])
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| e.to_string())
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    for _ in 0..1000 {
        put()?;
    }
    // As a robot does: the key is declared once the sender has been heard.
    let _declared = if declare {
        Some(
            receiver
                .declare_keyexpr(KEY)
                .await
                .map_err(|e| e.to_string())?,
        )
    } else {
        None
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    let base = got.load(Ordering::Relaxed);
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    for _ in 0..SAMPLES {
        put()?;
    }
    while got.load(Ordering::Relaxed) - base < SAMPLES && t0.elapsed() < Duration::from_secs(20) {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    println!(
        "declared: {declare}; {} of {SAMPLES} samples in {:.2} s; CPU {:.2} s",
        got.load(Ordering::Relaxed) - base,
        t0.elapsed().as_secs_f64(),
        cpu_seconds() - cpu0
    );
    Ok(())
}

fn main() {
    let declare = match std::env::args().nth(1).as_deref() {
        Some("none") => false,
        Some("after") => true,
        _ => {
            eprintln!("usage: zenoh_matching none|after");
            std::process::exit(2);
        }
    };
    let result = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(|e| e.to_string())
        .and_then(|rt| rt.block_on(measure(declare)));
    if let Err(e) = result {
        eprintln!("zenoh_matching: {e}");
        std::process::exit(1);
    }
}
