//! The robot's own queries in flight, and what each is for.

use std::collections::BTreeMap;

use coverage_wire::DensityMsg;

use crate::io::QueryId;

/// What one of the robot's own queries is for.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Pending {
    /// Every density update so far (the replies gathered until done).
    Density(Vec<DensityMsg>),
    /// The latest positions in one grid cell, for a tick.
    Cells(u64),
}

/// The robot's queries in flight.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Queries(BTreeMap<QueryId, Pending>);

impl Queries {
    /// A query went out for `what`.
    pub fn sent(&mut self, query: QueryId, what: Pending) {
        self.0.insert(query, what);
    }

    /// What `query` is for, while it is in flight.
    pub fn get_mut(&mut self, query: QueryId) -> Option<&mut Pending> {
        self.0.get_mut(&query)
    }

    /// `query` is over: what it was for.
    pub fn done(&mut self, query: QueryId) -> Option<Pending> {
        self.0.remove(&query)
    }

    /// Whether queries of cells for `tick` are still out.
    pub fn fetching(&self, tick: u64) -> bool {
        self.0
            .values()
            .any(|q| matches!(q, Pending::Cells(t) if *t == tick))
    }

    /// Whether a query of the density updates is out.
    pub fn syncing(&self) -> bool {
        self.0.values().any(|q| matches!(q, Pending::Density(_)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_is_in_flight_until_done() {
        let mut q = Queries::default();
        q.sent(QueryId(1), Pending::Cells(4));
        q.sent(QueryId(2), Pending::Density(Vec::new()));
        assert!(q.fetching(4) && !q.fetching(5) && q.syncing());
        assert_eq!(q.done(QueryId(1)), Some(Pending::Cells(4)));
        assert!(!q.fetching(4));
        assert!(matches!(q.get_mut(QueryId(2)), Some(Pending::Density(_))));
        assert_eq!(q.done(QueryId(1)), None);
    }
}
