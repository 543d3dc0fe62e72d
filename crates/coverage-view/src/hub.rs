//! The view's shared state: the latest frame, the density, J and effort so
//! far, and what the page is sent.

use std::sync::{Arc, Mutex, MutexGuard};

use coverage_density::{Bump, Density, DensityFrame};
use coverage_wire::{EditMsg, ViewMsg, MAX_BUMPS};
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, watch};

/// Heat-map samples along the arena's longer side.
pub const HEAT_SAMPLES: usize = 96;
/// Most points of J(t) and effort(t) kept for the charts (older ones are
/// thinned to every other one when the history is full).
pub const HISTORY_POINTS: usize = 4000;
/// Bounds on the transition an operator may ask for (s).
pub const TRANSITION_RANGE: (f64, f64) = (0.1, coverage_wire::MAX_TRANSITION);

/// What the page is told about the run when it connects.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewInfo {
    /// The scenario's name.
    pub name: String,
    /// The arena `[x_min, x_max]`.
    pub arena_x: [f64; 2],
    /// The arena `[y_min, y_max]`.
    pub arena_y: [f64; 2],
    /// The obstacles' polygons `[[x, y], ...]` (empty without obstacles).
    pub obstacles: Vec<Vec<[f64; 2]>>,
    /// `"live"` or `"replay"` (a replay takes no edits).
    pub mode: String,
}

#[derive(Debug)]
struct State {
    density: Density,
    frame: Option<ViewMsg>,
    history: Vec<[f64; 3]>,
    stride: usize,
    seen: usize,
    /// The `frame` message of the latest frame, built once for every page.
    frame_text: Option<(u64, String)>,
    /// The `density` message of the current density, built once.
    density_text: Option<(u32, String)>,
}

/// Shared by the server's connections and the process that feeds it.
#[derive(Debug)]
pub struct Hub {
    info: ViewInfo,
    state: Mutex<State>,
    /// Held while a message is built outside the state's lock, so that
    /// pages asking at once build it once.
    building: Mutex<()>,
    changed: watch::Sender<u64>,
    edits: Option<mpsc::Sender<EditMsg>>,
}

/// One bump as the page sends it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PageEdit {
    based_on: u32,
    #[serde(default = "default_transition")]
    transition: f64,
    bumps: Vec<Bump>,
}

fn default_transition() -> f64 {
    1.0
}

/// What the page may send.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum FromPage {
    Edit(PageEdit),
}

impl Hub {
    /// A hub for a run; `edits` receives the operator's edits (none for a
    /// replay). It is bounded (see [`crate::EDIT_QUEUE`]): an edit that finds it
    /// full is refused with a reply that says so, never queued without end.
    pub fn new(
        info: ViewInfo,
        density: Density,
        edits: Option<mpsc::Sender<EditMsg>>,
    ) -> Arc<Self> {
        let (changed, _) = watch::channel(0);
        Arc::new(Self {
            info,
            state: Mutex::new(State {
                density,
                frame: None,
                history: Vec::new(),
                stride: 1,
                seen: 0,
                frame_text: None,
                density_text: None,
            }),
            building: Mutex::new(()),
            changed,
            edits,
        })
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic elsewhere cannot leave the state half-written (every
        // update is a plain assignment), so a poisoned lock is still usable.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A new frame from the world (or the recording).
    pub fn frame(&self, frame: ViewMsg) {
        let mut s = self.lock();
        if s.seen % s.stride == 0 {
            s.history.push([frame.time, frame.j, frame.effort]);
            if s.history.len() >= HISTORY_POINTS {
                let thinned: Vec<[f64; 3]> = s.history.iter().step_by(2).copied().collect();
                s.history = thinned;
                s.stride *= 2;
            }
        }
        s.seen += 1;
        s.frame = Some(frame);
        s.frame_text = None;
        drop(s);
        self.changed.send_modify(|n| *n += 1);
    }

    /// The density with every update known so far.
    pub fn density(&self, density: Density) {
        let mut s = self.lock();
        s.density = density;
        s.density_text = None;
        s.frame_text = None;
        drop(s);
        self.changed.send_modify(|n| *n += 1);
    }

    /// A receiver woken at every change.
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.changed.subscribe()
    }

    /// The latest frame.
    pub fn latest(&self) -> Option<ViewMsg> {
        self.lock().frame.clone()
    }

    /// The `hello` message: run info and the charts' history.
    /// The first message to a page; `editor`: it presented the operator
    /// token (and the view takes edits), so it may edit.
    pub fn hello_json(&self, editor: bool) -> String {
        let s = self.lock();
        serde_json::json!({
            "type": "hello",
            "info": self.info,
            "history": s.history,
            "editable": editor && self.edits.is_some(),
        })
        .to_string()
    }

    /// The time at which the density is shown: live, after every update
    /// known (an edit builds on the newest); in a replay, the frame's time.
    fn density_time(&self, s: &State) -> f64 {
        match (&s.frame, self.edits.is_some()) {
            (Some(f), false) => f.time,
            _ => f64::INFINITY,
        }
    }

    /// The version [`Hub::density_json`] would describe (cheap: no JSON).
    pub fn density_version(&self) -> u32 {
        let s = self.lock();
        s.density.version_at(self.density_time(&s))
    }

    /// The tick of the latest frame (cheap: no JSON, no heat map).
    pub fn latest_tick(&self) -> Option<u64> {
        self.lock().frame.as_ref().map(|f| f.tick)
    }

    /// The `density` message: the version and its target bumps (what an
    /// operator edits), and the updates still needed from the frame shown
    /// on (the last one over and those after it: the state, not the whole
    /// history). Live, that is the newest version (an edit builds on it
    /// even before it starts); in a replay, the version in force at the
    /// frame shown.
    pub fn density_json(&self) -> (u32, String) {
        let mut s = self.lock();
        let at = self.density_time(&s);
        let version = s.density.version_at(at);
        if let Some((v, text)) = &s.density_text {
            if *v == version {
                return (version, text.clone());
            }
        }
        let d = &s.density;
        let shown = s.frame.as_ref().map_or(0.0, |f| f.time);
        let text = serde_json::json!({
            "type": "density",
            "version": version,
            "base": d.base,
            "bumps": d.target_bumps(at),
            "updates": d.needed_from(shown),
        })
        .to_string();
        s.density_text = Some((version, text.clone()));
        (version, text)
    }

    /// The `frame` message for the latest frame, with the density sampled
    /// on the arena at the frame's time; `None` before the first frame.
    ///
    /// Built once per frame for every page: the heat map outside the
    /// state's lock, so the process feeding the hub never waits for it.
    pub fn frame_json(&self) -> Option<(u64, String)> {
        let _building = self.building.lock().unwrap_or_else(|e| e.into_inner());
        let (frame, density) = {
            let s = self.lock();
            let f = s.frame.as_ref()?;
            if let Some((tick, text)) = &s.frame_text {
                if *tick == f.tick {
                    return Some((*tick, text.clone()));
                }
            }
            (f.clone(), s.density.at(f.time))
        };
        let heat = heat_map(&density, &self.info);
        let f = &frame;
        let text = serde_json::json!({
            "type": "frame",
            "tick": f.tick,
            "time": f.time,
            "steps": f.steps,
            "density_version": f.density_version,
            "j": finite_or_null(f.j),
            "effort": finite_or_null(f.effort),
            "robots": f.robots,
            "cells": f.cells,
            "heat": heat,
        })
        .to_string();
        let mut s = self.lock();
        if s.frame.as_ref().is_some_and(|now| now.tick == f.tick) {
            s.frame_text = Some((f.tick, text.clone()));
        }
        Some((f.tick, text))
    }

    /// The page's state in brief (`GET /state.json`).
    pub fn state_json(&self) -> String {
        let s = self.lock();
        let f = s.frame.as_ref();
        serde_json::json!({
            "info": self.info,
            "tick": f.map(|f| f.tick),
            "time": f.map(|f| f.time),
            "robots": f.map_or(0, |f| f.robots.len()),
            "density_version": s.density.latest_version(),
            "robot_density_versions": f.map(|f| f.robots.iter().map(|r| r.density_version).collect::<Vec<_>>()),
        })
        .to_string()
    }

    /// The reply to a page that spent its edit budget (`burst` at once,
    /// then one every `interval`); the message is not read.
    pub fn too_soon(&self, burst: u32, interval: std::time::Duration) -> String {
        serde_json::json!({
            "type": "error",
            "message": format!(
                "too many edits: {burst} at once, then one every {} ms; this one was not sent",
                interval.as_millis()
            ),
        })
        .to_string()
    }

    /// Handles a text message from the page; returns the reply.
    pub fn from_page(&self, text: &str, editor: bool) -> String {
        let reply = |ok: bool, message: String| {
            serde_json::json!({"type": if ok { "ack" } else { "error" }, "message": message})
                .to_string()
        };
        let msg: FromPage = match serde_json::from_str(text) {
            Ok(m) => m,
            Err(e) => return reply(false, format!("unreadable message: {e}")),
        };
        let FromPage::Edit(edit) = msg;
        let Some(edits) = &self.edits else {
            return reply(false, "this view is a replay: it takes no edits".into());
        };
        if !editor {
            return reply(
                false,
                "read-only: open the view with the URL the run printed (with its token) to edit"
                    .into(),
            );
        }
        match check_edit(&edit, &self.info) {
            Err(e) => reply(false, e),
            Ok(()) => {
                let transition = edit
                    .transition
                    .clamp(TRANSITION_RANGE.0, TRANSITION_RANGE.1);
                let msg = EditMsg::new(edit.based_on, transition, &edit.bumps);
                match edits.try_send(msg) {
                    Ok(()) => reply(
                        true,
                        format!("edit of {} bumps sent to the world", edit.bumps.len()),
                    ),
                    Err(mpsc::error::TrySendError::Full(_)) => reply(
                        false,
                        format!(
                            "the world has not taken the last {} edits yet: this one was not sent",
                            edits.max_capacity()
                        ),
                    ),
                    Err(mpsc::error::TrySendError::Closed(_)) => {
                        reply(false, "the run is over: edit not sent".into())
                    }
                }
            }
        }
    }
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// An edit is a valid set of bumps with centres in the arena.
fn check_edit(edit: &PageEdit, info: &ViewInfo) -> Result<(), String> {
    if edit.bumps.len() > MAX_BUMPS {
        return Err(format!(
            "edit: {} bumps, at most {MAX_BUMPS}",
            edit.bumps.len()
        ));
    }
    if !edit.transition.is_finite() {
        return Err("edit.transition: expected a finite number of seconds".into());
    }
    let d = Density {
        base: 1.0,
        bumps: edit.bumps.clone(),
        updates: Vec::new(),
    };
    d.validate()
        .map_err(|e| format!("edit: {}", e.to_string().replace("density.bump", "bump")))?;
    for (i, b) in edit.bumps.iter().enumerate() {
        let [x, y] = b.center;
        let inside = (info.arena_x[0]..=info.arena_x[1]).contains(&x)
            && (info.arena_y[0]..=info.arena_y[1]).contains(&y);
        if !inside {
            return Err(format!(
                "edit: bump[{i}].center [{x}, {y}] is outside the arena"
            ));
        }
    }
    Ok(())
}

/// `phi` on a grid over the arena (the density at one time), scaled to
/// 0–255 by its maximum.
fn heat_map(frame: &DensityFrame, info: &ViewInfo) -> serde_json::Value {
    let (w, h) = (
        info.arena_x[1] - info.arena_x[0],
        info.arena_y[1] - info.arena_y[0],
    );
    let step = w.max(h) / HEAT_SAMPLES as f64;
    let nx = ((w / step).round() as usize).max(1);
    let ny = ((h / step).round() as usize).max(1);
    let mut values = Vec::with_capacity(nx * ny);
    for iy in 0..ny {
        for ix in 0..nx {
            let q = coverage_density::Vec2::new(
                info.arena_x[0] + (ix as f64 + 0.5) * w / nx as f64,
                info.arena_y[1] - (iy as f64 + 0.5) * h / ny as f64,
            );
            values.push(frame.phi(q));
        }
    }
    let max = values.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
    let bytes: Vec<u8> = values
        .iter()
        .map(|v| (255.0 * v / max).round().clamp(0.0, 255.0) as u8)
        .collect();
    serde_json::json!({"nx": nx, "ny": ny, "max": max, "values": bytes})
}
