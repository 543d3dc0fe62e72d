//! Every key expression of the protocol, and the spatial grid behind the
//! neighbourhood keys.
//!
//! ```text
//! <prefix>/world/clock              world → all          ClockMsg
//! <prefix>/world/claim              the world's queryable: a robot started
//!                                   with `--id auto` asks, the world
//!                                   replies ClaimMsg with a fresh id
//! <prefix>/world/density            world → all          DensityMsg (one per
//!                                   update); also the world's queryable,
//!                                   replying every update so far
//! <prefix>/world/view               world → observers    ViewMsg, per tick
//! <prefix>/world/alive              the world's liveliness token
//! <prefix>/operator/edit            operator → world     EditMsg
//! <prefix>/robot/<id>/pose          world → robot id     PoseMsg
//! <prefix>/robot/<id>/cmd           robot id → world     CommandMsg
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

    /// The world's id queryable.
    pub fn claim(&self) -> String {
        format!("{}/world/claim", self.prefix)
    }

    /// The world's density updates (and its queryable of them).
    pub fn density(&self) -> String {
        format!("{}/world/density", self.prefix)
    }

    /// The world's per-tick frames for observers.
    pub fn view(&self) -> String {
        format!("{}/world/view", self.prefix)
    }

    /// The world's liveliness token: robots honour an early `Finished`
    /// clock only once it is gone.
    pub fn world_alive(&self) -> String {
        format!("{}/world/alive", self.prefix)
    }

    /// Operators' edits of the density.
    pub fn edit(&self) -> String {
        format!("{}/operator/edit", self.prefix)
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

    /// The robot a key belongs to: `<prefix>/robot/<id>/...`,
    /// `<prefix>/alive/<id>` or `<prefix>/nb/<cx>/<cy>/<id>`.
    pub fn sender_of(&self, key: &str) -> Option<u32> {
        let rest = key.strip_prefix(&self.prefix)?.strip_prefix('/')?;
        let parts: Vec<&str> = rest.split('/').collect();
        match parts.as_slice() {
            ["nb", _, _, id] => id.parse().ok(),
            _ => self.robot_id(key),
        }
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

    /// The mean robot spacing `sqrt(area / robots)` the grid was made for
    /// (the cell side, unless the arena was degenerate).
    pub fn spacing(&self) -> f64 {
        self.size
    }

    /// The cells that meet the disc of radius `r` around `p`: whoever is
    /// within `r` of `p` publishes on one of them (every process publishes
    /// and looks up positions projected onto the arena).
    pub fn cells_within(&self, p: [f64; 2], r: f64) -> Vec<CellKey> {
        let mut out = Vec::new();
        self.cells_within_into(p, r, &mut out);
        out
    }

    /// [`NeighbourGrid::cells_within`] into `out` (cleared first), to reuse
    /// its buffer.
    pub fn cells_within_into(&self, p: [f64; 2], r: f64, out: &mut Vec<CellKey>) {
        out.clear();
        let lo = self.cell_of([p[0] - r, p[1] - r]);
        let hi = self.cell_of([p[0] + r, p[1] + r]);
        for y in lo.y..=hi.y {
            for x in lo.x..=hi.x {
                // Nearest point of the cell to p.
                let x0 = self.origin[0] + x as f64 * self.size;
                let y0 = self.origin[1] + y as f64 * self.size;
                let nx = p[0].clamp(x0, x0 + self.size);
                let ny = p[1].clamp(y0, y0 + self.size);
                if (nx - p[0]).hypot(ny - p[1]) <= r {
                    out.push(CellKey { x, y });
                }
            }
        }
    }
}
