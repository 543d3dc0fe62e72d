//! The benchmark's neighbourhood, shared by `benches/step.rs` and
//! `examples/step_cost.rs` (the instruction-count profile).

#[allow(dead_code)]
pub mod bumps;

use coverage_geometry::Vec2;

/// Robot 0 at the origin, six neighbours around it, and a ring farther out.
pub fn neighbourhood() -> (Vec2, Vec<(u32, Vec2)>) {
    let me = Vec2::new(-0.1, 0.05);
    let mut others = Vec::new();
    for k in 0..6 {
        let a = std::f64::consts::TAU * k as f64 / 6.0 + 0.2;
        let r = 0.55 + 0.05 * (k % 3) as f64;
        others.push((k as u32 + 1, me + Vec2::new(a.cos(), a.sin()) * r));
    }
    for k in 0..8 {
        let a = std::f64::consts::TAU * k as f64 / 8.0;
        let p = me + Vec2::new(a.cos() * 1.2, a.sin() * 0.85);
        if p.x.abs() < 1.6 && p.y.abs() < 1.0 {
            others.push((k as u32 + 10, p));
        }
    }
    (me, others)
}
