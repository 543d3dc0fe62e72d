//! Seeded random starts in the free space: what the obstacle tests and the
//! random-restart comparison (`examples/obstacle_minima.rs`) draw.

use coverage_geometry::Vec2;
use coverage_scenario::Scenario;

/// How far apart random starts keep things (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartSpacing {
    /// The smallest distance from a centre to an obstacle.
    pub obstacle: f64,
    /// The smallest distance from a centre to a wall.
    pub wall: f64,
    /// The smallest distance between two centres.
    pub pair: f64,
}

/// splitmix64 (Steele, Lea, Flood 2014): a small seeded generator that
/// gives the same numbers on every machine, without a dependency.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(1))
    }

    /// The next number, uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Attempts per robot before a start is given up.
const ATTEMPTS: usize = 10_000;

/// `scenario`'s robots placed uniformly at random in its free space, `spacing`
/// apart, with uniform headings, from `seed` (splitmix64: the same seed, the
/// same start, on every machine). `None` if the robots do not fit.
pub fn free_start(scenario: &Scenario, spacing: StartSpacing, seed: u64) -> Option<Vec<[f64; 3]>> {
    let mut rng = SplitMix64::new(seed);
    let mut next = move || rng.next_f64();
    let d = scenario.rect();
    let free = scenario.free_space();
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(scenario.robot_count());
    for _ in 0..scenario.robot_count() {
        let mut placed = false;
        for _ in 0..ATTEMPTS {
            let p = Vec2::new(
                d.min.x + spacing.wall + (d.max.x - d.min.x - 2.0 * spacing.wall) * next(),
                d.min.y + spacing.wall + (d.max.y - d.min.y - 2.0 * spacing.wall) * next(),
            );
            let heading = std::f64::consts::TAU * next();
            let apart = out
                .iter()
                .all(|q| (Vec2::new(q[0], q[1]) - p).norm() >= spacing.pair);
            if apart && free.clearance(p) >= spacing.obstacle {
                out.push([p.x, p.y, heading]);
                placed = true;
                break;
            }
        }
        if !placed {
            return None;
        }
    }
    Some(out)
}
