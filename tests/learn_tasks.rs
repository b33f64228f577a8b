//! Tasks with hidden state and goal sequences: where the naive shortest path fails and
//! Q(λ) over augmented states succeeds.

use std::collections::BTreeMap;

use contex::learn::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// The paper's parameters with the Markov goal reward R = 20 in place of 20/k: the 20/k
/// reward depends on the episode length and keeps flipping the greedy policy (see
/// `learn::Reward`).
fn markov() -> QLambdaConfig {
    QLambdaConfig {
        reward: Reward::Constant { goal_reward: 20.0 },
        ..QLambdaConfig::default()
    }
}

/// The naive graph of the locked toy. Nodes: 0 start, 1 switch, 2 gate, 3 goal.
/// Edge ids: 0: 0→2, 1: 2→3 (locked), 2: 0→1, 3: 1→0, 4: 1→2, 5: 2→0.
const NAIVE: [(u32, u32); 6] = [(0, 2), (2, 3), (0, 1), (1, 0), (1, 2), (2, 0)];
const LOCKED_EDGE: u32 = 1;
const SWITCH: u32 = 1;

fn naive_graph() -> EdgeList {
    EdgeList::new(
        4,
        NAIVE
            .iter()
            .map(|&(a, b)| Edge::unit(NodeId(a), NodeId(b)))
            .collect(),
    )
    .unwrap()
}

/// A world with hidden state: the gate edge 2 → 3 moves only if the robot came to the gate
/// straight from the switch node (a latch that holds only right after it was pressed).
/// States are κ = 1 histories (node, previous node), numbered as they are first seen, as the
/// world-mode environment of the graph level will do. A blocked edge leaves the robot at the
/// node and costs one edge of time.
struct LockedWorld {
    graph: EdgeList,
    ids: BTreeMap<(u32, Option<u32>), StateId>,
    states: Vec<(u32, Option<u32>)>,
}

impl LockedWorld {
    fn new() -> LockedWorld {
        LockedWorld {
            graph: naive_graph(),
            ids: BTreeMap::new(),
            states: Vec::new(),
        }
    }

    fn id(&mut self, key: (u32, Option<u32>)) -> StateId {
        if let Some(&id) = self.ids.get(&key) {
            return id;
        }
        let id = StateId(self.states.len() as u32);
        self.ids.insert(key, id);
        self.states.push(key);
        id
    }
}

impl Environment for LockedWorld {
    type Error = GraphError;

    fn reset(&mut self, _: &mut dyn rand::RngCore) -> Result<StateId, GraphError> {
        Ok(self.id((0, None)))
    }

    fn actions(&self, state: StateId, out: &mut Vec<ActionId>) -> Result<(), GraphError> {
        let (node, _) = self.states[state.index()];
        out.extend(
            self.graph
                .outgoing(NodeId(node))
                .iter()
                .map(|e| ActionId(e.0)),
        );
        Ok(())
    }

    fn step(
        &mut self,
        state: StateId,
        action: ActionId,
        _: &mut dyn rand::RngCore,
    ) -> Result<Transition, GraphError> {
        let (node, prev) = self.states[state.index()];
        let edge = *self
            .graph
            .edge(EdgeId(action.0))
            .ok_or(GraphError::NotOutgoing {
                action: action.0,
                node,
            })?;
        if action.0 == LOCKED_EDGE && prev != Some(SWITCH) {
            return Ok(Transition {
                next: state,
                cost: StepCost {
                    edges: 1,
                    length_m: 0.0,
                    robot_time_s: 1.0,
                },
                goal_reached: false,
            });
        }
        let next = self.id((edge.to.0, Some(node)));
        Ok(Transition {
            next,
            cost: StepCost::edge(edge.length_m, edge.robot_time_s),
            goal_reached: edge.to.0 == 3,
        })
    }
}

/// BFS on the naive graph plans 0 → 2 → 3, which the robot cannot execute (the gate stays
/// shut); Q(λ) over κ = 1 states learns 0 → 1 → 2 → 3 in every run. (With the paper's
/// 20/k reward only 15 of 20 runs converge within 40 episodes; with ε decaying by 0.9 per
/// episode 13 of 20, stuck on the 5-edge walk once exploration has died out.)
#[test]
fn locked_edge_defeats_bfs_but_not_q_lambda() {
    let graph = naive_graph();
    let bfs = bfs_path(&graph, NodeId(0), NodeId(3)).unwrap().unwrap();
    assert_eq!(bfs.nodes, vec![NodeId(0), NodeId(2), NodeId(3)]);
    let dijkstra = dijkstra_path(&graph, NodeId(0), NodeId(3))
        .unwrap()
        .unwrap();
    assert_eq!(dijkstra.edges, bfs.edges);
    let executed = replay(&mut LockedWorld::new(), &bfs.actions(), &mut rng(0)).unwrap();
    assert!(!executed.reached_goal());
    assert_eq!(executed.end, WalkEnd::Exhausted);
    // The second step was blocked: the robot is still at the gate.
    assert_eq!(executed.steps[1].state, executed.steps[1].next);

    let (runs, mut worlds) = run_many(
        &markov(),
        &RunsConfig {
            runs: 20,
            episodes: 40,
        },
        |_| Ok(LockedWorld::new()),
        &mut OptimalCost::edges(3),
        &mut rng(11),
    )
    .unwrap();
    let c = runs.convergence(&BandConfig::default()).unwrap();
    assert_eq!(c.converged, 20, "{c:?}");
    for (r, world) in runs.runs.iter().zip(&mut worlds) {
        let w = greedy_walk(world, &r.table, &WalkConfig::default(), &mut rng(0)).unwrap();
        assert!(w.reached_goal(), "run {}: {:?}", r.run.0, w.end);
        // Edges 0→1, 1→2, 2→3.
        assert_eq!(w.actions(), vec![ActionId(2), ActionId(4), ActionId(1)]);
    }
}

#[test]
fn replay_reports_an_unavailable_action() {
    // Edge 4 (1→2) does not leave the start node 0.
    let w = replay(&mut LockedWorld::new(), &[ActionId(4)], &mut rng(0)).unwrap();
    assert_eq!(
        w.end,
        WalkEnd::Unavailable {
            state: StateId(0),
            action: ActionId(4)
        }
    );
    assert!(w.steps.is_empty());
}

/// A gearbox-like star: neutral 0 and gears 1…5, each reachable from neutral and back.
fn gearbox() -> GraphEnv {
    let mut edges = Vec::new();
    for g in 1..=5 {
        edges.push(Edge::unit(NodeId(0), NodeId(g)));
        edges.push(Edge::unit(NodeId(g), NodeId(0)));
    }
    // The inner goal is irrelevant: the sequence defines the task.
    GraphEnv::new(EdgeList::new(6, edges).unwrap(), NodeId(0), NodeId(5)).unwrap()
}

type Shift = GoalSequence<GraphEnv, fn(&GraphEnv, StateId, GoalIndex) -> bool>;

fn shift_1_to_5() -> Shift {
    fn is_goal(_: &GraphEnv, s: StateId, k: GoalIndex) -> bool {
        s.0 == k.0 + 1
    }
    GoalSequence::new(
        gearbox(),
        5,
        is_goal as fn(&GraphEnv, StateId, GoalIndex) -> bool,
    )
    .unwrap()
}

/// Shifting 1 → 2 → 3 → 4 → 5 from neutral: the optimal walk is 0 1 0 2 0 3 0 4 0 5
/// (9 edges); the reward comes only on completion.
#[test]
fn goal_sequence_learns_the_shift_pattern() {
    let (runs, mut tasks) = run_many(
        &markov(),
        &RunsConfig {
            runs: 20,
            episodes: 60,
        },
        |_| Ok(shift_1_to_5()),
        &mut OptimalCost::edges(9),
        &mut rng(5),
    )
    .unwrap();
    let c = runs.convergence(&BandConfig::default()).unwrap();
    assert_eq!(c.converged, 20, "{c:?}");
    let task = &mut tasks[0];
    let w = greedy_walk(
        task,
        &runs.runs[0].table,
        &WalkConfig::default(),
        &mut rng(0),
    )
    .unwrap();
    assert!(w.reached_goal());
    let inner: Vec<u32> = w
        .states()
        .iter()
        .map(|&s| task.decode(s).unwrap().0 .0)
        .collect();
    assert_eq!(inner, vec![0, 1, 0, 2, 0, 3, 0, 4, 0, 5]);
    let stages: Vec<u32> = w
        .states()
        .iter()
        .map(|&s| task.decode(s).unwrap().1 .0)
        .collect();
    assert_eq!(stages, vec![0, 1, 1, 2, 2, 3, 3, 4, 4, 5]);
}

#[test]
fn goal_sequence_rejects_no_goals_and_unknown_states() {
    fn never(_: &GraphEnv, _: StateId, _: GoalIndex) -> bool {
        false
    }
    assert!(matches!(
        GoalSequence::new(gearbox(), 0, never),
        Err(TaskError::NoGoals)
    ));
    // Six inner states and one goal: states 0..12 (two stages); 12 is beyond them.
    let task = GoalSequence::new(gearbox(), 1, never).unwrap();
    let mut out = Vec::new();
    assert!(task.actions(StateId(11), &mut out).is_ok());
    assert!(matches!(
        task.actions(StateId(12), &mut out),
        Err(TaskError::UnknownState(StateId(12)))
    ));
}
