//! An independent, slow, high-accuracy quadrature for checking [`crate::Integrator`].
//!
//! Area integrals use a fan triangulation of the cell, each triangle cut
//! uniformly into `4^level` triangles, each integrated with a conical
//! (collapsed-square) Gauss–Legendre product rule. No Green's theorem, no
//! error function: nothing in common with the fast path but the density.

use coverage_density::DensityFrame;
use coverage_geometry::Cell;

use crate::{GaussLegendre, Vec2};

/// Area integrals of one cell, relative to its site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaIntegrals {
    /// `∫ phi`.
    pub mass: f64,
    /// `∫ (q - x_i) phi`.
    pub first: Vec2,
    /// `∫ ||q - x_i||² phi`.
    pub h: f64,
    /// `∫ ∂phi/∂t`.
    pub mass_rate: f64,
    /// `∫ (q - x_i) ∂phi/∂t`.
    pub first_rate: Vec2,
}

/// Integrates `f` over the triangle `(a, b, c)` with the `n × n` conical rule,
/// exact for polynomials of total degree up to `2n - 2`.
pub fn triangle<const K: usize>(
    a: Vec2,
    b: Vec2,
    c: Vec2,
    rule: &GaussLegendre,
    f: &mut impl FnMut(Vec2) -> [f64; K],
) -> [f64; K] {
    let e1 = b - a;
    let e2 = c - b;
    let det = (e1.x * e2.y - e1.y * e2.x).abs();
    let mut acc = [0.0; K];
    for (&u, &wu) in rule.nodes.iter().zip(&rule.weights) {
        for (&v, &wv) in rule.nodes.iter().zip(&rule.weights) {
            let q = a + e1 * u + e2 * (u * v);
            let w = wu * wv * u * det;
            let val = f(q);
            for k in 0..K {
                acc[k] += w * val[k];
            }
        }
    }
    acc
}

/// Integrates `f` over the triangle cut uniformly into `4^level` pieces.
pub fn triangle_refined<const K: usize>(
    a: Vec2,
    b: Vec2,
    c: Vec2,
    level: u32,
    rule: &GaussLegendre,
    f: &mut impl FnMut(Vec2) -> [f64; K],
) -> [f64; K] {
    if level == 0 {
        return triangle(a, b, c, rule, f);
    }
    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
    let mut acc = [0.0; K];
    for (p, q, r) in [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)] {
        let part = triangle_refined(p, q, r, level - 1, rule, f);
        for k in 0..K {
            acc[k] += part[k];
        }
    }
    acc
}

/// Integrates `f` over a convex polygon by a fan from its first vertex.
pub fn polygon<const K: usize>(
    vertices: &[Vec2],
    level: u32,
    rule: &GaussLegendre,
    f: &mut impl FnMut(Vec2) -> [f64; K],
) -> [f64; K] {
    let mut acc = [0.0; K];
    if vertices.len() < 3 {
        return acc;
    }
    for k in 1..vertices.len() - 1 {
        let part = triangle_refined(vertices[0], vertices[k], vertices[k + 1], level, rule, f);
        for i in 0..K {
            acc[i] += part[i];
        }
    }
    acc
}

/// The area integrals of `cell` under `frame`, by brute force.
pub fn area_integrals(cell: &Cell, frame: &DensityFrame, level: u32, n: usize) -> AreaIntegrals {
    let rule = GaussLegendre::new(n);
    let site = cell.site;
    let v = polygon(&cell.vertices, level, &rule, &mut |q: Vec2| {
        let r = q - site;
        let phi = frame.phi(q);
        let rate = frame.dphi_dt(q);
        [
            phi,
            r.x * phi,
            r.y * phi,
            r.norm_squared() * phi,
            rate,
            r.x * rate,
            r.y * rate,
        ]
    });
    AreaIntegrals {
        mass: v[0],
        first: Vec2::new(v[1], v[2]),
        h: v[3],
        mass_rate: v[4],
        first_rate: Vec2::new(v[5], v[6]),
    }
}
