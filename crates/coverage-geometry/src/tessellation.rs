//! All cells of a swarm at once (for observers, tests and the in-process
//! simulation's reference computations).

use crate::{Cell, CellBuilder, CellError, Rect, Vec2};

/// The clipped Voronoi cells of every robot, indexed like the input.
#[derive(Debug, Clone, PartialEq)]
pub struct Tessellation {
    /// `cells[i]` is the cell of robot `i`.
    pub cells: Vec<Cell>,
}

/// Computes every robot's cell (robot id = index in `sites`).
///
/// # Errors
/// The first [`CellError`] met, for example a site outside the domain.
pub fn tessellate(
    domain: &Rect,
    sites: &[Vec2],
    builder: &mut CellBuilder,
) -> Result<Tessellation, CellError> {
    let all: Vec<(u32, Vec2)> = sites
        .iter()
        .enumerate()
        .map(|(i, p)| (i as u32, *p))
        .collect();
    let mut others = Vec::with_capacity(all.len());
    let mut cells = Vec::with_capacity(sites.len());
    for (i, &site) in sites.iter().enumerate() {
        others.clear();
        others.extend(all.iter().filter(|(j, _)| *j as usize != i).copied());
        cells.push(builder.cell(domain, i as u32, site, &others)?);
    }
    Ok(Tessellation { cells })
}
