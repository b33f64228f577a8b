//! Stop-and-probe, the search Simonič 2024 compares wall-following with (its ref. [7]): the
//! robot moves along a direction in steps of [`DiscoveryConfig::probe_step_m`] (at most half
//! the measured play, the width of a corridor's mouth) and after each step applies the
//! directions across it at rest, watching for motion
//! ([`Run::rest_probe`]). A node is made where a way opens to the side, where the way ahead
//! is blocked, and where the goal comes on; a known place ends the walk there. Between
//! walks the robot navigates along the edges found, as the tour does.
//!
//! It is the baseline of the robot-time comparison, not a strategy to use: every step costs
//! the probes across it, where a wall-following pass feels the walls as it moves. It is not
//! yet exact on every maze: a goal that comes on short of a corner makes its node there, and
//! a probe at rest from it can count the rest of the corner's corridor as free motion, so
//! the corridor beyond stays unwalked (the built-in maze: 7 of 10 nodes).

use super::*;

impl Run<'_> {
    /// Explore by stop-and-probe walks until no node has a direction left to walk.
    pub(super) fn explore_stop_and_probe(
        &mut self,
        plant: &mut impl Plant,
    ) -> Result<(), DiscoveryError> {
        self.start_at_rest(plant)?;
        while let Some((node, direction, _)) = self.tour_next() {
            self.tour_go_to(plant, node)?;
            self.d.stats.iterations += 1;
            // Probes at rest press no wall: one walk examines the direction for every probe.
            for p in self.tour_probes() {
                self.mark_examined(node, direction, p);
            }
            self.walk(plant, node, direction)?;
            self.record_growth(false);
        }
        Ok(())
    }

    /// One walk from `node` along `direction`, step by step, to the next node.
    fn walk(
        &mut self,
        plant: &mut impl Plant,
        node: usize,
        direction: Direction,
    ) -> Result<(), DiscoveryError> {
        let lever = self.lever_m;
        let tol = self.node_tol_m;
        // A corridor that opens to the side is as wide as the play: a step of more than
        // half of it can land on the rim of its mouth, or jump over it.
        let step = self.cfg.probe_step_m.min(0.5 * self.play_m());
        let probe = self.d.search_pairs[0].1;
        let start_place = self.d.nodes[node].place;
        let start_pose = self.d.places[start_place].pose;
        let (u, _) = direction.linear_angular();
        let across: Vec<Direction> = self
            .tour_directions()
            .into_iter()
            .filter(|d| d.linear_angular().0.dot(&u).abs() < 1e-9)
            .collect();
        self.settle(plant, &start_pose)?;
        let mut samples: Vec<PathSample> = Vec::new();
        let (end_place, reason, blocked) = loop {
            let (moved, _, s) = self.rest_probe_by(plant, direction, step)?;
            samples.extend(s);
            let m = plant.measurement();
            let here = m.pose;
            let away = pose_distance(&here, &start_pose, lever) >= tol;
            if away {
                if let Some(q) = self.find_place(&here).filter(|q| *q != start_place) {
                    break (q, StopReason::Observer, None);
                }
            }
            if !moved {
                if !away {
                    // Blocked within the node's own tolerance: no way from this node.
                    self.set_status(node, direction, None, PairStatus::Impossible);
                    return self.settle(plant, &start_pose);
                }
                let place = self.place_at(&here, m.goal_reached);
                break (place, StopReason::Stalled, Some(direction));
            }
            if !away {
                continue;
            }
            let mut opens = m.goal_reached;
            for d in &across {
                self.settle(plant, &here)?;
                let (free, _) = self.rest_probe(plant, *d)?;
                opens |= free;
            }
            self.settle(plant, &here)?;
            if opens {
                let place = self.place_at(&here, m.goal_reached);
                break (place, StopReason::Observer, None);
            }
        };
        let to = self.record_exploring_pass(
            node,
            (direction, probe),
            reason,
            &samples,
            end_place,
            start_pose,
        );
        self.here = Some(to);
        self.probe_node(plant, to, &[direction.reversed()], blocked)
    }
}
