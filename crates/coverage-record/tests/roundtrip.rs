//! What is recorded reads back unchanged; bad files are named.

use coverage_density::{Density, DensityUpdate};
use coverage_record::{read, RecordError, Recorder};
use coverage_wire::{CommandMsg, NetStats, ViewMsg, ViewRobot, WireCommand};

fn frame(tick: u64, x: f64) -> ViewMsg {
    ViewMsg::new(
        tick,
        tick as f64 * 0.033,
        10,
        u32::from(tick > 5),
        1.0 / (1.0 + tick as f64),
        0.01 * tick as f64,
        vec![
            ViewRobot::new(0, [x, 0.1, 0.2], [x + 0.05, 0.1], [0.3, 0.3], 0, 0),
            ViewRobot::new(4, [-x, 0.2, -1.0], [-x, 0.25], [-0.3, 0.3], 0, 5),
        ],
        vec![
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            vec![[0.0, 0.0], [-1.0, 0.0], [-1.0, 1.0]],
        ],
    )
}

#[test]
fn frames_density_and_commands_round_trip() {
    let dir = std::env::temp_dir().join(format!("coverage-record-{}", std::process::id()));
    let path = dir.join("nested/run.mcap");
    let mut density = Density::paper();
    let mut rec = Recorder::create(&path, "name = \"t\"\n", &density).unwrap();
    let frames: Vec<ViewMsg> = (0..10).map(|k| frame(k, 0.01 * k as f64)).collect();
    let mut moved = density.bumps.clone();
    moved[0].center = [0.5, 0.5];
    let update = DensityUpdate {
        version: 1,
        start: 0.2,
        duration: 0.5,
        bumps: moved,
    };
    for f in &frames {
        rec.frame(f).unwrap();
        let c = CommandMsg::new(
            0,
            f.tick,
            WireCommand::Unicycle { v: 0.1, omega: 0.2 },
            [0.1, 0.0],
            [0.1, 0.0],
            0.0,
            0.5,
            0,
            true,
            0.3,
            10,
            vec![4],
            NetStats::default(),
            0,
        );
        rec.command(f.time, &c).unwrap();
        if f.tick == 3 {
            rec.density_update(f.time, density.base, &update).unwrap();
        }
    }
    rec.finish().unwrap();
    density.push_update(update).unwrap();
    let back = read(&path).unwrap();
    assert_eq!(back.frames, frames);
    assert_eq!(back.density, density);
    assert_eq!(back.commands, 10);
    assert_eq!(back.scenario_toml.as_deref(), Some("name = \"t\"\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_that_is_not_a_recording_is_named() {
    let path = std::env::temp_dir().join(format!("not-mcap-{}.mcap", std::process::id()));
    std::fs::write(&path, b"hello").unwrap();
    let e = read(&path).unwrap_err();
    assert!(matches!(e, RecordError::Malformed { .. }), "{e}");
    assert!(e.to_string().contains(&path.display().to_string()));
    let missing = read(std::path::Path::new("/nonexistent/x.mcap")).unwrap_err();
    assert!(missing.to_string().starts_with("/nonexistent/x.mcap"));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_frame_at_an_absurd_time_is_refused_by_name() {
    let path = std::env::temp_dir().join(format!("absurd-{}.mcap", std::process::id()));
    let mut rec = Recorder::create(&path, "", &Density::paper()).unwrap();
    let mut f = frame(1, 0.0);
    f.time = 1e300;
    rec.frame(&f).unwrap();
    rec.finish().unwrap();
    let e = read(&path).unwrap_err();
    assert!(e.to_string().contains("/world/poses"), "{e}");
    assert!(e.to_string().contains("outside"), "{e}");
    let _ = std::fs::remove_file(&path);
}
