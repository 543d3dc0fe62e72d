//! Every key expression of the protocol, and the spatial grid behind the
//! neighbourhood keys.
//!
//! ```text
//! <prefix>/world/clock              world → all          ClockMsg
//! <prefix>/robot/<id>/pose          world → robot id     PoseMsg
//! <prefix>/robot/<id>/cmd           robot id → world     CommandMsg
//! <prefix>/robot/<id>/ack           robot id → world     AckMsg
//! <prefix>/robot/<id>/hello         robot id → world     HelloMsg
//! <prefix>/alive/<id>               robot id liveliness token
//! <prefix>/nb/<cx>/<cy>/<id>        robot id → robots watching grid cell (cx, cy):
//!                                   PositionMsg and WMsg; also robot id's
//!                                   queryable for its latest position
//! ```

/// The key expressions of one run, under `prefix` (e.g. `coverage/<run>`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
}

impl Keys {
    /// Keys under `prefix` (trailing slashes are removed; an empty prefix
    /// becomes `coverage`).
    pub fn new(prefix: &str) -> Self {
        let p = prefix.trim_matches('/');
        Self {
            prefix: if p.is_empty() {
                "coverage".into()
            } else {
                p.to_owned()
            },
        }
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The world's clock.
    pub fn clock(&self) -> String {
        format!("{}/world/clock", self.prefix)
    }

    /// Robot `id`'s own pose.
    pub fn pose(&self, id: u32) -> String {
        format!("{}/robot/{id}/pose", self.prefix)
    }

    /// Robot `id`'s commands.
    pub fn command(&self, id: u32) -> String {
        format!("{}/robot/{id}/cmd", self.prefix)
    }

    /// Every robot's commands (the world's subscription).
    pub fn all_commands(&self) -> String {
        format!("{}/robot/*/cmd", self.prefix)
    }

    /// Robot `id`'s acknowledgements.
    pub fn ack(&self, id: u32) -> String {
        format!("{}/robot/{id}/ack", self.prefix)
    }

    /// Every robot's acknowledgements.
    pub fn all_acks(&self) -> String {
        format!("{}/robot/*/ack", self.prefix)
    }

    /// Robot `id`'s hello.
    pub fn hello(&self, id: u32) -> String {
        format!("{}/robot/{id}/hello", self.prefix)
    }

    /// Every robot's hello.
    pub fn all_hellos(&self) -> String {
        format!("{}/robot/*/hello", self.prefix)
    }

    /// Robot `id`'s liveliness token.
    pub fn alive(&self, id: u32) -> String {
        format!("{}/alive/{id}", self.prefix)
    }

    /// Every robot's liveliness token.
    pub fn all_alive(&self) -> String {
        format!("{}/alive/*", self.prefix)
    }

    /// Where robot `id` in grid cell `cell` publishes (and answers queries).
    pub fn neighbourhood(&self, cell: CellKey, id: u32) -> String {
        format!("{}/nb/{}/{}/{id}", self.prefix, cell.x, cell.y)
    }

    /// Everything published in grid cell `cell`.
    pub fn neighbourhood_cell(&self, cell: CellKey) -> String {
        format!("{}/nb/{}/{}/*", self.prefix, cell.x, cell.y)
    }

    /// Robot id from a key `<prefix>/robot/<id>/...` or `<prefix>/alive/<id>`.
    pub fn robot_id(&self, key: &str) -> Option<u32> {
        let rest = key.strip_prefix(&self.prefix)?.strip_prefix('/')?;
        let mut parts = rest.split('/');
        match parts.next()? {
            "robot" | "alive" => parts.next()?.parse().ok(),
            _ => None,
        }
    }
}

/// A grid cell's integer coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellKey {
    /// Column.
    pub x: i32,
    /// Row.
    pub y: i32,
}

/// The uniform grid over the arena whose cells appear in neighbourhood keys.
/// Every process derives it from the scenario, so all agree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourGrid {
    /// Lower-left corner of the arena.
    pub origin: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
    /// Side of a grid cell (m).
    pub size: f64,
    /// Columns.
    pub nx: i32,
    /// Rows.
    pub ny: i32,
}

impl NeighbourGrid {
    /// A grid over the arena `x × y` with cells about the mean robot spacing
    /// `sqrt(area / robots)` wide.
    pub fn for_arena(x: [f64; 2], y: [f64; 2], robots: usize) -> Self {
        let (w, h) = (x[1] - x[0], y[1] - y[0]);
        let spacing = (w * h / robots.max(1) as f64).sqrt();
        let size = if spacing.is_finite() && spacing > 0.0 {
            spacing
        } else {
            w.max(h)
        };
        let nx = ((w / size).ceil() as i32).clamp(1, 1024);
        let ny = ((h / size).ceil() as i32).clamp(1, 1024);
        Self {
            origin: [x[0], y[0]],
            max: [x[1], y[1]],
            size,
            nx,
            ny,
        }
    }

    /// The cell containing `p` (points outside go to the nearest border cell).
    pub fn cell_of(&self, p: [f64; 2]) -> CellKey {
        let fx = ((p[0] - self.origin[0]) / self.size).floor();
        let fy = ((p[1] - self.origin[1]) / self.size).floor();
        let clamp = |f: f64, n: i32| {
            if f.is_finite() {
                (f as i64).clamp(0, n as i64 - 1) as i32
            } else {
                0
            }
        };
        CellKey {
            x: clamp(fx, self.nx),
            y: clamp(fy, self.ny),
        }
    }

    /// Row-major index of a cell (for occupancy counts).
    pub fn index(&self, c: CellKey) -> usize {
        (c.y.clamp(0, self.ny - 1) * self.nx + c.x.clamp(0, self.nx - 1)) as usize
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        (self.nx * self.ny) as usize
    }

    /// Whether the grid has no cell (never: at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Robots per cell for these points (row-major).
    pub fn occupancy(&self, points: &[[f64; 2]]) -> Vec<u16> {
        let mut occ = vec![0u16; self.len()];
        for p in points {
            let i = self.index(self.cell_of(*p));
            occ[i] = occ[i].saturating_add(1);
        }
        occ
    }

    /// The block of cells within `rings` rings around `c`.
    pub fn block(&self, c: CellKey, rings: i32) -> Vec<CellKey> {
        let mut out = Vec::new();
        for y in (c.y - rings).max(0)..=(c.y + rings).min(self.ny - 1) {
            for x in (c.x - rings).max(0)..=(c.x + rings).min(self.nx - 1) {
                out.push(CellKey { x, y });
            }
        }
        out
    }

    /// The radius around `p` within which a watcher of `block(cell_of(p), rings)`
    /// hears every robot: the distance from `p` to the nearest side of the
    /// block that is not an arena wall (infinite if the block is the arena).
    pub fn known_radius(&self, p: [f64; 2], rings: i32) -> f64 {
        let c = self.cell_of(p);
        let mut r = f64::INFINITY;
        if c.x - rings > 0 {
            r = r.min(p[0] - (self.origin[0] + (c.x - rings) as f64 * self.size));
        }
        if c.x + rings < self.nx - 1 {
            r = r.min(self.origin[0] + (c.x + rings + 1) as f64 * self.size - p[0]);
        }
        if c.y - rings > 0 {
            r = r.min(p[1] - (self.origin[1] + (c.y - rings) as f64 * self.size));
        }
        if c.y + rings < self.ny - 1 {
            r = r.min(self.origin[1] + (c.y + rings + 1) as f64 * self.size - p[1]);
        }
        r.max(0.0)
    }

    /// The fewest rings whose known radius around `p` is at least `radius`.
    pub fn rings_for(&self, p: [f64; 2], radius: f64) -> i32 {
        let mut rings = 0;
        while rings < self.nx.max(self.ny) && self.known_radius(p, rings) < radius {
            rings += 1;
        }
        rings
    }
}
