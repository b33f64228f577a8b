//! The running discovery's bookkeeping, shared by the strategies: places and nodes, the
//! exploring passes recorded, settling on a pose, the budgets and the finish.

use super::*;

impl<'a> Run<'a> {
    pub(super) fn new(
        cfg: &'a DiscoveryConfig,
        plant: &mut impl Plant,
        recorder: &'a mut dyn crate::record::Recorder,
    ) -> Result<Run<'a>, DiscoveryError> {
        let m = plant.reset().map_err(|e| DiscoveryError::Follow {
            pass: 0,
            source: FollowError::Plant(e),
        })?;
        let search_pairs = cfg.search_pairs();
        let pairs = search_pairs.len();
        let d = Discovery {
            kappa: cfg.kappa,
            directions: cfg.directions.clone(),
            probes: cfg.probes.clone(),
            search_pairs,
            lever_m: cfg.csf.setpoint.lever_m_per_rad,
            places: vec![Place {
                pose: m.pose,
                goal: m.goal_reached,
                centred: [false; 3],
            }],
            nodes: vec![DiscoveredNode {
                place: 0,
                history: Vec::new(),
                route: Vec::new(),
                route_length_m: 0.0,
                pairs: vec![PairStatus::Untried; pairs],
            }],
            passes: Vec::new(),
            edges: Vec::new(),
            stats: DiscoveryStats::default(),
            places_centred: false,
        };
        Ok(Run {
            cfg,
            lever_m: cfg.csf.setpoint.lever_m_per_rad,
            d,
            index: PathIndex {
                cell_m: cfg.path_tolerance_m,
                cells: HashMap::new(),
            },
            buffer: Vec::with_capacity(1 << 14),
            goal_poses: Vec::new(),
            recording_goals: true,
            here: Some(0),
            pass_len: Vec::new(),
            pass_start: Vec::new(),
            reopened: Vec::new(),
            feed: crate::record::Feed::new(recorder),
            recorded_size: (0, 0),
            node_tol_m: cfg.node_tolerance_m,
            path_tol_m: cfg.path_tolerance_m,
            tour: tour::TourState::default(),
            started: Instant::now(),
            cuts: CutCache::default(),
        })
    }

    pub(super) fn find_place(&self, pose: &Pose) -> Option<usize> {
        let mut best = None;
        let mut best_d = self.node_tol_m;
        for (i, p) in self.d.places.iter().enumerate() {
            // The position part bounds the distance from below and costs no trigonometry.
            if (pose.position_m - p.pose.position_m).norm_squared() >= best_d * best_d {
                continue;
            }
            let d = pose_distance(pose, &p.pose, self.lever_m);
            if d < best_d {
                best_d = d;
                best = Some(i);
            }
        }
        best
    }

    pub(super) fn place_at(&mut self, pose: &Pose, goal: bool) -> usize {
        if let Some(i) = self.find_place(pose) {
            self.d.places[i].goal |= goal;
            return i;
        }
        self.new_place(pose, goal)
    }

    /// Add a place at `pose`.
    pub(super) fn new_place(&mut self, pose: &Pose, goal: bool) -> usize {
        self.d.places.push(Place {
            pose: *pose,
            goal,
            centred: [false; 3],
        });
        self.cuts.changes.push(pose.position_m);
        self.d.places.len() - 1
    }

    /// Move place `i` to `pose`.
    pub(super) fn move_place(&mut self, i: usize, pose: Pose) {
        self.cuts.changes.push(self.d.places[i].pose.position_m);
        self.cuts.changes.push(pose.position_m);
        self.d.places[i].pose = pose;
    }

    /// Record an exploring pass from `node` along `pair` that ended at `end_place` with
    /// `samples` (started from `start_pose`): its samples go into the path index, the node
    /// it reached is found or made. That node.
    pub(super) fn record_exploring_pass(
        &mut self,
        node: usize,
        (direction, probe): (Direction, Probe),
        reason: StopReason,
        samples: &[PathSample],
        end_place: usize,
        start_pose: Pose,
    ) -> usize {
        let length: f64 = samples
            .windows(2)
            .map(|w| (w[1].pose.position_m - w[0].pose.position_m).norm())
            .sum();
        let pass_index = self.d.passes.len();
        let pass_id = pass_index as u32;
        for s in samples {
            self.index
                .insert(&s.pose, s.frame.t, s.wrench.force_n, pass_id);
        }
        let to = self.node_at(end_place, node, Some(pass_index), length);
        let t0 = samples.first().map_or(0.0, |s| s.time_s);
        self.d.passes.push(Pass {
            from: node,
            direction,
            probe,
            reason,
            to,
            poses: samples.iter().map(|s| (s.time_s - t0, s.pose)).collect(),
        });
        self.pass_len.push(length);
        self.pass_start.push(start_pose);
        self.d.stats.exploring_passes += 1;
        to
    }

    /// The node for arriving at `place` from node `from`: its history is `from`'s place
    /// followed by `from`'s history, cut to κ.
    pub(super) fn node_at(
        &mut self,
        place: usize,
        from: usize,
        via_pass: Option<usize>,
        added_length_m: f64,
    ) -> usize {
        let mut history = Vec::with_capacity(self.cfg.kappa);
        if self.cfg.kappa > 0 {
            let f = &self.d.nodes[from];
            history.push(f.place);
            history.extend(f.history.iter().copied());
            history.truncate(self.cfg.kappa);
        }
        if let Some(i) = self
            .d
            .nodes
            .iter()
            .position(|n| n.place == place && n.history == history)
        {
            return i;
        }
        let f = &self.d.nodes[from];
        let mut route = f.route.clone();
        route.extend(via_pass);
        let node = DiscoveredNode {
            place,
            history,
            route,
            route_length_m: f.route_length_m + added_length_m,
            pairs: vec![PairStatus::Untried; self.d.search_pairs.len()],
        };
        self.d.nodes.push(node);
        self.record_node(self.d.nodes.len() - 1);
        self.d.nodes.len() - 1
    }

    /// Err once the pass, robot-time or wall-time budget is spent.
    pub(super) fn check_budget(&self) -> Result<(), DiscoveryError> {
        if self.d.stats.passes >= self.cfg.max_passes {
            return Err(DiscoveryError::PassBudget {
                max_passes: self.cfg.max_passes,
                nodes: self.d.nodes.len(),
            });
        }
        if self.d.stats.robot_time_s > self.cfg.max_robot_time_s {
            return Err(DiscoveryError::RobotTimeBudget {
                max_robot_time_s: self.cfg.max_robot_time_s,
                nodes: self.d.nodes.len(),
            });
        }
        if let Some(max_wall_time_s) = self.cfg.max_wall_time_s {
            if self.started.elapsed().as_secs_f64() > max_wall_time_s {
                return Err(DiscoveryError::WallTimeBudget {
                    max_wall_time_s,
                    nodes: self.d.nodes.len(),
                });
            }
        }
        Ok(())
    }

    /// Move back onto a place's pose with a plain stiff spring-damper (capped at 10 N, as the
    /// CSF set-point lead is) for at most 0.5 s: after a pass that found no motion the robot
    /// leans against a wall up to the groove's play away, and a pass started there can slip
    /// into a side branch that a pass from the node itself would not find.
    pub(super) fn settle(
        &mut self,
        plant: &mut impl Plant,
        target: &Pose,
    ) -> Result<(), DiscoveryError> {
        const K_N_PER_M: f64 = 2000.0;
        const D_N_S_PER_M: f64 = 126.0;
        const K_NM_PER_RAD: f64 = 60.0;
        const D_NM_S_PER_RAD: f64 = 2.2;
        const MAX_LEAD_M: f64 = 0.005;
        let plant_error = |pass, e| DiscoveryError::Follow {
            pass,
            source: FollowError::Plant(e),
        };
        let mut m = plant.measurement();
        let t0 = m.time_s;
        let steps = (0.5 / plant.control_period_s()).ceil() as usize;
        for _ in 0..steps {
            let mut dp = target.position_m - m.pose.position_m;
            let dr = (target.orientation * m.pose.orientation.inverse()).scaled_axis();
            if dp.norm() < 2e-4 && dr.norm() < 2e-3 && m.twist.linear_m_per_s.norm() < 2e-3 {
                break;
            }
            if dp.norm() > MAX_LEAD_M {
                dp *= MAX_LEAD_M / dp.norm();
            }
            let command = crate::math::Wrench {
                force_n: dp * K_N_PER_M - m.twist.linear_m_per_s * D_N_S_PER_M,
                torque_nm: dr * K_NM_PER_RAD - m.twist.angular_rad_per_s * D_NM_S_PER_RAD,
            };
            m = plant
                .step(&command)
                .map_err(|e| plant_error(self.d.stats.passes, e))?;
        }
        self.d.stats.robot_time_s += m.time_s - t0;
        Ok(())
    }

    /// Settle from `place` onto a pass's `start`: straight if it is the place, else across
    /// `direction` first, at the place, and then along it, because the straight way from a
    /// place beside a corridor's opening to a start inside the corridor catches on the
    /// opening's rim.
    pub(super) fn settle_to_start(
        &mut self,
        plant: &mut impl Plant,
        place: &Pose,
        start: &Pose,
        direction: Direction,
    ) -> Result<(), DiscoveryError> {
        if start != place && !direction.coord.is_rotation() {
            let (d, _) = direction.linear_angular();
            let v = start.position_m - place.position_m;
            let across = Pose {
                position_m: place.position_m + (v - d * v.dot(&d)),
                orientation: place.orientation,
            };
            self.settle(plant, &across)?;
        }
        self.settle(plant, start)
    }

    /// Move every place but the start to the centre of the corridors that meet there, in each
    /// position coordinate across which both walls were felt.
    ///
    /// A place is created where a pass stopped, turned or left an earlier path, and a pass
    /// pressed against a wall by its probing wrench turns at the inner corner of a crossing:
    /// the gearbox's 1/2 junction was placed 4 mm from the crossing, 0.5 mm outside the
    /// 8 mm gear lanes, and a replayed edge that set off from there into a lane (compliant
    /// across its path, no probe) met the neutral lane's wall beside the lane's mouth and
    /// stalled. So, once exploration is over: of the recorded samples within the path
    /// tolerance of the place that move across coordinate k (tangent within
    /// [`CORRIDOR_MAX_ANGLE_RAD`] of a plane normal to k) and are pressed against a wall along
    /// k (a contact force along ±k of at least [`CENTRE_MIN_CONTACT_SHARE`] of the probing
    /// force; the force points away from the wall), the mean k of those on the low wall and
    /// of those on the high wall are the corridor's two sides, and their midpoint is the
    /// place's k. Where only one wall, or none, was felt along k (a dead end's end wall, a
    /// floor the return spring lifts the robot from), k stays. A centre farther than the path
    /// tolerance from the place is not taken.
    ///
    /// The passes were cut at the places as found ([`Run::cut_edges`]); the task graph's
    /// edges start at their tail's centred pose ([`Discovery::to_task_graph`]).
    pub(super) fn centre_places(&mut self) {
        let r = self.path_tol_m;
        let min_force_n = CENTRE_MIN_CONTACT_SHARE * self.cfg.csf.probe.force_n;
        if !self.cfg.centre_places || min_force_n <= 0.0 {
            return;
        }
        self.d.places_centred = true;
        for i in 1..self.d.places.len() {
            let p = self.d.places[i].pose.position_m;
            let lo = self.index.key(&(p - Vec3::repeat(r)));
            let hi = self.index.key(&(p + Vec3::repeat(r)));
            let cells = (lo[0]..=hi[0]).flat_map(|x| {
                (lo[1]..=hi[1]).flat_map(move |y| (lo[2]..=hi[2]).map(move |z| [x, y, z]))
            });
            let samples = cells
                .filter_map(|k| self.index.cells.get(&k))
                .flatten()
                .map(|(q, t, f, _)| (q.position_m, *t, *f));
            let (centre, centred) = centred_position(&p, samples, r, min_force_n);
            let mut pose = self.d.places[i].pose;
            pose.position_m = centre;
            self.move_place(i, pose);
            self.d.places[i].centred = centred;
        }
    }

    /// Mark as target the place nearest to each pose where the goal signal came on (within
    /// the node tolerance): the constraint, not the goal region's rim, fixes the node.
    pub(super) fn finish(mut self) -> Discovery {
        for g in &self.goal_poses {
            if let Some(p) = self.find_place(g) {
                self.d.places[p].goal = true;
            }
        }
        self.d
    }
}
