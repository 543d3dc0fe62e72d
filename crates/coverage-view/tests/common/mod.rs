//! What the view's tests share: the run the view is told about, and the
//! `HOST:PORT` a bound view serves.

#![allow(dead_code)] // each test binary uses its own part

use coverage_view::{View, ViewInfo};

/// The paper's arena, as a `"live"` or `"replay"` view.
pub fn info(mode: &str) -> ViewInfo {
    ViewInfo {
        name: "paper".into(),
        arena_x: [-1.6, 1.6],
        arena_y: [-1.0, 1.0],
        obstacles: Vec::new(),
        mode: mode.into(),
    }
}

/// The `HOST:PORT` of the view's URL.
pub fn host_port(view: &View) -> String {
    view.url()
        .trim_start_matches("http://")
        .split('/')
        .next()
        .unwrap_or_default()
        .to_owned()
}
