//! What runs on the bus: robots, the world, and (in-process only) a
//! central controller for Lee's centralized law.

use coverage_core::{Input, Net, Payload, RobotNode, RobotOutput, Time, WorldCore, WorldOutput};
use coverage_dynamics::Pose;
use coverage_geometry::{SpatialGrid, Vec2};
use coverage_integrals::CellIntegrals;
use coverage_laws::{lee_centralized, LawOutput, LawStatus};
use coverage_robot::RobotBrain;
use coverage_scenario::Scenario;
use coverage_wire::{
    CommandMsg, HelloMsg, Message, NetStats, Pattern, Phase, PoseMsg, Topic, WireCommand,
};

use super::Inbound;
use crate::gather_certified;

/// Whoever records what the world observes (the run's log, the fault
/// simulator's invariants). Called right after the world produced each
/// output, while [`WorldCore::observer`] still holds that tick's cells.
pub trait WorldSink: Send {
    /// One output of the world, with the world as it is now.
    fn world_output(&mut self, now: Time, out: &WorldOutput, world: &WorldCore);
}

/// What a node is.
#[allow(clippy::large_enum_variant, missing_debug_implementations)]
pub enum NodeKind {
    /// One robot.
    Robot(RobotNode),
    /// The world, and who records it.
    World(WorldCore, Box<dyn WorldSink>),
    /// Lee's centralized law, speaking for every robot (in-process only).
    Central(Box<Central>),
}

/// A node on the bus.
pub struct Node {
    /// What it is.
    pub kind: NodeKind,
    finished: bool,
    /// The cores' output buffers, reused.
    robot_out: Vec<RobotOutput>,
    world_out: Vec<WorldOutput>,
}

impl std::fmt::Debug for Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match &self.kind {
            NodeKind::Robot(r) => format!("robot {:?}", r.id()),
            NodeKind::World(..) => "world".to_owned(),
            NodeKind::Central(_) => "central".to_owned(),
        };
        f.debug_struct("Node")
            .field("kind", &kind)
            .finish_non_exhaustive()
    }
}

/// A node's output, as the bus routes it. Carried by value: most are
/// positions, and boxing each `Net` would allocate for every one.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
pub(crate) enum Out {
    Net(Net),
    /// The node's one timer (`NEVER`: none).
    Wake(Time),
}

impl Node {
    /// A robot node.
    pub fn robot(r: RobotNode) -> Self {
        Self::of(NodeKind::Robot(r))
    }

    /// The world node, recorded by `sink`.
    pub fn world(w: WorldCore, sink: Box<dyn WorldSink>) -> Self {
        Self::of(NodeKind::World(w, sink))
    }

    /// A central controller node.
    pub fn central(c: Central) -> Self {
        Self::of(NodeKind::Central(Box::new(c)))
    }

    fn of(kind: NodeKind) -> Self {
        Self {
            kind,
            finished: false,
            robot_out: Vec::new(),
            world_out: Vec::new(),
        }
    }

    /// Whether it said it is done.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The robot, if it is one.
    pub fn as_robot(&self) -> Option<&RobotNode> {
        match &self.kind {
            NodeKind::Robot(r) => Some(r),
            _ => None,
        }
    }

    /// The world, if it is.
    pub fn as_world(&self) -> Option<&WorldCore> {
        match &self.kind {
            NodeKind::World(w, _) => Some(w),
            _ => None,
        }
    }

    /// The world's sink, if it is the world.
    pub fn sink_mut(&mut self) -> Option<&mut Box<dyn WorldSink>> {
        match &mut self.kind {
            NodeKind::World(_, s) => Some(s),
            _ => None,
        }
    }

    /// Handles every input of a round, in order.
    pub(crate) fn process(
        &mut self,
        now: Time,
        inbox: &mut Vec<(super::NodeId, Inbound)>,
        routed: &mut Vec<Out>,
    ) {
        let mut robot_out = std::mem::take(&mut self.robot_out);
        let mut world_out = std::mem::take(&mut self.world_out);
        for (_, what) in inbox.drain(..) {
            if self.finished {
                break;
            }
            let Inbound::In(input) = what else {
                continue; // a query's timeout, turned into its end already
            };
            match &mut self.kind {
                NodeKind::Robot(r) => {
                    r.handle(now, input, &mut robot_out);
                    self.take_robot(&mut robot_out, routed);
                }
                NodeKind::Central(c) => {
                    c.handle(&input, &mut robot_out);
                    self.take_robot(&mut robot_out, routed);
                }
                NodeKind::World(w, sink) => {
                    w.handle(now, input, &mut world_out);
                    for o in world_out.drain(..) {
                        sink.world_output(now, &o, w);
                        match o {
                            WorldOutput::Net(n) => routed.push(Out::Net(n)),
                            WorldOutput::WakeAt(t) => routed.push(Out::Wake(t)),
                            WorldOutput::Finished(_) => self.finished = true,
                            _ => {}
                        }
                    }
                }
            }
        }
        self.robot_out = robot_out;
        self.world_out = world_out;
    }

    fn take_robot(&mut self, out: &mut Vec<RobotOutput>, routed: &mut Vec<Out>) {
        for o in out.drain(..) {
            match o {
                RobotOutput::Net(n) => routed.push(Out::Net(n)),
                RobotOutput::WakeAt(t) => routed.push(Out::Wake(t)),
                RobotOutput::Finished(_) => self.finished = true,
                _ => {}
            }
        }
    }
}

/// Lee et al.'s centralized law (eq. 8): one controller hears every pose,
/// computes every cell, solves the whole swarm's system and sends every
/// robot its command. It speaks for all the robots of the scenario (their
/// hellos, tokens and commands), so the world runs unchanged. It cannot run
/// on one robot, so it exists only in-process.
#[derive(Debug)]
pub struct Central {
    scenario: Scenario,
    brains: Vec<RobotBrain>,
    /// The poses of the tick under way, by robot.
    poses: Vec<Option<PoseMsg>>,
    grid: SpatialGrid,
    scratch: Vec<(u32, Vec2)>,
}

impl Central {
    /// The controller of every robot of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let n = scenario.robot_count();
        Self {
            brains: (0..n)
                .map(|i| RobotBrain::new(i as u32, scenario, scenario.law))
                .collect(),
            poses: vec![None; n],
            scenario: scenario.clone(),
            grid: SpatialGrid::default(),
            scratch: Vec::new(),
        }
    }

    fn handle(&mut self, input: &Input, out: &mut Vec<RobotOutput>) {
        let net = |n| RobotOutput::Net(n);
        match input {
            Input::Start => {
                out.push(net(Net::Subscribe(Pattern::AllPoses)));
                out.push(net(Net::Subscribe(Pattern::Exact(Topic::Clock))));
                for id in 0..self.brains.len() as u32 {
                    let pose = self.scenario.robots.initial.get(id as usize).copied();
                    out.push(net(Net::Put(
                        Topic::Hello(id),
                        Message::Hello(HelloMsg::new(id, pose)),
                    )));
                    out.push(net(Net::DeclareToken(Topic::Alive(id))));
                }
            }
            Input::Message {
                topic: Topic::Pose(id),
                message: Payload::Pose(p),
            } => {
                if let Some(slot) = self.poses.get_mut(*id as usize) {
                    *slot = Some(*p);
                }
                let tick = p.tick;
                if self.poses.iter().all(|q| q.is_some_and(|q| q.tick == tick)) {
                    self.decide(tick, out);
                }
            }
            Input::Message {
                message: Payload::Shared(m),
                ..
            } if matches!(&**m, Message::Clock(c) if c.phase == Phase::Finished) => {
                out.push(RobotOutput::Finished(Ok(())));
            }
            _ => {}
        }
    }

    /// Every robot's cell, then the whole swarm's linear system.
    fn decide(&mut self, tick: u64, out: &mut Vec<RobotOutput>) {
        let domain = self.scenario.rect();
        let dynamics = self.scenario.dynamics;
        let poses: Vec<(Pose, f64)> = self
            .poses
            .iter()
            .flatten()
            .map(|p| (Pose::from_array(p.pose), p.time))
            .collect();
        let t = poses.first().map_or(0.0, |p| p.1);
        let points: Vec<Vec2> = poses
            .iter()
            .map(|p| p.0.controlled_point(&dynamics))
            .collect();
        let projected: Vec<Vec2> = points.iter().map(|p| domain.project(*p)).collect();
        let n = projected.len().max(1);
        let spacing = (domain.area() / n as f64).sqrt();
        self.grid.rebuild(&domain, &projected, spacing);
        let mut certified = vec![false; self.brains.len()];
        for (i, b) in self.brains.iter_mut().enumerate() {
            certified[i] = gather_certified(
                b,
                &self.grid,
                points[i],
                2.5 * spacing,
                2.0 * domain.diagonal(),
                &self.scenario.density,
                t,
                &mut self.scratch,
            )
            .is_ok();
        }
        let all: Vec<CellIntegrals> = self.brains.iter().map(|b| b.integrals().clone()).collect();
        let law = self.scenario.law;
        let sol = lee_centralized(&all, law.kappa);
        let status = if sol.solve.converged {
            LawStatus::Ok
        } else {
            LawStatus::Failed
        };
        for (i, b) in self.brains.iter_mut().enumerate() {
            let o = b.guard(LawOutput::new(sol.u[i], 0.0, status));
            let d = b.command_for(poses[i].0, o);
            let command = match d.command {
                coverage_dynamics::Command::Velocity(u) => WireCommand::Velocity([u.x, u.y]),
                coverage_dynamics::Command::Unicycle { v, omega } => {
                    WireCommand::Unicycle { v, omega }
                }
            };
            let msg = CommandMsg::new(
                i as u32,
                tick,
                command,
                [d.u.x, d.u.y],
                [d.nominal.x, d.nominal.y],
                d.delta,
                b.integrals().j,
                coverage_core::robot::status_code(d.status),
                certified[i],
                b.cell().area(),
                0,
                b.cell().neighbors(),
                NetStats::default(),
                self.scenario.density.version_at(t),
            );
            out.push(RobotOutput::Net(Net::Put(
                Topic::Command(i as u32),
                Message::Command(msg),
            )));
        }
        for p in &mut self.poses {
            *p = None;
        }
    }
}
