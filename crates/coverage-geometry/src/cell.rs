use crate::{Rect, Vec2};

/// A side of the rectangular domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// `y = y_min`.
    Bottom,
    /// `x = x_max`.
    Right,
    /// `y = y_max`.
    Top,
    /// `x = x_min`.
    Left,
}

/// What an edge of a cell lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EdgeLabel {
    /// A wall of the domain: it does not move.
    Wall(Side),
    /// The perpendicular bisector shared with robot `id`.
    Neighbor(u32),
    /// The tie-break line with a coincident robot `id` (see the crate docs).
    Tie(u32),
    /// An edge of obstacle `k` (its place in the scenario): fixed, like a
    /// wall. Only the parts of a cell that obstacles cover have such edges
    /// (see [`crate::FreeSpace`]).
    Obstacle(u32),
}

impl EdgeLabel {
    /// The robot on the other side of this edge, if it is not a wall or an
    /// obstacle.
    pub fn robot(self) -> Option<u32> {
        match self {
            EdgeLabel::Wall(_) | EdgeLabel::Obstacle(_) => None,
            EdgeLabel::Neighbor(j) | EdgeLabel::Tie(j) => Some(j),
        }
    }
}

/// One edge of a cell, from `a` to `b` (counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Start vertex.
    pub a: Vec2,
    /// End vertex.
    pub b: Vec2,
    /// What the edge lies on.
    pub label: EdgeLabel,
}

impl Edge {
    /// Euclidean length.
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
}

/// A clipped Voronoi cell: a convex polygon, counter-clockwise, whose edge `k`
/// runs from `vertices[k]` to `vertices[(k + 1) % n]` and carries `labels[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The robot this cell belongs to.
    pub id: u32,
    /// The generator (the robot's position, inside the domain).
    pub site: Vec2,
    /// Vertices, counter-clockwise, no two consecutive ones closer than the
    /// merge tolerance.
    pub vertices: Vec<Vec2>,
    /// `labels[k]` labels the edge from `vertices[k]` to `vertices[k + 1]`.
    pub labels: Vec<EdgeLabel>,
    /// Edges shorter than this (absolute, metres) have no positive length.
    pub min_edge_length: f64,
    /// The position of every robot that labels an edge (`Neighbor` or
    /// `Tie`), sorted by id: what the edge derivatives need.
    pub peers: Vec<(u32, Vec2)>,
}

impl Cell {
    /// The whole domain as the cell of a lone robot.
    pub fn whole_domain(id: u32, site: Vec2, domain: &Rect, min_edge_length: f64) -> Self {
        Self {
            id,
            site,
            vertices: domain.corners().to_vec(),
            labels: vec![
                EdgeLabel::Wall(Side::Bottom),
                EdgeLabel::Wall(Side::Right),
                EdgeLabel::Wall(Side::Top),
                EdgeLabel::Wall(Side::Left),
            ],
            min_edge_length,
            peers: Vec::new(),
        }
    }

    /// The position of robot `j` if it labels an edge of this cell.
    pub fn peer(&self, j: u32) -> Option<Vec2> {
        self.peers
            .binary_search_by_key(&j, |p| p.0)
            .ok()
            .map(|k| self.peers[k].1)
    }

    /// Whether the cell has no interior (fewer than three vertices).
    pub fn is_empty(&self) -> bool {
        self.vertices.len() < 3
    }

    /// Iterates over the edges, counter-clockwise.
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        let n = self.vertices.len();
        (0..if n >= 2 { n } else { 0 }).map(move |k| Edge {
            a: self.vertices[k],
            b: self.vertices[(k + 1) % n],
            label: self.labels[k],
        })
    }

    /// Signed area (positive for a counter-clockwise polygon).
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        if n < 3 {
            return 0.0;
        }
        let o = self.vertices[0];
        let mut twice = 0.0;
        for k in 1..n - 1 {
            let a = self.vertices[k] - o;
            let b = self.vertices[k + 1] - o;
            twice += a.x * b.y - a.y * b.x;
        }
        0.5 * twice
    }

    /// The Delaunay neighbours: robots sharing an edge of positive length,
    /// sorted by id, without duplicates.
    pub fn neighbors(&self) -> Vec<u32> {
        let mut out: Vec<u32> = self
            .edges()
            .filter(|e| e.length() > self.min_edge_length)
            .filter_map(|e| e.label.robot())
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The edge shared with robot `j`, if it has positive length.
    pub fn shared_edge(&self, j: u32) -> Option<Edge> {
        self.edges()
            .find(|e| e.label.robot() == Some(j) && e.length() > self.min_edge_length)
    }

    /// The largest distance from the site to a vertex (0 for an empty cell).
    pub fn max_vertex_distance(&self) -> f64 {
        self.vertices
            .iter()
            .map(|v| (v - self.site).norm())
            .fold(0.0, f64::max)
    }

    /// Whether `p` lies in the closed cell, up to `slack` (absolute).
    pub fn contains(&self, p: Vec2, slack: f64) -> bool {
        if self.is_empty() {
            // A degenerate cell: a point or a segment.
            return match self.vertices.as_slice() {
                [] => false,
                [a] => (a - p).norm() <= slack,
                [a, b, ..] => distance_to_segment(p, *a, *b) <= slack,
            };
        }
        self.edges().all(|e| {
            let d = e.b - e.a;
            let len = d.norm();
            if len == 0.0 {
                return true;
            }
            let r = p - e.a;
            // Left of a counter-clockwise edge is inside.
            (d.x * r.y - d.y * r.x) / len >= -slack
        })
    }
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    if len2 == 0.0 {
        return (p - a).norm();
    }
    let t = ((p - a).dot(&d) / len2).clamp(0.0, 1.0);
    (p - (a + d * t)).norm()
}
