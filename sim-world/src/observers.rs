//! Whoever watches the world core's outputs: the run's log (the files at
//! the end), the recording, the live view, and the launcher's progress.

use std::io::Write;

use coverage_cli::Clock;
use coverage_core::WorldOutput;
use coverage_record::Recorder;
use coverage_report::{write_run, PosesFile, RunFiles};
use coverage_runlog::{view_frame, LogOptions, RunLog};
use coverage_wire::{Message, MAX_PAYLOAD};
use coverage_zenoh::zenoh::pubsub::Publisher;
use coverage_zenoh::{failed, ProcessError, Traffic};

use crate::setup::Setup;

/// The world's observers.
pub(crate) struct Observers {
    log: RunLog,
    recorder: Option<Recorder>,
    /// Why the recording stopped, if it did.
    record_error: Option<String>,
    view_pub: Publisher<'static>,
    traffic: Traffic,
    progress: bool,
    /// The density's base level (edits move its bumps only).
    base: f64,
}

impl Observers {
    pub fn new(
        setup: &Setup,
        recorder: Option<Recorder>,
        view_pub: Publisher<'static>,
        traffic: Traffic,
    ) -> Self {
        let options = LogOptions {
            record_trajectory: setup.args.poses,
            ..LogOptions::default()
        }
        .with_snapshots(&setup.scenario);
        let lockstep = setup.args.timing.clock == Clock::Lockstep;
        Self {
            log: RunLog::new(&setup.scenario, &options, lockstep),
            recorder,
            record_error: None,
            view_pub,
            traffic,
            progress: setup.args.progress,
            base: setup.scenario.density.base,
        }
    }

    /// One output of the world core, in the order the core made them.
    pub async fn take(&mut self, out: &WorldOutput) {
        self.log.record(out);
        match out {
            WorldOutput::Began(state) => {
                let listened = self
                    .view_pub
                    .matching_status()
                    .await
                    .map(|m| m.matching())
                    .unwrap_or(false);
                let seen = self.log.seen();
                if let (true, Some((seen, observer))) = (listened || self.recorder.is_some(), seen)
                {
                    let mut frame = view_frame(state, seen, observer);
                    self.record(|r| r.frame(&frame));
                    if listened {
                        let mut bytes = self.traffic.encode(&Message::View(frame.clone()));
                        if bytes.len() > MAX_PAYLOAD {
                            // Too many cells for one payload: the poses still go.
                            frame.cells.clear();
                            bytes = self.traffic.encode(&Message::View(frame));
                        }
                        if let Err(e) = self.view_pub.put(bytes).await {
                            eprintln!("sim-world: view: {e}");
                        }
                    }
                }
                if self.progress {
                    // A launcher that went away must not stop the run.
                    let mut stdout = std::io::stdout();
                    let _ = writeln!(stdout, "progress {} {}", state.k, state.steps);
                    let _ = stdout.flush();
                }
            }
            WorldOutput::Stepped(step) => {
                for a in step.applied.iter().filter(|a| a.on_time) {
                    if let Some(c) = &a.command {
                        self.record(|r| r.command(step.t, c));
                    }
                }
            }
            WorldOutput::Scheduled { t, update } => {
                let base = self.base;
                self.record(|r| r.density_update(*t, base, update));
            }
            _ => {}
        }
    }

    /// Writes to the recording; a failure stops the recording (the run goes
    /// on, and the process reports it at the end).
    fn record(
        &mut self,
        f: impl FnOnce(&mut Recorder) -> Result<(), coverage_record::RecordError>,
    ) {
        if let Some(rec) = &mut self.recorder {
            if let Err(e) = f(rec) {
                eprintln!("sim-world: recording: {e}; recording stops");
                self.record_error = Some(e.to_string());
                self.recorder = None;
            }
        }
    }

    /// Writes every file of the run and closes the recording.
    ///
    /// # Errors
    /// A file that could not be written, or a recording that failed.
    pub fn finish(mut self, setup: &Setup, world_rejected: u64) -> Result<(), ProcessError> {
        let mode = setup.args.timing.clock.name();
        let mut files = RunFiles {
            plots: setup.args.plots,
            poses: setup.args.poses.then_some(PosesFile::Single),
            network: Some(world_rejected),
            ..RunFiles::default()
        };
        files.top.insert(
            "source".into(),
            serde_json::json!(format!("sim-world ({mode})")),
        );
        let law = setup.scenario.law.kind.name();
        let written = write_run(
            &setup.args.out,
            &setup.scenario,
            &[(law, &self.log)],
            &files,
        )
        .map(|_| ())
        .map_err(failed);
        if let Some(rec) = self.recorder.take() {
            match rec.finish() {
                Ok(path) => eprintln!("sim-world: recorded the run to {}", path.display()),
                Err(e) => self.record_error = Some(e.to_string()),
            }
        }
        written?;
        if let Some(e) = self.log.error() {
            return Err(failed(format!("observing the run: {e}")));
        }
        match self.record_error {
            Some(e) => Err(failed(format!("recording: {e}"))),
            None => Ok(()),
        }
    }
}
