//! The Zenoh side of a robot's neighbourhood: the cell key it publishes on,
//! its queryable, and its subscriptions to the cells around it.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use coverage_wire::{CellKey, Keys, Message, NeighbourGrid};
use coverage_zenoh::zenoh::key_expr::KeyExpr;
use coverage_zenoh::zenoh::pubsub::Subscriber;
use coverage_zenoh::zenoh::query::Queryable;
use coverage_zenoh::zenoh::sample::Locality;
use coverage_zenoh::zenoh::{Session, Wait};
use coverage_zenoh::Traffic;
use tokio::sync::mpsc::UnboundedSender;

use crate::node::Event;

/// The robot's presence in the neighbourhood keys.
pub(crate) struct Neighbourhood {
    pub grid: NeighbourGrid,
    keys: Keys,
    id: u32,
    cell: Option<CellKey>,
    /// Every robot within this distance of the robot publishes on a
    /// watched cell.
    pub radius: f64,
    watched: Vec<CellKey>,
    subs: HashMap<CellKey, Subscriber<()>>,
    /// The key the robot publishes on (its current cell).
    own_key: Option<String>,
    queryable: Option<Queryable<()>>,
    /// The encoded latest position, served to queries.
    latest: Arc<Mutex<Vec<u8>>>,
    /// The exact keys of the robots heard in the watched cells, declared
    /// to the session, with the tick each was last heard on. See
    /// [`heard`].
    senders: Senders,
}

/// The declared keys of the robots heard, by (cell, id), with the tick each
/// was last heard on; shared with the subscriptions' callbacks.
type Senders = Arc<Mutex<HashMap<(CellKey, u32), (KeyExpr<'static>, u64)>>>;

/// A sender's key not heard for this many ticks is undeclared.
const FORGET_AFTER: u64 = 30;

/// Subscriptions dropped per [`Neighbourhood::update`] (and senders' keys
/// undeclared per [`Neighbourhood::forget`]) at most. Dropping one
/// costs the router more than the positions it still brings: when all 100
/// robots of a swarm narrowed their watch on the same tick, each dropping
/// dozens of cells, no tick was on time for several ticks.
const UNSUBSCRIBE_PER_UPDATE: usize = 4;

impl std::fmt::Debug for Neighbourhood {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Neighbourhood")
            .field("cell", &self.cell)
            .field("radius", &self.radius)
            .finish_non_exhaustive()
    }
}

impl Neighbourhood {
    pub fn new(grid: NeighbourGrid, keys: Keys, id: u32, radius: f64) -> Self {
        Self {
            grid,
            keys,
            id,
            cell: None,
            radius,
            watched: Vec::new(),
            subs: HashMap::new(),
            own_key: None,
            queryable: None,
            latest: Arc::new(Mutex::new(Vec::new())),
            senders: Arc::default(),
        }
    }

    /// Moves the robot's own key to the cell of `point` and its
    /// subscriptions to the cells within `radius` of it, re-declaring only
    /// what changed. Returns the cells newly subscribed to.
    pub async fn update(
        &mut self,
        session: &Session,
        point: [f64; 2],
        radius: f64,
        traffic: &Traffic,
        tx: &UnboundedSender<Event>,
    ) -> Result<(), String> {
        let cell = self.grid.cell_of(point);
        if self.cell != Some(cell) {
            let key = self.keys.neighbourhood(cell, self.id);
            self.own_key = Some(key.clone());
            let latest = self.latest.clone();
            let reply_key = key.clone();
            self.queryable = Some(
                session
                    .declare_queryable(key)
                    .callback(move |query| {
                        let bytes = latest.lock().map(|b| b.clone()).unwrap_or_default();
                        if !bytes.is_empty() {
                            let _ = query.reply(reply_key.clone(), bytes).wait();
                        }
                    })
                    .await
                    .map_err(|e| e.to_string())?,
            );
            self.cell = Some(cell);
        }
        self.radius = radius;
        let wanted: Vec<CellKey> = self.grid.cells_within(point, radius);
        // Cells no longer watched are let go of a few at a time (see
        // [`UNSUBSCRIBE_PER_UPDATE`]); until then their positions still
        // arrive, and are as good as any.
        let mut dropped = 0;
        self.subs.retain(|c, _| {
            let keep = wanted.contains(c) || dropped >= UNSUBSCRIBE_PER_UPDATE;
            dropped += usize::from(!keep);
            keep
        });
        self.watched = wanted.clone();
        for c in wanted {
            if self.subs.contains_key(&c) {
                continue;
            }
            let t = traffic.clone();
            let tx = tx.clone();
            let own = self.id;
            let keys = self.keys.clone();
            let senders = self.senders.clone();
            // The callback holds the session to declare senders' keys: the
            // reference cycle lasts as long as the process does.
            let s = session.clone();
            let sub = session
                .declare_subscriber(self.keys.neighbourhood_cell(c))
                .callback(move |sample| match t.decode_robot_sample(&sample, &keys) {
                    Some(Message::Position(m)) if m.id != own => {
                        heard(&s, &senders, &keys, c, m.id, m.tick);
                        let _ = tx.send(Event::Position(m));
                    }
                    Some(Message::W(m)) if m.id != own => {
                        let _ = tx.send(Event::W(m));
                    }
                    Some(Message::Position(_) | Message::W(_)) => {}
                    Some(_) => t.reject(),
                    None => {}
                })
                .await
                .map_err(|e| e.to_string())?;
            self.subs.insert(c, sub);
        }
        Ok(())
    }

    /// Publishes `m` on the robot's own cell key; a position is also kept
    /// for queries.
    ///
    /// This is a plain `put`, not a declared publisher: a declared
    /// publisher filters on the writer's side with the subscriptions it has
    /// heard of, and a subscription declared a moment ago may not have
    /// reached it yet. A `put` goes to the router, whose subscription table
    /// already has every subscription that causally precedes this tick, and
    /// the router still forwards it only to the robots watching this cell.
    pub async fn publish(
        &self,
        session: &Session,
        m: &Message,
        traffic: &Traffic,
    ) -> Result<(), String> {
        let bytes = traffic.encode(m);
        if matches!(m, Message::Position(_)) {
            if let Ok(mut l) = self.latest.lock() {
                *l = bytes.clone();
            }
        }
        match &self.own_key {
            // The robot's own subscription to its cell needs no copy.
            Some(k) => session
                .put(k.clone(), bytes)
                .allowed_destination(Locality::Remote)
                .await
                .map_err(|e| e.to_string()),
            None => Err("no neighbourhood key yet".into()),
        }
    }

    /// Undeclares the senders' keys not heard since [`FORGET_AFTER`] ticks
    /// before `tick`, or in cells no longer subscribed to, at most
    /// [`UNSUBSCRIBE_PER_UPDATE`] of them per call, for the same reason.
    pub async fn forget(&mut self, session: &Session, tick: u64) {
        let stale: Vec<KeyExpr<'static>> = match self.senders.lock() {
            Ok(mut senders) => {
                let keys: Vec<(CellKey, u32)> = senders
                    .iter()
                    .filter(|((c, _), (_, last))| {
                        tick.saturating_sub(*last) > FORGET_AFTER || !self.subs.contains_key(c)
                    })
                    .map(|(k, _)| *k)
                    .take(UNSUBSCRIBE_PER_UPDATE)
                    .collect();
                keys.iter()
                    .filter_map(|k| senders.remove(k))
                    .map(|(ke, _)| ke)
                    .collect()
            }
            Err(_) => Vec::new(),
        };
        for ke in stale {
            let _ = session.undeclare(ke).await;
        }
    }

    /// The cells currently watched.
    pub fn block(&self) -> Vec<CellKey> {
        self.watched.clone()
    }

    /// The cells within `radius` of `point` that are not watched.
    pub fn cells_beyond(&self, point: [f64; 2], radius: f64) -> Vec<CellKey> {
        self.grid
            .cells_within(point, radius)
            .into_iter()
            .filter(|c| !self.watched.contains(c))
            .collect()
    }
}

/// Notes, from a subscription's callback, that robot `id` was heard
/// publishing from `cell` on `tick`.
///
/// A sample on a key the receiving session has declared arrives as a
/// numeric id, which Zenoh resolves to its subscribers through a table made
/// at declaration; a sample on any other key is matched against every
/// subscription of the session, string by string. A robot subscribes to a
/// dozen or more cells, and that matching was the largest cost of a
/// 100-robot swarm. So each sender's exact key is declared the first time
/// it is heard, here on Zenoh's receive thread rather than after a trip
/// through the robot's event loop (a loop that falls behind would leave
/// every sample on the slow path), and undeclared by
/// [`Neighbourhood::forget`] after [`FORGET_AFTER`] ticks of silence.
fn heard(session: &Session, senders: &Senders, keys: &Keys, cell: CellKey, id: u32, tick: u64) {
    let Ok(mut senders) = senders.lock() else {
        return;
    };
    if let Some(entry) = senders.get_mut(&(cell, id)) {
        entry.1 = entry.1.max(tick);
        return;
    }
    if let Ok(ke) = session.declare_keyexpr(keys.neighbourhood(cell, id)).wait() {
        senders.insert((cell, id), (ke, tick));
    }
}
