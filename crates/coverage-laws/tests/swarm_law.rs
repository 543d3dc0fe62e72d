//! `min_energy_swarm` against independent checks: its gradient against
//! central differences of the swarm's J, its clarabel solve against the
//! closed form, its decay promise, and its degenerate cases.

use coverage_density::Density;
use coverage_geometry::{tessellate, CellBuilder, Rect, Vec2};
use coverage_integrals::{CellIntegrals, Integrator};
use coverage_laws::swarm_law::{
    feed_forward, neighbour_terms, shared_rate, swarm_gradient, swarm_row,
};
use coverage_laws::{
    lee_neumann, lee_w, min_energy_closed_form, Controller, CoverageQp, Heard, LawKind, LawParams,
    LawStatus, QpLayout, QpStatus,
};
use proptest::prelude::*;

/// Agreement of the clarabel solve with the closed form, relative to the
/// command (as for eq. 18 in `qp_oracle.rs`), over a floor in m/s.
const AGREEMENT: f64 = 1e-7;
const FLOOR: f64 = 1e-8;
/// The central differences' step (m) and their agreement with the
/// analytic gradient, relative to its size: the integrals are exact to
/// about 1e-12, so a step of 1e-5 leaves a truncation error of order 1e-10
/// and a rounding error of order 1e-7 in the quotient where J is smooth.
/// Where a Voronoi vertex crosses an arena corner within the step, J is
/// only once differentiable and central differences err by order of the
/// step itself: a swarm with two robots near a corner gave 1.1e-5 (CI,
/// 2026-12-20). A missing or wrong term errs by order one.
const STEP: f64 = 1e-5;
const GRADIENT_AGREEMENT: f64 = 1e-4;

fn domain() -> Rect {
    Rect::new([-1.6, 1.6], [-1.0, 1.0]).unwrap()
}

fn density() -> Density {
    let mut d = Density::paper();
    d.bumps[0].orbit = Some(coverage_density::Orbit {
        radius: 0.5,
        period: 20.0,
        phase: 0.0,
    });
    d
}

fn integrals(sites: &[Vec2], t: f64) -> Vec<CellIntegrals> {
    let tess = tessellate(&domain(), sites, &mut CellBuilder::default()).unwrap();
    let frame = density().at(t);
    let mut integ = Integrator::default();
    tess.cells
        .iter()
        .map(|c| integ.integrate(c, &frame))
        .collect()
}

/// `J = Σ_i ½ ||x_i - G_i||²`.
fn swarm_cost(sites: &[Vec2], t: f64) -> f64 {
    integrals(sites, t).iter().map(|g| g.j).sum()
}

/// What robot `i` hears: `(∂G_j/∂x_i)ᵀ e_j` and the shared rate
/// `∂G_j/∂t - κ_f e_j` from each neighbour `j`, with the default pull κ_f.
fn heard(cells: &[CellIntegrals], i: u32) -> Vec<Heard> {
    heard_with(cells, i, coverage_laws::DEFAULT_PULL_GAIN)
}

/// [`heard`] with pull `pull`.
fn heard_with(cells: &[CellIntegrals], i: u32, pull: f64) -> Vec<Heard> {
    cells
        .iter()
        .filter_map(|gj| {
            neighbour_terms(gj)
                .find(|(to, _)| *to == i)
                .map(|(_, v)| Heard::new(gj.id, v).with_rate(shared_rate(gj, pull)))
        })
        .collect()
}

fn apart(sites: &[Vec2], d: f64) -> bool {
    sites
        .iter()
        .enumerate()
        .all(|(i, p)| sites[i + 1..].iter().all(|q| (p - q).norm() > d))
}

fn sites_of(pts: &[(f64, f64)]) -> Vec<Vec2> {
    pts.iter().map(|(x, y)| Vec2::new(*x, *y)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    /// `∂J/∂x_i` from the robot's own integrals and its neighbours' terms
    /// equals the derivative of the whole swarm's J, by central differences.
    #[test]
    fn the_gradient_is_the_swarm_costs(pts in prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 2..9), t in 0.0f64..20.0) {
        let sites = sites_of(&pts);
        prop_assume!(apart(&sites, 0.05));
        let cells = integrals(&sites, t);
        for (i, g) in cells.iter().enumerate() {
            let (grad, complete) = swarm_gradient(g, &heard(&cells, i as u32));
            prop_assert!(complete);
            let mut fd = Vec2::zeros();
            for axis in 0..2 {
                let mut plus = sites.clone();
                let mut minus = sites.clone();
                plus[i][axis] += STEP;
                minus[i][axis] -= STEP;
                fd[axis] = (swarm_cost(&plus, t) - swarm_cost(&minus, t)) / (2.0 * STEP);
            }
            let scale = fd.norm().max(1e-3);
            prop_assert!((grad - fd).norm() <= GRADIENT_AGREEMENT * scale,
                "robot {i}: {grad:?} vs differences {fd:?}");
        }
    }

    /// One solver re-solved with a new weight every tick gives the closed
    /// form each time, over the weights `1/(2ρ J_i)` takes (J_i from 0 to
    /// metres squared).
    #[test]
    fn the_weighted_solve_is_the_closed_form(ticks in prop::collection::vec(
        (-3.0f64..3.0, -3.0f64..3.0, -2.0f64..2.0, -1.0f64..12.0, -4.0f64..2.0), 1..20)) {
        let mut qp = CoverageQp::new(QpLayout { slack_weight: Some(1.0), speed_bound: None }).unwrap();
        for (ax, ay, b, logw, loga) in ticks {
            let a = Vec2::new(ax, ay) * 10f64.powf(loga);
            let w = 10f64.powf(logw);
            let s = qp.solve_weighted(a, b, w);
            let c = min_energy_closed_form(a, b, Some(w));
            prop_assert!(matches!(s.status, QpStatus::Solved | QpStatus::AlmostSolved), "{:?}", s.status);
            prop_assert!((s.u - c.u).norm() <= AGREEMENT * c.u.norm() + FLOOR, "u {:?} vs {:?}", s.u, c.u);
        }
    }

    /// The command meets the robot's share of `dJ/dt ≤ -γ J`, less the
    /// slack it reports, and is the feed-forward plus the closed form.
    #[test]
    fn the_command_is_the_qp_solution(pts in prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 2..9), t in 0.0f64..20.0, beta in prop::sample::select(vec![0.0, 0.25, 1.0])) {
        let sites = sites_of(&pts);
        prop_assume!(apart(&sites, 0.05));
        let cells = integrals(&sites, t);
        let params = LawParams {
            neighbour_feed_forward: beta,
            ..LawParams::paper(LawKind::MinEnergySwarm)
        };
        let mut c = Controller::new(params);
        for (i, g) in cells.iter().enumerate() {
            let terms = heard(&cells, i as u32);
            let out = c.step(g, &terms);
            prop_assert_eq!(out.status, LawStatus::Ok);
            let (grad, _) = swarm_gradient(g, &terms);
            let row = swarm_row(g, grad, &params, &terms);
            let closed = min_energy_closed_form(row.a, row.b, Some(row.weight));
            let expected = closed.u + row.feed_forward;
            prop_assert!((out.u - expected).norm() <= AGREEMENT * expected.norm() + FLOOR,
                "robot {i}: {:?} vs {:?}", out.u, expected);
            // The constraint in u: ∂J/∂x_i · u - e_i · ∂G_i/∂t ≤ -γ J_i + δ.
            let lhs = grad.dot(&out.u) - g.error().dot(&g.dg_dt);
            let rhs = -params.decay_rate * g.j + out.delta;
            prop_assert!(lhs <= rhs + 1e-6 * (1.0 + lhs.abs()), "robot {i}: {lhs} > {rhs}");
        }
    }

    /// The feed-forward is the robot's shared rate `w_i = ∂G_i/∂t - κ_f e_i`
    /// plus β times row `i` of `∂G/∂x w`, computed densely over every robot
    /// (a non-neighbour's block is zero), and a neighbour not heard from
    /// adds nothing; with κ_f = 0 the rate is `∂G_i/∂t` to the bit.
    #[test]
    fn the_feed_forward_is_the_first_order_series(pts in prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 2..9), t in 0.0f64..20.0, beta in 0.0f64..=1.0, pull in prop::sample::select(vec![0.0, 0.6, 2.0])) {
        let sites = sites_of(&pts);
        prop_assume!(apart(&sites, 0.05));
        let cells = integrals(&sites, t);
        let w = |g: &CellIntegrals| g.dg_dt - g.error() * pull;
        for (i, g) in cells.iter().enumerate() {
            let mut series = Vec2::zeros();
            for gk in &cells {
                series += g.dg_dx(gk.id) * w(gk);
            }
            let expected = w(g) + series * beta;
            let got = feed_forward(g, &heard_with(&cells, i as u32, pull), beta, pull);
            prop_assert!((got - expected).norm() <= 1e-12 * (1.0 + expected.norm()), "robot {i}: {got:?} vs {expected:?}");
            prop_assert_eq!(feed_forward(g, &heard_with(&cells, i as u32, pull), 0.0, pull), w(g));
            prop_assert_eq!(shared_rate(g, 0.0), g.dg_dt);
            let alone = w(g) + g.dg_dx_self * w(g) * beta;
            prop_assert!((feed_forward(g, &[], beta, pull) - alone).norm() <= 1e-12 * (1.0 + alone.norm()));
        }
    }
}

proptest! {
    /// With β = 1 the preferred command is Lee–Neumann's eq. (9) at gain
    /// κ_f: `(I + ∂G/∂x)(∂G/∂t - κ_f e)`, row `i`, from the same neighbours.
    #[test]
    fn the_preferred_command_is_lee_neumanns_at_the_pull(pts in prop::collection::vec((-1.5f64..1.5, -0.9f64..0.9), 2..9), t in 0.0f64..20.0, pull in 0.0f64..3.0) {
        let sites = sites_of(&pts);
        prop_assume!(apart(&sites, 0.05));
        let cells = integrals(&sites, t);
        let ws: Vec<Heard> = cells.iter().map(|g| Heard::new(g.id, lee_w(g, pull))).collect();
        for (i, g) in cells.iter().enumerate() {
            let (lee, complete) = lee_neumann(g, pull, &ws);
            prop_assert!(complete);
            let ff = feed_forward(g, &heard_with(&cells, i as u32, pull), 1.0, pull);
            prop_assert!((ff - lee).norm() <= 1e-12 * (1.0 + lee.norm()), "robot {i}: {ff:?} vs {lee:?}");
        }
    }
}

/// On a static density, with every neighbour's term, the swarm's J does
/// not grow over a step (to first order: small steps).
#[test]
fn j_does_not_grow_on_a_static_density() {
    let mut sites = vec![
        Vec2::new(-1.2, -0.8),
        Vec2::new(-0.5, -0.7),
        Vec2::new(0.3, -0.8),
        Vec2::new(1.1, -0.6),
        Vec2::new(-0.8, 0.5),
        Vec2::new(0.7, 0.6),
    ];
    let static_density = Density::paper();
    let j_of = |sites: &[Vec2]| -> (f64, Vec<CellIntegrals>) {
        let tess = tessellate(&domain(), sites, &mut CellBuilder::default()).unwrap();
        // t = 0 of the paper's density: its period is 1000 s, so the step
        // below is taken on a frozen frame.
        let frame = static_density.at(0.0);
        let mut integ = Integrator::default();
        let cells: Vec<CellIntegrals> = tess
            .cells
            .iter()
            .map(|c| {
                let mut g = integ.integrate(c, &frame);
                g.dg_dt = Vec2::zeros();
                g.mass_rate = 0.0;
                g
            })
            .collect();
        (cells.iter().map(|g| g.j).sum(), cells)
    };
    let mut c = Controller::new(LawParams::paper(LawKind::MinEnergySwarm));
    let dt = 0.005;
    let (mut j, mut cells) = j_of(&sites);
    let j0 = j;
    for _ in 0..400 {
        let us: Vec<Vec2> = (0..sites.len())
            .map(|i| c.step(&cells[i], &heard(&cells, i as u32)).u)
            .collect();
        for (s, u) in sites.iter_mut().zip(&us) {
            *s += u * dt;
        }
        let (next, next_cells) = j_of(&sites);
        assert!(next <= j * (1.0 + 1e-9), "J grew from {j} to {next}");
        j = next;
        cells = next_cells;
    }
    assert!(j < 0.02 * j0, "J only fell from {j0} to {j}");
}

/// Degenerate input: a missing neighbour term is reported and the command
/// stays finite; a robot at its centroid with a still density stands.
#[test]
fn degenerate_cases_give_defined_commands() {
    let sites = [
        Vec2::new(-0.5, 0.0),
        Vec2::new(0.5, 0.1),
        Vec2::new(0.0, 0.7),
    ];
    let cells = integrals(&sites, 3.0);
    let mut c = Controller::new(LawParams::paper(LawKind::MinEnergySwarm));
    let out = c.step(&cells[0], &[]);
    assert_eq!(out.status, LawStatus::MissingNeighborData);
    assert!(out.u.x.is_finite() && out.u.y.is_finite());

    let mut at_centroid = cells[0].clone();
    at_centroid.position = at_centroid.centroid;
    at_centroid.j = 0.0;
    at_centroid.dg_dt = Vec2::zeros();
    let terms: Vec<Heard> = at_centroid
        .dg_dx_neighbors
        .iter()
        .map(|(j, _)| Heard::new(*j, Vec2::zeros()))
        .collect();
    let out = c.step(&at_centroid, &terms);
    assert_eq!(out.status, LawStatus::Ok);
    assert!(out.u.norm() <= FLOOR, "{:?}", out.u);

    // Non-finite data is a failure with the zero command, never a panic.
    let mut bad = cells[1].clone();
    bad.centroid.x = f64::NAN;
    let out = c.step(&bad, &heard(&cells, 1));
    assert_eq!(out.status, LawStatus::Failed);
    assert_eq!(out.u, Vec2::zeros());
}

/// The parameters are checked like the others.
#[test]
fn invalid_parameters_are_named() {
    for (field, set) in [
        (
            "decay_rate",
            (|p: &mut LawParams| p.decay_rate = 0.0) as fn(&mut LawParams),
        ),
        ("relative_slack", |p: &mut LawParams| {
            p.relative_slack = f64::NAN
        }),
        ("neighbour_feed_forward", |p: &mut LawParams| {
            p.neighbour_feed_forward = 1.5
        }),
        ("neighbour_feed_forward", |p: &mut LawParams| {
            p.neighbour_feed_forward = -0.1
        }),
        ("neighbour_feed_forward", |p: &mut LawParams| {
            p.neighbour_feed_forward = f64::NAN
        }),
        ("pull_gain", |p: &mut LawParams| p.pull_gain = -0.5),
        ("pull_gain", |p: &mut LawParams| p.pull_gain = f64::INFINITY),
    ] {
        let mut p = LawParams::paper(LawKind::MinEnergySwarm);
        set(&mut p);
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, field);
    }
}
