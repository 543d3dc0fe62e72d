//! Seeded fault schedules, and the network they run on.

use std::time::Duration;

use coverage_core::robot::{Range, Tuning};
use coverage_core::Time;
use coverage_density::{Bump, Weight};
use coverage_scenario::Scenario;
use coverage_wire::EditMsg;

pub use super::links::{FaultLinks, Loss, MAX_LOSS, RETRANSMIT};

/// A small, fast, seeded generator (SplitMix64): the same seed gives the
/// same schedule on every machine and version of the toolchain.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5851_f42d_4c95_7f2d)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Whether an event of probability `p` happens.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// A spell of bad network: every delivery in it is delayed by up to
/// `delay`, dropped with probability `drop`, duplicated with probability
/// `duplicate` (so messages also arrive out of order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// When it starts.
    pub start: Time,
    /// When it ends.
    pub end: Time,
    /// Largest extra delay.
    pub delay: Duration,
    /// Probability that a delivery is lost.
    pub drop: f64,
    /// Probability that a delivery arrives twice.
    pub duplicate: f64,
}

/// One fault at one time.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// The robot's process is killed.
    Kill(u32),
    /// A killed robot is started again with the same id, where it stands.
    Restart(u32),
    /// A new robot joins where it stands.
    Join {
        /// Its id.
        id: u32,
        /// Its pose.
        pose: [f64; 3],
    },
    /// The world stops (SIGSTOP) for a while ...
    PauseWorld(Duration),
    /// ... and goes on (SIGCONT).
    ResumeWorld,
    /// A robot hangs (SIGSTOP): it holds its liveliness token and answers
    /// nothing, for longer than the world waits for a silent member ...
    Hang(u32),
    /// ... and goes on, with what waited for it.
    Unhang(u32),
    /// The world is killed and a new one started on the same bus: it runs
    /// its own clock from tick 0.
    RestartWorld,
    /// An operator's edit of the density.
    Edit(EditMsg),
    /// A spell of bad network (see [`Episode`]).
    Network(Episode),
    /// A message put by someone without credentials (see [`Forgery`]).
    Forge(Forgery),
}

/// A forged message, as an attacker on an open network could put it: the
/// ticks are the ones that once wedged a swarm (issue: one bad packet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Forgery {
    /// Robot `id`'s pose at tick `u64::MAX`.
    FuturePose(u32),
    /// Robot `id`'s position, in the cell it stands in, at `u64::MAX - 3`.
    FuturePosition(u32),
    /// Robot `id`'s position at tick 0, in the cell it stands in.
    PastPosition(u32),
    /// Robot `id`'s command at tick `u64::MAX`.
    FutureCommand(u32),
    /// The world's `Finished` clock, with the run's last tick.
    Finished,
    /// A clock with counts at tick `u64::MAX`.
    FutureClock,
    /// Robot `id`'s position of the world's tick across the arena from
    /// where it stands (on the arena, beyond its speed: a plausible lie),
    /// on the key of the cell there (where robots that never heard it
    /// listen) or, if `true`, of the cell it stands in.
    FarPosition(u32, bool),
    /// A density update of the next version, put blind: no pose names its
    /// digest.
    NextDensity,
    /// The clock of the world's next tick, naming its members, with 200
    /// robots in every cell: a lockstep clock, to the simulator's real-time
    /// swarm.
    NextClock,
}

/// How long a hung robot stays hung: past the world's wait for a silent
/// member (3 s and 30 ticks: `MEMBER_TIMEOUT`).
pub const HANG: Duration = Duration::from_secs(4);

/// Forgeries are drawn from their own stream of the seed, so adding them
/// left every other fault of a seed's schedule as it was.
const FORGERY_STREAM: u64 = 0x0f0f_1234_5678_9abc;

/// Lying robots (plausible forgeries and a robot that hangs) come from a
/// stream of their own: adding them left every earlier schedule as it was.
const LIAR_STREAM: u64 = 0x11a2_5eed_0bad_cafe;

/// Sustained loss comes from a stream of its own, so adding it left every
/// earlier schedule's faults as they were.
const LOSS_STREAM: u64 = 0x1055_0fda_7a5e_ed00;

/// The robots' tuning is drawn from a stream of its own too, so that it
/// leaves every fault of a seed's schedule as it was.
const TUNING_STREAM: u64 = 0x7a11_0c0d_e5ee_d5aa;

/// A seeded schedule of faults.
#[derive(Debug, Clone)]
pub struct Schedule {
    /// The seed it was made from.
    pub seed: u64,
    /// The robots' tuning drawn from the seed, every constant within its
    /// range ([`Tuning::RANGES`]).
    pub tuning: Tuning,
    /// The faults, by time.
    pub faults: Vec<(Time, Fault)>,
    /// When the last fault is over.
    pub quiet_from: Time,
    /// When the run ends.
    pub end: Time,
    /// Loss for the whole run, if any.
    pub loss: Option<Loss>,
}

/// The robots' tuning of `seed`: each constant drawn uniformly within its
/// range, then the ones that depend on each other made to agree (the watch
/// shrinks to no less than it grows to, and only from above).
pub fn draw_tuning(seed: u64) -> Tuning {
    let mut rng = Rng::new(seed ^ TUNING_STREAM);
    let mut t = Tuning::default();
    for (name, range) in Tuning::RANGES {
        let v = match range {
            Range::Count(r) => {
                let span = usize::try_from(r.end() - r.start()).unwrap_or(usize::MAX);
                (r.start() + rng.below(span.saturating_add(1)) as u64) as f64
            }
            Range::Seconds(r) | Range::Real(r) => rng.range(*r.start(), *r.end()),
        };
        t.set_field(name, v);
    }
    t.shrink_to = t.shrink_to.max(t.grow);
    t.shrink_above = t.shrink_above.max(t.shrink_to + 0.05);
    t
}

/// Faults happen in this window of simulated time (s).
pub const FAULT_WINDOW: (f64, f64) = (0.5, 4.0);
/// After the last fault, the run goes on this long: time to recover.
pub const RECOVERY_WINDOW: Duration = Duration::from_secs(8);

fn secs(s: f64) -> Time {
    Time::from_secs_f64(s)
}

impl Schedule {
    /// The schedule of `seed` for a swarm of `scenario`'s robots.
    pub fn generate(seed: u64, scenario: &Scenario) -> Self {
        let mut rng = Rng::new(seed);
        let n = scenario.robot_count() as u32;
        let mut alive: Vec<u32> = (0..n).collect();
        let mut next_id = n;
        let mut faults: Vec<(Time, Fault)> = Vec::new();
        let mut quiet_from = secs(FAULT_WINDOW.0);
        let mut version_hint = 0;
        // The world's own faults never overlap.
        let mut world_busy: Vec<(f64, f64)> = Vec::new();
        let mut free = |from: f64, to: f64| {
            let ok = world_busy.iter().all(|(a, b)| to < *a || from > *b);
            if ok {
                world_busy.push((from, to));
            }
            ok
        };
        let count = 1 + rng.below(4);
        for _ in 0..count {
            let t = rng.range(FAULT_WINDOW.0, FAULT_WINDOW.1);
            let mut over = t;
            match rng.below(100) {
                0..=29 => {
                    let e = Episode {
                        start: secs(t),
                        end: secs(t + rng.range(0.2, 1.5)),
                        delay: Duration::from_secs_f64(rng.range(0.0, 0.08)),
                        drop: rng.range(0.0, 0.3),
                        duplicate: rng.range(0.0, 0.2),
                    };
                    over = e.end.as_secs_f64();
                    faults.push((secs(t), Fault::Network(e)));
                }
                30..=54 => {
                    // One to three robots at once, never more than half.
                    let k = 1 + rng.below(3);
                    for _ in 0..k {
                        if alive.len() as u32 <= n / 2 {
                            break;
                        }
                        let id = alive.remove(rng.below(alive.len()));
                        faults.push((secs(t), Fault::Kill(id)));
                        if rng.chance(0.5) {
                            let back = t + rng.range(0.3, 2.0);
                            faults.push((secs(back), Fault::Restart(id)));
                            over = over.max(back);
                        }
                    }
                }
                55..=64 => {
                    let a = scenario.rect();
                    let pose = [
                        rng.range(a.min.x + 0.1, a.max.x - 0.1),
                        rng.range(a.min.y + 0.1, a.max.y - 0.1),
                        rng.range(-3.1, 3.1),
                    ];
                    faults.push((secs(t), Fault::Join { id: next_id, pose }));
                    next_id += 1;
                }
                65..=77 => {
                    let d = rng.range(0.2, 2.5);
                    if free(t, t + d) {
                        faults.push((secs(t), Fault::PauseWorld(Duration::from_secs_f64(d))));
                        faults.push((secs(t + d), Fault::ResumeWorld));
                        over = t + d;
                    }
                }
                78..=84 => {
                    // The robots notice after a second, then join the new one.
                    if free(t, t + 2.0) {
                        faults.push((secs(t), Fault::RestartWorld));
                        over = t + 2.0;
                    }
                }
                _ => {
                    let a = scenario.rect();
                    let bumps: Vec<Bump> = (0..1 + rng.below(3))
                        .map(|_| Bump {
                            center: [rng.range(a.min.x, a.max.x), rng.range(a.min.y, a.max.y)],
                            width: rng.range(0.05, 0.5),
                            weight: Weight::constant(rng.range(10.0, 800.0)),
                            orbit: None,
                        })
                        .collect();
                    let transition = rng.range(0.2, 3.0);
                    faults.push((
                        secs(t),
                        Fault::Edit(EditMsg::new(version_hint, transition, &bumps)),
                    ));
                    version_hint += 1;
                    over = t + transition + 0.2;
                }
            }
            quiet_from = quiet_from.max(secs(over));
        }
        let mut forge = Rng::new(seed ^ FORGERY_STREAM);
        if forge.chance(0.5) {
            for _ in 0..1 + forge.below(3) {
                let t = forge.range(FAULT_WINDOW.0, FAULT_WINDOW.1);
                let id = forge.below(n.max(1) as usize) as u32;
                let f = match forge.below(6) {
                    0 => Forgery::FuturePose(id),
                    1 => Forgery::FuturePosition(id),
                    2 => Forgery::PastPosition(id),
                    3 => Forgery::FutureCommand(id),
                    4 => Forgery::Finished,
                    _ => Forgery::FutureClock,
                };
                faults.push((secs(t), Fault::Forge(f)));
            }
        }
        let mut liar = Rng::new(seed ^ LIAR_STREAM);
        if liar.chance(0.5) {
            for _ in 0..1 + liar.below(4) {
                let t = liar.range(FAULT_WINDOW.0, FAULT_WINDOW.1);
                let id = liar.below(n.max(1) as usize) as u32;
                let f = match liar.below(4) {
                    0 => Fault::Forge(Forgery::FarPosition(id, liar.chance(0.5))),
                    1 => Fault::Forge(Forgery::NextDensity),
                    2 => Fault::Forge(Forgery::NextClock),
                    _ => {
                        let back = t + HANG.as_secs_f64();
                        faults.push((secs(back), Fault::Unhang(id)));
                        quiet_from = quiet_from.max(secs(back));
                        Fault::Hang(id)
                    }
                };
                faults.push((secs(t), f));
            }
        }
        faults.sort_by_key(|a| a.0);
        // A quarter of the seeds lose messages all along: half of those on
        // every link, half on one robot's.
        let mut lossy = Rng::new(seed ^ LOSS_STREAM);
        let loss = match lossy.below(8) {
            0 => Some(Loss {
                rate: lossy.range(0.01, MAX_LOSS),
                robot: None,
            }),
            1 => Some(Loss {
                rate: lossy.range(0.01, MAX_LOSS),
                robot: Some(lossy.below(n.max(1) as usize) as u32),
            }),
            _ => None,
        };
        Schedule {
            seed,
            tuning: draw_tuning(seed),
            faults,
            quiet_from,
            end: quiet_from + RECOVERY_WINDOW,
            loss,
        }
    }

    /// The same schedule without its sustained loss: what a lossy run is
    /// judged against ([`super::Invariant::LossCost`]).
    pub fn without_loss(mut self) -> Self {
        self.loss = None;
        self
    }

    /// The same schedule with the robots' default tuning.
    pub fn with_default_tuning(mut self) -> Self {
        self.tuning = Tuning::default();
        self
    }

    /// The network spells of the schedule.
    pub fn episodes(&self) -> Vec<Episode> {
        self.faults
            .iter()
            .filter_map(|(_, f)| match f {
                Fault::Network(e) => Some(*e),
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_of_the_seeds_lose_all_along_half_of_them_on_one_link() {
        let s = coverage_scenario::Scenario::from_toml(
            include_str!("../../../../configs/faults.toml"),
            "faults.toml",
        )
        .unwrap();
        let losses: Vec<Loss> = (0..2000)
            .filter_map(|seed| Schedule::generate(seed, &s).loss)
            .collect();
        assert!(
            (420..580).contains(&losses.len()),
            "{} of 2000",
            losses.len()
        );
        let one = losses.iter().filter(|l| l.robot.is_some()).count();
        assert!((180..320).contains(&one), "{one} on one robot's link");
        assert!(losses.iter().all(|l| l.rate > 0.0 && l.rate <= MAX_LOSS));
        assert!(losses
            .iter()
            .filter_map(|l| l.robot)
            .all(|id| (id as usize) < s.robot_count()));
    }
}
