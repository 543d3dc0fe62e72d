//! The wide world of `benches/bumps.rs` and `examples/bump_cost.rs`: 100
//! robots on a 1024 m × 1024 m arena, Gaussian bumps of σ = 40–50 m (width
//! 2σ²) at seeded places, a small base.

use std::fmt::Write as _;

use coverage_geometry::Vec2;
use coverage_scenario::Scenario;

/// The arena's side (m).
pub const SIDE: f64 = 1024.0;
/// Robots per side of the jittered grid.
pub const PER_SIDE: usize = 10;
/// What each robot knows: every robot within this many grid spacings.
pub const KNOWN_SPACINGS: f64 = 2.5;
/// The time at which the density is taken.
pub const T: f64 = 3.0;

/// A small deterministic generator (splitmix64), so the world is the same
/// on every machine without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The scenario with `bumps` bumps (the first `bumps` of one seeded list,
/// so 8 bumps are a subset of 64) and the robots' positions.
pub fn world(bumps: usize) -> (Scenario, Vec<Vec2>) {
    let mut rng = Rng(20_261_218);
    let spacing = SIDE / PER_SIDE as f64;
    let mut robots = Vec::new();
    let mut initial = String::new();
    for i in 0..PER_SIDE {
        for j in 0..PER_SIDE {
            let p = Vec2::new(
                (i as f64 + 0.5 + rng.range(-0.3, 0.3)) * spacing,
                (j as f64 + 0.5 + rng.range(-0.3, 0.3)) * spacing,
            );
            let _ = write!(initial, "[{}, {}, 0.0], ", p.x, p.y);
            robots.push(p);
        }
    }
    let mut toml = format!(
        "name = \"bumps\"\n[arena]\nx = [0.0, {SIDE}]\ny = [0.0, {SIDE}]\n\
         [time]\ndt = 0.033\nduration = 10.0\n[robots]\ninitial = [{initial}]\n\
         [dynamics]\nmodel = \"single_integrator\"\n[density]\nbase = 0.001\n"
    );
    let mut list = Rng(7);
    for _ in 0..bumps {
        let sigma = list.range(40.0, 50.0);
        let _ = write!(
            toml,
            "[[density.bump]]\ncenter = [{}, {}]\nwidth = {}\n\
             weight = {{ mean = 1.0, amplitude = 0.5, frequency = 0.05, phase = {} }}\n",
            list.range(0.0, SIDE),
            list.range(0.0, SIDE),
            2.0 * sigma * sigma,
            list.range(0.0, 6.0),
        );
    }
    toml.push_str("[law]\nkind = \"lloyd\"\n");
    let scenario = Scenario::from_toml(&toml, "bumps").expect("the benchmark's scenario is valid");
    (scenario, robots)
}

/// What each robot knows: every other robot within [`KNOWN_SPACINGS`]
/// grid spacings (the radius, and the lists).
pub fn known(robots: &[Vec2]) -> (f64, Vec<Vec<(u32, Vec2)>>) {
    let radius = KNOWN_SPACINGS * SIDE / PER_SIDE as f64;
    let lists = robots
        .iter()
        .enumerate()
        .map(|(i, p)| {
            robots
                .iter()
                .enumerate()
                .filter(|(j, q)| *j != i && (*q - p).norm() <= radius)
                .map(|(j, q)| (j as u32, *q))
                .collect()
        })
        .collect();
    (radius, lists)
}
