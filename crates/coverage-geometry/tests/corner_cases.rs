//! The documented behaviour of every corner case.

mod common;

use coverage_geometry::{tessellate, CellBuilder, CellError, EdgeLabel, Rect, Vec2};

fn unit() -> Rect {
    Rect::new([0.0, 1.0], [0.0, 1.0]).unwrap()
}

#[test]
fn a_lone_robot_owns_the_whole_domain() {
    let c = CellBuilder::default()
        .cell(&unit(), 0, Vec2::new(0.3, 0.7), &[])
        .unwrap();
    assert_eq!(c.vertices.len(), 4);
    assert!((c.area() - 1.0).abs() < 1e-15);
    assert!(c.neighbors().is_empty());
}

#[test]
fn two_robots_split_along_their_bisector() {
    let t = tessellate(
        &unit(),
        &[Vec2::new(0.25, 0.5), Vec2::new(0.75, 0.5)],
        &mut CellBuilder::default(),
    )
    .unwrap();
    assert!((t.cells[0].area() - 0.5).abs() < 1e-15);
    assert_eq!(t.cells[0].neighbors(), vec![1]);
    let e = t.cells[0].shared_edge(1).unwrap();
    assert!((e.a.x - 0.5).abs() < 1e-15 && (e.b.x - 0.5).abs() < 1e-15);
    assert!((e.length() - 1.0).abs() < 1e-15);
}

#[test]
fn collinear_robots_make_strips_with_two_neighbours_each() {
    let sites: Vec<Vec2> = (0..5)
        .map(|k| Vec2::new(0.1 + 0.2 * k as f64, 0.5))
        .collect();
    let t = tessellate(&unit(), &sites, &mut CellBuilder::default()).unwrap();
    for (k, c) in t.cells.iter().enumerate() {
        assert!(
            (c.area() - 0.2).abs() < 1e-14,
            "strip {k} has area {}",
            c.area()
        );
        let expected: Vec<u32> = [k.checked_sub(1), Some(k + 1).filter(|&j| j < 5)]
            .into_iter()
            .flatten()
            .map(|j| j as u32)
            .collect();
        assert_eq!(c.neighbors(), expected);
    }
}

#[test]
fn coincident_robots_split_their_cell_by_id() {
    let p = Vec2::new(0.4, 0.6);
    let t = tessellate(&unit(), &[p, p], &mut CellBuilder::default()).unwrap();
    // Robot 0 (lower id) keeps x ≤ 0.4, robot 1 keeps x ≥ 0.4.
    assert!((t.cells[0].area() - 0.4).abs() < 1e-15);
    assert!((t.cells[1].area() - 0.6).abs() < 1e-15);
    assert!(t.cells[0].labels.contains(&EdgeLabel::Tie(1)));
    assert!(t.cells[1].labels.contains(&EdgeLabel::Tie(0)));
    assert_eq!(t.cells[0].neighbors(), vec![1]);
    assert!(t.cells[0].contains(p, 1e-15) && t.cells[1].contains(p, 1e-15));
}

#[test]
fn three_coincident_robots_leave_the_middle_one_an_empty_cell() {
    let p = Vec2::new(0.5, 0.5);
    let t = tessellate(&unit(), &[p, p, p], &mut CellBuilder::default()).unwrap();
    assert!(t.cells[1].is_empty());
    assert_eq!(t.cells[1].area(), 0.0);
    let total: f64 = t.cells.iter().map(|c| c.area()).sum();
    assert!((total - 1.0).abs() < 1e-15);
}

#[test]
fn a_robot_on_the_boundary_or_a_corner_is_accepted() {
    let sites = [
        Vec2::new(0.0, 0.5),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.5, 0.0),
    ];
    let t = tessellate(&unit(), &sites, &mut CellBuilder::default()).unwrap();
    let total: f64 = t.cells.iter().map(|c| c.area()).sum();
    assert!((total - 1.0).abs() < 1e-14);
    for c in &t.cells {
        assert!(c.contains(c.site, 1e-14));
    }
}

#[test]
fn a_robot_outside_the_domain_is_rejected_and_projection_is_available() {
    let d = unit();
    let outside = Vec2::new(1.2, 0.5);
    let err = CellBuilder::default()
        .cell(&d, 3, outside, &[])
        .unwrap_err();
    assert!(matches!(err, CellError::SiteOutsideDomain { id: 3, .. }));
    assert!(err.to_string().contains("robot 3"));
    let projected = d.project(outside);
    assert_eq!(projected, Vec2::new(1.0, 0.5));
    assert!(CellBuilder::default().cell(&d, 3, projected, &[]).is_ok());
}

#[test]
fn non_finite_positions_are_errors_not_panics() {
    let d = unit();
    let mut b = CellBuilder::default();
    assert!(matches!(
        b.cell(&d, 0, Vec2::new(f64::NAN, 0.5), &[]),
        Err(CellError::SiteNotFinite { .. })
    ));
    assert!(matches!(
        b.cell(
            &d,
            0,
            Vec2::new(0.5, 0.5),
            &[(1, Vec2::new(f64::INFINITY, 0.0))]
        ),
        Err(CellError::OtherNotFinite { other: 1, .. })
    ));
    assert!(matches!(
        b.cell(&d, 0, Vec2::new(0.5, 0.5), &[(0, Vec2::new(0.1, 0.1))]),
        Err(CellError::SelfAmongOthers { .. })
    ));
}

#[test]
fn tiny_cells_stay_valid() {
    // A robot squeezed between close neighbours: its cell is ~1e-7 wide.
    let sites = [
        Vec2::new(0.5, 0.5),
        Vec2::new(0.5 + 1e-7, 0.5),
        Vec2::new(0.5 - 1e-7, 0.5),
        Vec2::new(0.5, 0.5 + 1e-7),
        Vec2::new(0.5, 0.5 - 1e-7),
    ];
    let t = tessellate(&unit(), &sites, &mut CellBuilder::default()).unwrap();
    let c = &t.cells[0];
    assert!(!c.is_empty());
    assert!(c.area() > 0.0 && c.area() < 1e-13);
    assert_eq!(c.neighbors(), vec![1, 2, 3, 4]);
    let total: f64 = t.cells.iter().map(|c| c.area()).sum();
    assert!((total - 1.0).abs() < 1e-14);
}

#[test]
fn four_cocircular_robots_do_not_make_diagonal_neighbours() {
    // The diagonal pairs meet only at the centre: an edge of zero length.
    let sites = [
        Vec2::new(0.25, 0.25),
        Vec2::new(0.75, 0.25),
        Vec2::new(0.75, 0.75),
        Vec2::new(0.25, 0.75),
    ];
    let t = tessellate(&unit(), &sites, &mut CellBuilder::default()).unwrap();
    assert_eq!(t.cells[0].neighbors(), vec![1, 3]);
    assert_eq!(t.cells[2].neighbors(), vec![1, 3]);
}

#[test]
fn invalid_domains_are_rejected() {
    assert!(Rect::new([1.0, 0.0], [0.0, 1.0]).is_err());
    assert!(Rect::new([0.0, f64::NAN], [0.0, 1.0]).is_err());
}
