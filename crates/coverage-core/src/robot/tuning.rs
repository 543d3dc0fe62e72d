//! The robot's timing and watch constants, each with why it is what it is.

use std::time::Duration;

/// Real time: a neighbour's message up to this many ticks old still counts.
pub const STALE_TICKS: u64 = 3;
/// How long a query (farther cells, density updates, the id claim's
/// liveliness check) may take.
pub const QUERY_TIMEOUT: Duration = Duration::from_millis(500);
/// Silence from the world after which a robot stops and waits for it.
pub const WORLD_TIMEOUT: Duration = Duration::from_secs(1);
/// How often a robot repeats its hello until the world answers (a put
/// made before the session reached its router is lost).
pub const HELLO_PERIOD: Duration = Duration::from_millis(200);
/// Lockstep: how often to look again (and query the cells still short of
/// their count) while positions are missing.
pub const RECHECK: Duration = Duration::from_millis(25);
/// Lockstep: how long to wait for missing positions or `w`s before going on
/// with what was heard (the cell is then reported uncertified).
pub const COMPLETE_TIMEOUT: Duration = Duration::from_secs(2);
/// How long a robot started with `--id auto` keeps asking for an id.
pub const CLAIM_TIMEOUT: Duration = Duration::from_secs(120);
/// How long one claim waits for the world's answer.
pub const CLAIM_QUERY_TIMEOUT: Duration = Duration::from_secs(1);
/// Pause between claims while no world answers.
pub const CLAIM_RETRY: Duration = Duration::from_millis(250);

/// Real time: on the first tick it computes (and the first after it lost
/// the world, with every neighbour's position), a robot whose cell is still
/// uncertified at its deadline goes on waiting for the positions that
/// certify it, up to this long after its pose. Every robot starts at
/// once, and at the deadline it had heard almost none of its neighbours
/// (median 0 of about 10 at N = 75; BENCHMARKS.md, 2026-12-22): the cell
/// came out as big as the arena, its far Delaunay neighbours widened the
/// next tick's watch (2.5–3.8 new subscriptions per robot at tick 1 at
/// N = 100), and the swarm spent its next ticks narrowing again. The
/// world's start ticks wait for every command (at most half a second), so
/// the wait costs no late tick; a robot joining a run under way loses at
/// most its first tick.
pub const FIRST_CELL_PATIENCE: Duration = Duration::from_millis(200);

/// Real time: a robot publishes its position every other tick by default
/// (`--position-every`, 1 to [`MAX_POSITION_EVERY`]; lockstep publishes
/// every tick whatever this is). With `k` > 1 each robot publishes on the
/// ticks its id puts it on ([`super::timing::last_due`]), so a tick
/// carries about `1/k` of the swarm's positions, and its neighbours wait
/// only for the robots due. It is a trade: every robot's cell is then
/// built around positions up to `k − 1` ticks old, its own included so
/// that the cells still tile the arena (`Robot::generator`), and a
/// position lost on a due tick is replaced `k` ticks later. What it buys
/// is capacity: messages, not the control law, are what a robot's time
/// goes on. Over 2000 fault schedules 2 and 3 hold every invariant (1
/// does too) with 38% and 50% fewer deliveries than 1; at N = 100 on two
/// cores, five interleaved rounds held a median of 0.960 (2) and 0.970
/// (3) of the ticks on time against 0.947 (1), and an N = 50 run's
/// integral of J moved by 4e-4 of itself (BENCHMARKS.md, 2026-12-24).
/// 2 rather than 3: with 2 a position lost on its due tick leaves the one
/// before it fresh until the next, so the robot never drops out of its
/// neighbours' cells; with 3 it does, for two ticks.
pub const POSITION_EVERY: u64 = 2;
/// The most ticks between a robot's positions, [`STALE_TICKS`]: its
/// neighbours count a position for that many ticks, so with none lost its
/// last one is at most two ticks old. (With 3, one lost position leaves
/// it stale for two ticks; with 2, never.)
pub const MAX_POSITION_EVERY: u64 = STALE_TICKS;

/// Ticks of comfortable slack before the watched radius shrinks.
pub const SHRINK_AFTER: u32 = 10;
/// Real time: ticks in a row with an uncertified cell before the watched
/// radius grows.
pub const GROW_AFTER: u32 = 3;
/// The watched radius to start with, in mean robot spacings. An interior
/// Voronoi cell needs about 1.4 (times [`GROW`]); a robot narrows it at its
/// first certified cell. A wider start costs at once: at 3.2 spacings the
/// first ticks of a 100-robot swarm brought each robot several times the
/// positions it needs, with their keys still to declare, and ran late.
pub const START_RADIUS: f64 = 2.0;
/// Grow the watch to this multiple of the radius the certificate asks for.
pub const GROW: f64 = 1.1;
/// Shrink once the radius exceeds this multiple of what is asked ...
pub const SHRINK_ABOVE: f64 = 1.3;
/// ... to this multiple of it.
pub const SHRINK_TO: f64 = 1.15;
/// Lockstep: each widening round grows the radius by at least this factor.
pub const LOCKSTEP_GROWTH: f64 = 1.25;
/// Subscriptions dropped per watch update at most. Dropping one costs the
/// router more than the positions it still brings: when all 100 robots of
/// a swarm narrowed their watch on the same tick, each dropping dozens of
/// cells, no tick was on time for several ticks.
pub const UNSUBSCRIBE_PER_UPDATE: usize = 4;

/// A robot moving its watch keeps its last cell's Delaunay neighbours in
/// it, out to this many times their distance (they move too, within a
/// tick). Fault seeds 7283 and 9706: an uncertified robot moving away let
/// go of a neighbour's cell before its watch grew, and computed the next
/// tick with that neighbour's old position.
pub const KEEP_NEIGHBOURS: f64 = 1.1;
